// CSV field text, both ways: one definition of the quoting that the reader
// (csv.h), apply's output and the registry's export share.
#ifndef ABICAL_CSV_TEXT_H_
#define ABICAL_CSV_TEXT_H_

#include <string>
#include <string_view>

namespace abical {

// A field for comma-separated output: as is, or in double quotes (each '"'
// doubled) when it holds a comma, a quote, a CR or a LF.
std::string CsvQuote(std::string_view text);
// A field as written in a file (blanks already trimmed): without its outer
// quotes, each doubled quote one, when quoted; as is otherwise.
std::string CsvUnquote(std::string_view field);

}  // namespace abical

#endif  // ABICAL_CSV_TEXT_H_
