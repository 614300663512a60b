// CSV field text, both ways: one definition of the quoting that the reader
// (csv.h) and every CSV writer (apply, the registry's export) share.
#ifndef ABICAL_INGEST_CSV_TEXT_H_
#define ABICAL_INGEST_CSV_TEXT_H_

#include <string>
#include <string_view>

namespace abical {

// A field for comma-separated output: as is, or in double quotes (each '"'
// doubled) when it holds a separator of any common dialect (',', ';', tab),
// a quote, a CR or a LF, so that a spreadsheet guessing ';' or tab still
// sees one cell; also when it starts with '#' or a blank or ends in a blank
// (the reader would take a comment line, or trim). The reader (csv.h) reads
// every such field back as `text`, except a CR or LF (it reads lines).
std::string CsvQuote(std::string_view text);
// A text cell for a file a spreadsheet may open: CsvQuote of the text, with a
// "'" put before it when it starts as a formula would (= + - @, tab, CR, or
// their full-width forms), so that no formula runs on opening the file. A
// plain decimal number ("-1.5e-3") is left as is: it is a number, not a
// formula. Every CSV writer writes its text cells through this.
std::string CsvTextCell(std::string_view text);
// Whether CsvTextCell puts a "'" before `text`.
bool CsvLooksLikeFormula(std::string_view text);
// A field as written in a file (blanks already trimmed): without its outer
// quotes, each doubled quote one, when quoted; as is otherwise.
std::string CsvUnquote(std::string_view field);

}  // namespace abical

#endif  // ABICAL_INGEST_CSV_TEXT_H_
