// A streaming CSV reader: one pass, a fixed buffer, no per-line allocation.
// Handles a UTF-8 BOM, CRLF line ends, blank lines and '#' comment lines.
#ifndef ABICAL_CSV_H_
#define ABICAL_CSV_H_

#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "abical/status.h"

namespace abical {

struct CsvSpec {
  // Numeric columns that must be present.
  std::vector<std::string> required;
  // Numeric columns that may be present (value NaN in a row when absent).
  std::vector<std::string> optional;
  // A text column (e.g. "position"); empty for none. Required when set and
  // text_required.
  std::string text_column;
  bool text_required = false;
  // Other accepted names of a numeric column: aliases[i] for column i
  // (required then optional), e.g. {"ax", "acc_x"} for "vx". A header may
  // name a column once, by any of its names.
  std::vector<std::vector<std::string>> aliases;
};

struct CsvRow {
  long line = 0;                   // 1-based line number in the file
  std::string_view text;           // the text column's field ("" when absent)
  const double* values = nullptr;  // required then optional, in spec order
};

struct CsvHeaderInfo {
  std::vector<bool> present;  // per spec column (required then optional)
  bool has_text_column = false;
  std::vector<std::string> notes;  // e.g. ignored extra columns
};

// Reads `path` (or, with ParseCsvText, an in-memory text) and calls `on_row`
// for each data row. Any bad field stops the read with a message naming
// file:line:column, the column and the text. NaN and Inf are refused.
using CsvRowFn = std::function<Status(const CsvRow&)>;
Status ReadCsvFile(const std::string& path, const CsvSpec& spec, const CsvRowFn& on_row,
                   CsvHeaderInfo* header);
Status ParseCsvText(std::string_view text, const std::string& source, const CsvSpec& spec,
                    const CsvRowFn& on_row, CsvHeaderInfo* header);

}  // namespace abical

#endif  // ABICAL_CSV_H_
