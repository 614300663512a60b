// The one CSV reader (csv.h) and the CSV field text both ways (csv_text.h).
#include "abical/ingest.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <unordered_set>

#include <sys/stat.h>

#include "abical/model.h"
#include "abical/status.h"

#include "ingest/csv_text.h"
#include "util/io_util.h"

namespace abical {
namespace {

// A plain decimal ([-]digits[.digits][e[+-]digits]) whose digits fit in 2^53
// and whose power of ten is within 10^+-22: one IEEE multiplication or
// division of two exact doubles, so correctly rounded, the value from_chars
// gives (Clinger 1990). Anything else (more digits, a larger exponent, inf,
// nan, hex) goes to std::from_chars: same results, ~4x fewer instructions for
// the usual log's numbers.
std::from_chars_result ParseDouble(const char* b, const char* end, double& v) {
  static constexpr double kPow10[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                        1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                        1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
  const char* p = b;
  const bool negative = p < end && *p == '-';
  if (negative) ++p;
  uint64_t w = 0;
  const char* const int_start = p;
  while (p < end && static_cast<unsigned>(*p - '0') < 10u) w = 10 * w + (*p++ - '0');
  long digits = p - int_start, frac = 0;
  if (p < end && *p == '.') {
    const char* const frac_start = ++p;
    while (p < end && static_cast<unsigned>(*p - '0') < 10u) w = 10 * w + (*p++ - '0');
    frac = p - frac_start;
    digits += frac;
  }
  long exp10 = -frac;
  if (p < end && (*p == 'e' || *p == 'E')) {
    const char* q = p + 1;
    const bool eneg = q < end && *q == '-';
    if (q < end && (*q == '-' || *q == '+')) ++q;
    int e = 0, edigits = 0;
    while (q < end && static_cast<unsigned>(*q - '0') < 10u && edigits < 6)
      e = 10 * e + (*q++ - '0'), ++edigits;
    if (edigits == 0 || edigits == 6) return std::from_chars(b, end, v);
    exp10 += eneg ? -e : e;
    p = q;
  }
  if (digits == 0 || digits > 19 || w > (uint64_t{1} << 53) || exp10 < -22 || exp10 > 22)
    return std::from_chars(b, end, v);
  double x = static_cast<double>(w);
  x = exp10 < 0 ? x / kPow10[-exp10] : x * kPow10[exp10];
  v = negative ? -x : x;
  return {p, std::errc()};
}

// Blanks off both ends (and a CR): a field as written, quotes kept.
std::string_view TrimBlanks(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  if (s.size() >= 2 && s.front() == '"' && s.back() == '"') {
    s = s.substr(1, s.size() - 2);
  }
  return s;
}

// What a header that names none of the required columns looks like, when it
// is a common near-miss: UTF-16, binary data, CR-only line ends. Empty when
// it looks like an ordinary header.
std::string DescribeHeaderShape(std::string_view line) {
  size_t nul = 0, control = 0, cr = 0;
  for (char x : line) {
    const unsigned char u = static_cast<unsigned char>(x);
    nul += u == 0;
    cr += x == '\r';
    control += (u < 0x20 && x != '\t' && x != '\r') || u == 0x7f;
  }
  const bool bom16 = line.size() >= 2 && ((static_cast<unsigned char>(line[0]) == 0xFF &&
                                           static_cast<unsigned char>(line[1]) == 0xFE) ||
                                          (static_cast<unsigned char>(line[0]) == 0xFE &&
                                           static_cast<unsigned char>(line[1]) == 0xFF));
  if (bom16 || (nul > 0 && 3 * nul >= line.size())) {
    return "; the file looks like UTF-16 (a byte order mark or every other byte NUL): save it "
           "as UTF-8";
  }
  if (nul > 0 || 20 * control > line.size()) {
    return "; the file does not look like text (control bytes in its first line)";
  }
  if (cr > 0) {
    return "; the file's lines end in CR alone (classic Mac line ends): convert them to LF "
           "or CRLF";
  }
  return "";  // (the separator is sniffed: a ';' or tab header is read, not hinted at)
}

// The separator ending the field that starts at `start`, or npos. A field
// that starts with '"' runs to its closing quote, so "1,5" stays one field
// (and is then refused as a number with a decimal-comma hint, not miscounted);
// inside it a doubled quote ("") is one quote, not the end (RFC 4180), so
// "a"",b" is one field, as CsvQuote writes it.
size_t FieldEnd(std::string_view line, size_t start, char sep = ',') {
  size_t p = start;
  while (p < line.size() && (line[p] == ' ' || (line[p] == '\t' && sep != '\t'))) ++p;
  if (p < line.size() && line[p] == '"') {
    size_t q = p + 1;
    while (true) {
      const size_t close = line.find('"', q);
      if (close == std::string_view::npos) break;  // not closed: read as written
      if (close + 1 < line.size() && line[close + 1] == '"') {
        q = close + 2;
        continue;
      }
      p = close + 1;
      break;
    }
  }
  return line.find(sep, p);
}

std::string Lower(std::string_view s) {
  std::string o(s);
  for (char& c : o) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return o;
}

// A unit as compared: lower case, without blanks and '^' ("m/s^2" = "m/s2").
std::string UnitKey(std::string_view u) {
  std::string o;
  for (char c : Lower(u))
    if (c != ' ' && c != '^') o += c;
  return o;
}

// The output-unit columns: a "[unit]" on them is checked against the config.
bool IsOutputUnitColumn(const std::string& name) {
  return name == "vx" || name == "vy" || name == "vz" || name == "sx" || name == "sy" ||
         name == "sz";
}

// What a value in `unit` is multiplied by to be in the unit of the column
// named `column` (its own name says it: tilt_deg, rotary_deg, time_s,
// temp_c): 1 for its own unit, 0 when the unit is not one it can be given in
// (the caller refuses it), -1 for a column whose unit is checked elsewhere or
// not at all.
double ColumnUnitScale(const std::string& column, const std::string& unit) {
  const std::string u = UnitKey(unit);
  if (column == "tilt_deg" || column == "rotary_deg") {
    if (u == "deg" || u == "degree" || u == "degrees" || u == "\xc2\xb0") return 1.0;
    if (u == "rad" || u == "radian" || u == "radians") return 180.0 / kPi;
    if (u == "arcsec" || u == "\"") return 1.0 / 3600.0;
    return 0.0;
  }
  if (column == "time_s") {
    if (u == "s" || u == "sec" || u == "seconds") return 1.0;
    if (u == "ms") return 1e-3;
    if (u == "us" || u == "\xc2\xb5s" || u == "\xce\xbcs") return 1e-6;  // micro sign, mu
    return 0.0;
  }
  if (column == "temp_c") {
    if (u == "c" || u == "degc" ||
        u == "\xc2\xb0"
             "c" ||
        u == "celsius")
      return 1.0;
    return 0.0;
  }
  return -1.0;
}

// The units ColumnUnitScale takes for `column`, for its message.
const char* ColumnUnits(const std::string& column) {
  if (column == "time_s") return "s, ms or us";
  if (column == "temp_c") return "C (degC)";
  return "deg, rad or arcsec";
}

// Parses the lines of a CSV; fed one complete line at a time.
class LineParser {
 public:
  LineParser(const std::string& source, const CsvSpec& spec, const CsvRowFn& on_row,
             CsvHeaderInfo* header)
      : source_(source), spec_(spec), on_row_(on_row), header_(header) {
    ncols_ = spec.required.size() + spec.optional.size();
    values_.assign(ncols_, NAN);
    scale_.assign(ncols_, 1.0);
  }

  Status Line(std::string_view line) {
    ++line_no_;
    if (line_no_ == 1 && line.size() >= 3 && static_cast<unsigned char>(line[0]) == 0xEF &&
        static_cast<unsigned char>(line[1]) == 0xBB &&
        static_cast<unsigned char>(line[2]) == 0xBF) {
      line.remove_prefix(3);  // UTF-8 byte order mark
    }
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    // A comment starts with '#' outside quotes: "#a",1,2,3 is a row (CsvQuote
    // quotes a leading '#' so that it stays one).
    const std::string_view t = TrimBlanks(line);
    if (t.empty() || t == "\"\"" || t.front() == '#') return Status::Ok();
    if (!have_header_) return Header(line);
    return Data(line);
  }

  Status Finish() {
    if (!have_header_) {
      return InvalidInput(source_ + ": empty file: expected a header row with columns " +
                          ExpectedColumns());
    }
    if (rows_ == 0) {
      return InvalidInput(source_ + ":" + std::to_string(line_no_) +
                          ": the file has a header but no data rows");
    }
    return Status::Ok();
  }

 private:
  std::string ExpectedColumns() const {
    std::string s;
    if (!spec_.text_column.empty() && spec_.text_required) s += spec_.text_column;
    for (const auto& c : spec_.required) s += (s.empty() ? "" : ",") + c;
    // The aliases of the required columns, as whole alternative sets.
    for (size_t a = 0; !spec_.required.empty(); ++a) {
      std::string alt;
      for (size_t i = 0; i < spec_.required.size(); ++i) {
        if (i >= spec_.aliases.size() || a >= spec_.aliases[i].size()) return s;
        alt += (alt.empty() ? "" : ",") + spec_.aliases[i][a];
      }
      s += " (or " + alt + ")";
    }
    return s;
  }

  const std::string& ColumnName(int target) const {
    return target < static_cast<int>(spec_.required.size())
               ? spec_.required[target]
               : spec_.optional[target - spec_.required.size()];
  }

  // The spec's index of column `t`: -1 the text column, -2 not read here.
  int TargetIndex(const std::string& t) const {
    if (!spec_.text_column.empty() && t == spec_.text_column) return -1;
    for (size_t i = 0; i < spec_.required.size(); ++i)
      if (t == spec_.required[i]) return static_cast<int>(i);
    for (size_t i = 0; i < spec_.optional.size(); ++i)
      if (t == spec_.optional[i]) return static_cast<int>(spec_.required.size() + i);
    return -2;
  }

  bool Mapped(const std::string& t) const {
    for (const auto& m : spec_.columns.map)
      if (m.target == t) return true;
    return false;
  }

  // What a header name (normalised) is read as: the user's mapping first,
  // then the spec's names and aliases of the columns the mapping leaves.
  int Target(const std::string& name) const {
    for (const auto& m : spec_.columns.map)
      if (NormalizeCsvHeaderName(m.source) == name) return TargetIndex(m.target);
    const int own = TargetIndex(name);
    if (own != -2 && !Mapped(name)) return own;
    for (size_t i = 0; i < spec_.aliases.size() && i < ncols_; ++i)
      for (const auto& alias : spec_.aliases[i])
        if (name == alias && !Mapped(ColumnName(static_cast<int>(i)))) return static_cast<int>(i);
    return -2;
  }

  // A "[unit]" on an output column against the config's sensor.output_unit;
  // on an angle, time or temperature column converted (scale_) or refused.
  Status CheckUnit(int col, std::string_view raw, int target, const std::string& unit) {
    const std::string& column = ColumnName(target);
    const double scale = ColumnUnitScale(column, unit);
    if (scale == 0.0) {
      return InvalidInput(source_ + ":" + std::to_string(line_no_) + ":" + std::to_string(col) +
                          ": column '" + Printable(raw) + "' is in '" + Printable(unit) +
                          "', a unit abical does not convert for " + column + " (it takes " +
                          ColumnUnits(column) + ")");
    }
    if (scale > 0.0) {
      scale_[target] = scale;
      return Status::Ok();
    }
    if (!IsOutputUnitColumn(column)) return Status::Ok();
    const std::string& want = spec_.columns.output_unit;
    if (want.empty()) {
      if (!unit_noted_) {
        header_->notes.push_back(source_ + ": column '" + Printable(raw) + "' says its unit is '" +
                                 unit + "'; the config gives no sensor.output_unit to check it");
      }
      unit_noted_ = true;
      return Status::Ok();
    }
    if (UnitKey(unit) == UnitKey(want)) return Status::Ok();
    return InvalidInput(source_ + ":" + std::to_string(line_no_) + ":" + std::to_string(col) +
                        ": column '" + Printable(raw) + "' is in " + unit +
                        ", but the config's sensor.output_unit is " + want +
                        " (the scales and biases would be in the wrong unit): fix the one that "
                        "is wrong");
  }

  Status Header(std::string_view line) {
    have_header_ = true;
    // UTF-16, binary data and CR-only line ends are never a header: say so
    // before the columns are looked at (their fields would mislead).
    if (line.find('\0') != std::string_view::npos || line.find('\r') != std::string_view::npos ||
        (line.size() >= 2 && static_cast<unsigned char>(line[0]) == 0xFF &&
         static_cast<unsigned char>(line[1]) == 0xFE)) {
      return InvalidInput(source_ + ":" + std::to_string(line_no_) +
                          ": missing required columns (the header must name " + ExpectedColumns() +
                          "): the first line is not a comma-separated UTF-8 "
                          "header" +
                          DescribeHeaderShape(line));
    }
    header_line_ = line_no_;
    sep_ = SniffCsvSeparator(line);
    header_->separator = sep_;
    header_->present.assign(ncols_, false);
    header_->extra_names.clear();
    field_map_.clear();
    // Names seen so far, hashed: a wide header is checked in linear time.
    std::unordered_set<std::string> seen;
    size_t start = 0;
    int col = 0;
    while (true) {
      size_t comma = FieldEnd(line, start, sep_);
      const std::string_view field = line.substr(
          start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
      std::string_view raw = Trim(field);
      ++col;
      if (col > limits::kMaxCsvColumns) {
        return InvalidInput(source_ + ":" + std::to_string(line_no_) +
                            ": the header has more than " + std::to_string(limits::kMaxCsvColumns) +
                            " columns (the limit)");
      }
      std::string unit;
      const std::string name = NormalizeCsvHeaderName(raw, &unit);
      if (!seen.insert(name).second) {
        return InvalidInput(source_ + ":" + std::to_string(line_no_) + ":" + std::to_string(col) +
                            ": duplicate column '" + std::string(raw) + "'");
      }
      // -2 ignored, -1 text column, >= 0 value index, <= -3 passed through (extra -3 - k).
      int target = Target(name);
      if (target == -2 && spec_.pass_extra) {
        target = -3 - static_cast<int>(header_->extra_names.size());
        header_->extra_names.push_back(CsvUnquote(TrimBlanks(field)));
      }
      if (target == -1) header_->has_text_column = true;
      if (target >= 0 && header_->present[target]) {
        return InvalidInput(source_ + ":" + std::to_string(line_no_) + ":" + std::to_string(col) +
                            ": column '" + std::string(raw) + "' names column '" +
                            ColumnName(target) + "' a second time");
      }
      if (target >= 0) header_->present[target] = true;
      if (target >= 0 && !unit.empty()) {
        Status u = CheckUnit(col, raw, target, unit);
        if (!u.ok()) return u;
      }
      if (target == -2) {
        header_->notes.push_back(source_ + ": column '" + Printable(raw) +
                                 "' is not used and was ignored");
      }
      field_map_.push_back(target);
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
    // Every mapped source this file is read for must be in the header.
    for (const CsvColumnMap& m : spec_.columns.map) {
      if (TargetIndex(m.target) == -2 || seen.count(NormalizeCsvHeaderName(m.source))) continue;
      return InvalidInput(source_ + ":" + std::to_string(line_no_) + ": column '" + m.source +
                          "' (" + spec_.columns.origin + ": read as '" + m.target +
                          "') is not in the header");
    }
    std::vector<std::string> missing;
    if (spec_.text_required && !header_->has_text_column) missing.push_back(spec_.text_column);
    for (size_t i = 0; i < spec_.required.size(); ++i)
      if (!header_->present[i]) missing.push_back(spec_.required[i]);
    if (!missing.empty()) {
      std::string m;
      for (const auto& s : missing) m += (m.empty() ? "'" : ", '") + s + "'";
      return InvalidInput(source_ + ":" + std::to_string(line_no_) + ": missing required column" +
                          (missing.size() > 1 ? "s " : " ") + m + " (the header must name " +
                          ExpectedColumns() + ")" + DescribeHeaderShape(line));
    }
    extra_.assign(header_->extra_names.size(), std::string_view());
    return Status::Ok();
  }

  // The hot loop: one pass over the line, numbers parsed in place. A field
  // the fast path does not take (quoted, empty, malformed) goes through
  // Field(), which also words the errors.
  Status Data(std::string_view line) {
    const char* p = line.data();
    const char* const end = p + line.size();
    size_t col = 0;
    std::string_view text;
    for (size_t i = spec_.required.size(); i < ncols_; ++i) values_[i] = NAN;
    const size_t nfields = field_map_.size();
    const char sep = sep_;
    while (true) {
      if (col >= nfields) {
        return InvalidInput(source_ + ":" + std::to_string(line_no_) + ": " +
                            std::to_string(CountFields(line)) + " fields where the header (line " +
                            std::to_string(header_line_) + ") has " + std::to_string(nfields) +
                            (sep == ',' && line.find('"') == std::string_view::npos
                                 ? " (a decimal comma such as '1,5'?)"
                                 : ""));
      }
      const int target = field_map_[col];
      const char* next = nullptr;  // the field's comma, or end
      if (target >= 0) {
        const char* b = p;
        while (b < end && (*b == ' ' || (*b == '\t' && sep != '\t'))) ++b;
        if (b < end && *b == '+') ++b;
        double v = 0.0;
        const auto r = ParseDouble(b, end, v);
        const char* q = r.ptr;
        while (q < end && (*q == ' ' || (*q == '\t' && sep != '\t'))) ++q;
        v *= scale_[target];
        if (r.ec == std::errc() && q > b && (q == end || *q == sep) && std::isfinite(v)) {
          values_[target] = v;
          next = q;
        }
      }
      if (next == nullptr) {
        const size_t comma = FieldEnd(line, static_cast<size_t>(p - line.data()), sep);
        next = comma == std::string_view::npos ? end : line.data() + comma;
        Status s = Field(col, std::string_view(p, static_cast<size_t>(next - p)), &text);
        if (!s.ok()) return s;
      }
      ++col;
      if (next == end) break;
      p = next + 1;
    }
    if (col != nfields) {
      return InvalidInput(source_ + ":" + std::to_string(line_no_) + ": " + std::to_string(col) +
                          " fields where the header (line " + std::to_string(header_line_) +
                          ") has " + std::to_string(nfields) + " (a truncated line?)");
    }
    ++rows_;
    CsvRow row;
    row.line = line_no_;
    row.text = text;
    row.values = values_.data();
    row.extra = extra_.data();
    return on_row_(row);
  }

  // One field the slow way: trimmed, unquoted, checked.
  Status Field(size_t col, std::string_view raw, std::string_view* text) {
    const int target = field_map_[col];
    if (target == -1) {
      *text = Trim(raw);
      const std::string_view written = TrimBlanks(raw);
      if (written.size() > text->size() && text->find('"') != std::string_view::npos) {
        text_ = CsvUnquote(written);  // a quoted label with doubled quotes
        *text = text_;
      }
      if (text->empty()) return FieldError(col, "", "a non-empty position label");
    } else if (target >= 0) {
      std::string_view f = Trim(raw);
      double v = 0.0;
      const char* b = f.data();
      const char* e = f.data() + f.size();
      if (!f.empty() && *b == '+') ++b;
      auto r = std::from_chars(b, e, v);
      if (f.empty() || r.ec == std::errc::invalid_argument || r.ptr != e) {
        return FieldError(col, f, "a number");
      }
      v *= scale_[target];
      if (r.ec == std::errc::result_out_of_range || !std::isfinite(v)) {
        return FieldError(col, f, "a finite number (NaN, Inf and overflow are refused)");
      }
      values_[target] = v;
    } else if (target <= -3) {
      extra_[static_cast<size_t>(-3 - target)] = TrimBlanks(raw);
    }
    return Status::Ok();
  }

  size_t CountFields(std::string_view line) const {
    size_t n = 1;
    for (size_t c = FieldEnd(line, 0, sep_); c != std::string_view::npos;
         c = FieldEnd(line, c + 1, sep_))
      ++n;
    return n;
  }

  Status FieldError(size_t col, std::string_view text, const char* expected) {
    const int target = field_map_[col];
    std::string name = target == -1 ? spec_.text_column
                       : target < static_cast<int>(spec_.required.size())
                           ? spec_.required[target]
                           : spec_.optional[target - spec_.required.size()];
    return InvalidInput(
        source_ + ":" + std::to_string(line_no_) + ":" + std::to_string(col + 1) + ": column '" +
        name + "': expected " + expected + ", found '" + Printable(text) + "'" +
        (text.find(',') != std::string_view::npos ? " (a decimal comma? write 1.5, not 1,5)" : ""));
  }

  const std::string& source_;
  const CsvSpec& spec_;
  const CsvRowFn& on_row_;
  CsvHeaderInfo* header_;
  size_t ncols_ = 0;
  std::vector<double> values_;
  std::vector<double> scale_;            // per value column: its header's unit to the column's own
  std::vector<std::string_view> extra_;  // pass_extra: this row's other fields
  std::string text_;                     // this row's label, when unquoting changed it
  std::vector<int> field_map_;
  long line_no_ = 0;
  long header_line_ = 0;
  long rows_ = 0;
  bool have_header_ = false;
  bool unit_noted_ = false;
  char sep_ = ',';
};

}  // namespace

const std::vector<std::string>& KnownCsvColumns() {
  static const auto* names =
      new std::vector<std::string>{"position", "tilt_deg", "rotary_deg", "vx", "vy", "vz",
                                   "time_s",   "temp_c",   "sx",         "sy", "sz", "n"};
  return *names;
}

std::string NormalizeCsvHeaderName(std::string_view field, std::string* unit) {
  const std::string text = CsvUnquote(TrimBlanks(field));
  std::string_view f = TrimBlanks(text);
  if (unit != nullptr) unit->clear();
  if (!f.empty() && f.back() == ']') {
    const size_t open = f.rfind('[');
    if (open != std::string_view::npos) {
      if (unit != nullptr) *unit = std::string(Trim(f.substr(open + 1, f.size() - open - 2)));
      f = Trim(f.substr(0, open));
    }
  }
  return Lower(f);
}

char SniffCsvSeparator(std::string_view line) {
  size_t n[3] = {0, 0, 0};  // ',', ';', tab, outside quotes
  bool quoted = false;
  for (char c : line) {
    if (c == '"') quoted = !quoted;
    if (quoted) continue;
    n[0] += c == ',';
    n[1] += c == ';';
    n[2] += c == '\t';
  }
  if (n[1] > n[0] && n[1] >= n[2]) return ';';
  if (n[2] > n[0] && n[2] > n[1]) return '\t';
  return ',';
}

std::vector<std::string> CsvHeaderNames(std::string_view line) {
  const char sep = SniffCsvSeparator(line);
  std::vector<std::string> names;
  size_t start = 0;
  while (true) {
    const size_t end = FieldEnd(line, start, sep);
    names.push_back(NormalizeCsvHeaderName(
        line.substr(start, end == std::string_view::npos ? std::string_view::npos : end - start)));
    if (end == std::string_view::npos) break;
    start = end + 1;
  }
  return names;
}

Status ValidateColumnMap(const std::vector<CsvColumnMap>& map, const std::string& origin) {
  const auto& known = KnownCsvColumns();
  for (size_t i = 0; i < map.size(); ++i) {
    const CsvColumnMap& m = map[i];
    if (std::find(known.begin(), known.end(), m.target) == known.end()) {
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
      return InvalidInput(origin + ": unknown column '" + m.target + "' (expected one of " + list +
                          ")");
    }
    if (NormalizeCsvHeaderName(m.source).empty()) {
      return InvalidInput(origin + ": column '" + m.target + "' is mapped to an empty name");
    }
    for (size_t j = 0; j < i; ++j) {
      if (map[j].target == m.target) {
        return InvalidInput(origin + ": column '" + m.target + "' is mapped twice");
      }
      if (NormalizeCsvHeaderName(map[j].source) == NormalizeCsvHeaderName(m.source)) {
        return InvalidInput(origin + ": header column '" + m.source + "' is mapped to both '" +
                            map[j].target + "' and '" + m.target + "'");
      }
    }
  }
  return Status::Ok();
}

Expected<std::vector<CsvColumnMap>> ParseColumnMap(const std::string& text,
                                                   const std::string& origin) {
  std::vector<CsvColumnMap> map;
  size_t start = 0;
  while (start <= text.size()) {
    size_t comma = text.find(',', start);
    if (comma == std::string::npos) comma = text.size();
    const std::string item(Trim(std::string_view(text).substr(start, comma - start)));
    start = comma + 1;
    if (item.empty()) continue;
    const size_t eq = item.find('=');
    if (eq == std::string::npos) {
      return InvalidInput(origin + ": expected TARGET=SOURCE (e.g. vx=acc_x), found '" + item +
                          "'");
    }
    map.push_back({Lower(Trim(std::string_view(item).substr(0, eq))),
                   std::string(Trim(std::string_view(item).substr(eq + 1)))});
  }
  if (Status s = ValidateColumnMap(map, origin); !s.ok()) return s;
  return map;
}

Status ParseCsvText(std::string_view text, const std::string& source, const CsvSpec& spec,
                    const CsvRowFn& on_row, CsvHeaderInfo* header) {
  LineParser p(source, spec, on_row, header);
  size_t start = 0;
  while (start < text.size()) {
    size_t nl = text.find('\n', start);
    if (nl == std::string_view::npos) nl = text.size();
    Status s = p.Line(text.substr(start, nl - start));
    if (!s.ok()) return s;
    start = nl + 1;
  }
  return p.Finish();
}

Status ReadCsvFile(const std::string& path, const CsvSpec& spec, const CsvRowFn& on_row,
                   CsvHeaderInfo* header) {
  auto opened = OpenInputFile(path);
  if (!opened.ok()) return opened.status();
  FilePtr f = std::move(*opened);
  LineParser p(path, spec, on_row, header);
  constexpr size_t kChunk = 1 << 20;
  std::vector<char> buf(kChunk);
  std::string carry;  // a line split across two chunks
  int64_t size = 0, read = 0;
  // The size for the progress line (a hashing stream has no descriptor: the path's).
  if (struct stat st;
      spec.columns.progress &&
      (fileno(f.get()) >= 0 ? fstat(fileno(f.get()), &st) : stat(path.c_str(), &st)) == 0 &&
      S_ISREG(st.st_mode)) {
    size = static_cast<int64_t>(st.st_size);
  }
  while (true) {
    const size_t n = std::fread(buf.data(), 1, kChunk, f.get());
    if (n == 0) break;
    read += static_cast<int64_t>(n);
    if (size > 0) spec.columns.progress(std::min(read, size), size);
    std::string_view chunk(buf.data(), n);
    size_t start = 0;
    while (true) {
      size_t nl = chunk.find('\n', start);
      if (nl == std::string_view::npos) {
        carry.append(chunk.substr(start));
        if (carry.size() > (64u << 20)) {
          return InvalidInput(path + ": a line longer than 64 MiB: not a CSV file?");
        }
        break;
      }
      Status s;
      if (!carry.empty()) {
        carry.append(chunk.substr(start, nl - start));
        s = p.Line(carry);
        carry.clear();
      } else {
        s = p.Line(chunk.substr(start, nl - start));
      }
      if (!s.ok()) return s;
      start = nl + 1;
    }
  }
  if (std::ferror(f.get())) return IoError(path + ": read error");
  if (!carry.empty()) {
    Status s = p.Line(carry);
    if (!s.ok()) return s;
  }
  return p.Finish();
}

std::string CsvQuote(std::string_view text) {
  // A leading '#' would make a first cell a comment line, blanks at either end
  // would be trimmed: those are quoted too, so that the reader gets `text` back.
  const bool edges =
      !text.empty() && (text.front() == '#' || text.front() == ' ' || text.back() == ' ');
  if (!edges && text.find_first_of(",;\t\"\r\n") == std::string_view::npos) {
    return std::string(text);
  }
  std::string q = "\"";
  for (char ch : text) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return q + "\"";
}

bool CsvLooksLikeFormula(std::string_view text) {
  if (text.empty()) return false;
  const char c = text.front();
  if (c == '=' || c == '@' || c == '\t' || c == '\r') return true;
  // U+FF1D, U+FF0B, U+FF0D, U+FF20 (full-width = + - @), which some
  // spreadsheets read as their ASCII forms.
  if (text.size() >= 3 && static_cast<unsigned char>(text[0]) == 0xEF &&
      static_cast<unsigned char>(text[1]) == 0xBC) {
    const unsigned char u = static_cast<unsigned char>(text[2]);
    if (u == 0x9D || u == 0x8B || u == 0x8D || u == 0xA0) return true;
  }
  if (c != '+' && c != '-') return false;
  // A sign followed by a plain finite decimal, the whole cell: a number.
  const char* b = text.data() + 1;
  const char* e = text.data() + text.size();
  if (b == e || *b == '+' || *b == '-') return true;
  double v = 0.0;
  const auto r = std::from_chars(b, e, v, std::chars_format::general);
  return r.ec != std::errc() || r.ptr != e || !std::isfinite(v);
}

std::string CsvTextCell(std::string_view text) {
  if (CsvLooksLikeFormula(text)) return CsvQuote("'" + std::string(text));
  return CsvQuote(text);
}

std::string CsvUnquote(std::string_view field) {
  if (field.size() < 2 || field.front() != '"' || field.back() != '"') return std::string(field);
  std::string text;
  for (size_t i = 1; i + 1 < field.size(); ++i) {
    text += field[i];
    if (field[i] == '"' && field[i + 1] == '"') ++i;
  }
  return text;
}

}  // namespace abical
