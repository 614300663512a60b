// A streaming CSV reader: one pass, a fixed buffer, no per-line allocation.
// Handles a UTF-8 BOM, CRLF line ends, blank lines and '#' comment lines.
// CSV as users have it: the separator is sniffed from the header line (',',
// ';' or tab: the one the header has most of, ',' on a tie; the data rows use
// the header's); header names are matched case-insensitively and may carry a
// unit in brackets ("vx [mA]", "Acc_X [g]"); a column mapping (CsvColumns)
// reads another tool's names without rewriting the file. The decimal point
// is always '.': a decimal comma ("1,23" in a ';' file) is never guessed but
// refused, naming file:line:column.
#ifndef ABICAL_CSV_H_
#define ABICAL_CSV_H_

#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "abical/progress.h"
#include "abical/status.h"

namespace abical {

// A user's names for the columns (--columns vx=acc_x,vy=acc_y,vz=acc_z, or a
// config's columns: section): the header column named `source` is read as
// `target`; a column with the target's own name is then not used.
struct CsvColumnMap {
  std::string target;  // one of KnownCsvColumns()
  std::string source;  // the header's name (case-insensitive, unit in brackets allowed)
};

struct CsvColumns {
  std::vector<CsvColumnMap> map;
  std::string origin = "--columns";  // where the map came from, for messages
  // The unit of vx, vy, vz, sx, sy, sz (the config's sensor.output_unit when
  // the config says it): a header unit "vx [mA]" that differs is refused.
  // Empty: a header unit is reported in a note, not checked.
  std::string output_unit;
  // Bytes read of the file's size, about once per MiB (ReadCsvFile only).
  ProgressFn progress;
};

// Every column name a reader of abical takes (a mapping's targets).
const std::vector<std::string>& KnownCsvColumns();

// "vx=acc_x,vy=acc_y,vz=acc_z" -> the map. An unknown target, a target or a
// source named twice, or an entry without '=' is an error naming it.
Expected<std::vector<CsvColumnMap>> ParseColumnMap(const std::string& text,
                                                   const std::string& origin = "--columns");
// The same checks on a map built elsewhere (a config's columns: section).
Status ValidateColumnMap(const std::vector<CsvColumnMap>& map, const std::string& origin);

// A header field as matched: lower case, without a trailing "[unit]", which
// goes to *unit when not null ("Acc_X [g]" -> "acc_x", "g").
std::string NormalizeCsvHeaderName(std::string_view field, std::string* unit = nullptr);
// The separator a header line uses: ',', ';' or '\t'.
char SniffCsvSeparator(std::string_view header_line);
// The header line's names, normalised (NormalizeCsvHeaderName).
std::vector<std::string> CsvHeaderNames(std::string_view header_line);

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
  // The user's names and the output unit (see CsvColumns).
  CsvColumns columns;
  // Hand the header's other columns to the caller (CsvHeaderInfo::extra_names,
  // CsvRow::extra) instead of ignoring them: `apply` carries them through.
  bool pass_extra = false;
};

struct CsvRow {
  long line = 0;                   // 1-based line number in the file
  std::string_view text;           // the text column's field ("" when absent)
  const double* values = nullptr;  // required then optional, in spec order
  // With CsvSpec::pass_extra: the other columns' fields as written (trimmed,
  // still quoted when quoted), in header order; valid during the call only.
  const std::string_view* extra = nullptr;
};

struct CsvHeaderInfo {
  std::vector<bool> present;  // per spec column (required then optional)
  bool has_text_column = false;
  std::vector<std::string> notes;  // e.g. ignored extra columns
  char separator = ',';            // as sniffed from the header
  // With CsvSpec::pass_extra: the other columns' header names as written
  // (trimmed, unit brackets kept), in header order.
  std::vector<std::string> extra_names;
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
