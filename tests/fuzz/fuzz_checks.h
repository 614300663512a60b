// What every reader must do with any bytes, shared by the libFuzzer targets
// (tests/fuzz/*_fuzz.cc) and the regression test that replays the seeds and
// every crash ever found (tests/fuzz_regression_test.cc). Each check returns
// "" when the reader behaved, or what went wrong.
#ifndef ABICAL_TESTS_FUZZ_FUZZ_CHECKS_H_
#define ABICAL_TESTS_FUZZ_FUZZ_CHECKS_H_

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "abical/config.h"
#include "abical/ingest.h"
#include "abical/model.h"
#include "abical/report.h"
#include "abical/result.h"
#include "abical/simulate.h"
#include "ingest/csv_text.h"
#include "util/io_util.h"
#include "util/svg_plot.h"

namespace abical::fuzz {

inline bool NamesSource(const Status& s, const std::string& source) {
  return s.message().rfind(source, 0) == 0;
}

// A Dataset, or an error naming the source; a Dataset holds only finite
// statistics and consistent counts.
inline std::string CheckCsv(const std::string& bytes) {
  auto d = ParseDatasetCsv(bytes, "fuzz.csv");
  if (!d.ok()) return NamesSource(d.status(), "fuzz.csv") ? "" : "error without the source";
  long total = 0;
  for (const auto& p : d->positions) {
    if (p.count < 1 || p.label.empty()) return "a position without samples or label";
    total += p.count;
    if (!p.mean.allFinite() || !p.stddev.allFinite()) return "non-finite statistics";
  }
  if (total != d->total_samples) return "total_samples disagrees with the positions";
  // What the reader read, written as abical's writers write it (CsvQuote),
  // reads back the same: labels with quotes, separators, '#' or blanks too.
  std::string again = "position,tilt_deg,rotary_deg,vx,vy,vz\n";
  for (const auto& p : d->positions) {
    again += CsvQuote(p.label) + "," + FormatDouble(p.tilt_deg) + "," + FormatDouble(p.rotary_deg);
    for (int i = 0; i < 3; ++i) again += "," + FormatDouble(p.mean[i]);
    again += "\n";
  }
  auto d2 = ParseDatasetCsv(again, "again.csv");
  if (!d2.ok()) return "its labels written back do not read back: " + d2.status().message();
  if (d2->positions.size() != d->positions.size()) return "the round trip changed the positions";
  for (size_t k = 0; k < d->positions.size(); ++k) {
    if (d2->positions[k].label != d->positions[k].label) return "the round trip changed a label";
  }
  return "";
}

// A valid Config, or an error naming the source.
inline std::string CheckConfig(const std::string& bytes) {
  auto c = ParseConfigYaml(bytes, "fuzz.yaml");
  if (!c.ok()) return NamesSource(c.status(), "fuzz.yaml") ? "" : "error without the source";
  return c->Validate().ok() ? "" : "accepted a config that does not validate";
}

// A result it accepts survives a round trip through ResultToYaml.
inline std::string CheckResult(const std::string& bytes) {
  auto r = ParseResultYaml(bytes, "fuzz.yaml");
  if (!r.ok()) return NamesSource(r.status(), "fuzz.yaml") ? "" : "error without the source";
  const std::string again = ResultToYaml(*r);
  auto r2 = ParseResultYaml(again, "again.yaml");
  if (!r2.ok()) return "its own output does not read back: " + r2.status().message();
  return ResultToYaml(*r2) == again ? "" : "the round trip changed the result";
}

// A scheme it accepts survives a round trip through SchemeToYaml.
inline std::string CheckScheme(const std::string& bytes) {
  auto s = ParseSchemeYaml(bytes, "fuzz.yaml");
  if (!s.ok()) return NamesSource(s.status(), "fuzz.yaml") ? "" : "error without the source";
  auto s2 = ParseSchemeYaml(SchemeToYaml(*s), "again.yaml");
  if (!s2.ok()) return "its own output does not read back: " + s2.status().message();
  if (s2->name != s->name) return "the round trip changed the name";
  if (s2->positions.size() != s->positions.size()) return "the round trip changed the positions";
  for (size_t i = 0; i < s->positions.size(); ++i) {
    if (s2->positions[i].tilt_deg != s->positions[i].tilt_deg ||
        s2->positions[i].rotary_deg != s->positions[i].rotary_deg) {
      return "the round trip changed an angle";
    }
  }
  return "";
}

// A truth it accepts is finite and survives a round trip through TruthToYaml.
inline std::string CheckTruth(const std::string& bytes) {
  auto t = ParseTruthYaml(bytes, "fuzz.yaml");
  if (!t.ok()) return NamesSource(t.status(), "fuzz.yaml") ? "" : "error without the source";
  auto t2 = ParseTruthYaml(TruthToYaml(*t), "again.yaml");
  if (!t2.ok()) return "its own output does not read back: " + t2.status().message();
  for (ParamId id : AllParams()) {
    if (!std::isfinite(t->Get(id))) return "a non-finite parameter";
    if (t2->Get(id) != t->Get(id)) return "the round trip changed a value";
  }
  return "";
}

// "" when `s` is valid UTF-8 holding only XML 1.0 characters (no C0 control
// but tab, LF, CR; no DEL or C1 control; no U+FFFE/U+FFFF).
inline std::string CheckXmlChars(const std::string& s) {
  for (size_t i = 0; i < s.size();) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c < 0x80) {
      if ((c < 0x20 && c != '\t' && c != '\n' && c != '\r') || c == 0x7F)
        return "a raw control character";
      ++i;
      continue;
    }
    const int len = c >= 0xF0 ? 4 : c >= 0xE0 ? 3 : c >= 0xC2 ? 2 : 0;
    if (len == 0 || c > 0xF4 || i + len > s.size()) return "invalid UTF-8";
    uint32_t cp = c & (0x7F >> len);
    for (int k = 1; k < len; ++k) {
      const unsigned char b = static_cast<unsigned char>(s[i + k]);
      if ((b & 0xC0) != 0x80) return "invalid UTF-8";
      cp = (cp << 6) | (b & 0x3F);
    }
    const uint32_t min = len == 2 ? 0x80 : len == 3 ? 0x800 : 0x10000;
    if (cp < min || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return "invalid UTF-8";
    if ((cp >= 0x80 && cp <= 0x9F) || cp == 0xFFFE || cp == 0xFFFF) return "a non-XML character";
    i += len;
  }
  return "";
}

inline bool HasNanOrInf(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s.find("nan") != std::string::npos || s.find("inf") != std::string::npos;
}

// "" when `svg` is one well-formed <svg> element as svg::RenderCategoryPlot
// writes it: only its own elements (svg, rect, path, text), balanced; every
// '<' starts one of them (so none came from an input), every '&' one of the
// five entities; attribute values quoted, without '<', '&', "nan" or "inf";
// tick labels are numbers only.
inline std::string CheckSvg(const std::string& svg) {
  if (svg.rfind("<svg ", 0) != 0) return "does not start with <svg";
  if (std::string p = CheckXmlChars(svg); !p.empty()) return p;
  std::vector<std::string> open;
  std::string text_class;  // class of the <text> being read
  std::string text;
  for (size_t i = 0; i < svg.size();) {
    const char c = svg[i];
    if (c == '<') {
      if (open.empty() && i > 0) return "content after </svg>";
      const size_t e = svg.find('>', i);
      if (e == std::string::npos) return "an unterminated tag";
      std::string tag = svg.substr(i + 1, e - i - 1);
      if (tag.find('<') != std::string::npos) return "'<' inside a tag";
      const bool closing = !tag.empty() && tag[0] == '/';
      const bool empty = !tag.empty() && tag.back() == '/';
      if (closing) tag.erase(0, 1);
      if (empty) tag.pop_back();
      size_t k = 0;
      while (k < tag.size() && std::isalpha(static_cast<unsigned char>(tag[k]))) ++k;
      const std::string name = tag.substr(0, k);
      if (name != "svg" && name != "rect" && name != "path" && name != "text")
        return "an unknown element <" + name + ">";
      std::string cls;
      while (k < tag.size()) {  // attributes: ' name="value"'
        if (tag[k] != ' ') return "junk in the tag of <" + name + ">";
        const size_t eq = tag.find("=\"", k);
        if (eq == std::string::npos) return "an unquoted attribute in <" + name + ">";
        const size_t q = tag.find('"', eq + 2);
        if (q == std::string::npos) return "an unterminated attribute in <" + name + ">";
        const std::string attr = tag.substr(k + 1, eq - k - 1);
        const std::string value = tag.substr(eq + 2, q - eq - 2);
        for (char a : attr)
          if (!std::isalpha(static_cast<unsigned char>(a)) && a != '-')
            return "a strange attribute name in <" + name + ">";
        if (value.find('&') != std::string::npos || HasNanOrInf(value))
          return "attribute " + attr + "=\"" + value + "\"";
        if (attr == "class") cls = value;
        k = q + 1;
      }
      if (closing) {
        if (open.empty() || open.back() != name) return "unbalanced </" + name + ">";
        if (name == "text") {
          if (text_class == "tick" &&
              text.find_first_not_of("0123456789.\xE2\x88\x92\xC3\x97\xC2\xB9\xC2\xB2\xC2\xB3"
                                     "\xE2\x81\xB0\xE2\x81\xB4\xE2\x81\xB5\xE2\x81\xB6\xE2\x81\xB7"
                                     "\xE2\x81\xB8\xE2\x81\xB9\xE2\x81\xBB") != std::string::npos)
            return "a tick label that is not a number: " + text;
          if (text_class == "tick" && text.empty()) return "an empty tick label";
        }
        open.pop_back();
      } else if (!empty) {
        if (name == "svg" && !open.empty()) return "a nested <svg>";
        if (name != "svg" && open.empty()) return "an element outside <svg>";
        if (!open.empty() && open.back() == "text") return "an element inside <text>";
        open.push_back(name);
        if (name == "text") {
          text_class = cls;
          text.clear();
        }
      }
      i = e + 1;
    } else if (c == '&') {
      bool known = false;
      for (const char* ent : {"&amp;", "&lt;", "&gt;", "&quot;", "&#39;"}) {
        if (svg.compare(i, std::strlen(ent), ent) == 0) {
          known = true;
          i += std::strlen(ent);
          text += ent;
          break;
        }
      }
      if (!known) return "a raw '&'";
    } else {
      if (c == '>') return "a raw '>'";
      if (open.empty()) return "content after </svg>";
      if (!open.empty() && open.back() != "text" && c != '\n') return "text outside <text>";
      text += c;
      ++i;
    }
  }
  return open.empty() ? "" : "unclosed <" + open.back() + ">";
}

// Reads the fuzzer's bytes as strings and numbers (numbers of every kind:
// raw IEEE bits, NaN, infinities, subnormals, huge, small integers).
class ByteReader {
 public:
  explicit ByteReader(const std::string& b) : b_(b) {}
  uint8_t Byte() { return pos_ < b_.size() ? static_cast<uint8_t>(b_[pos_++]) : 0; }
  std::string String() {
    const size_t len = std::min<size_t>(Byte() % 48, b_.size() - pos_);
    std::string s = b_.substr(pos_, len);
    pos_ += len;
    return s;
  }
  double Number() {
    switch (Byte() % 4) {
      case 0: {
        uint64_t bits = 0;
        for (int k = 0; k < 8; ++k) bits = (bits << 8) | Byte();
        double v;
        std::memcpy(&v, &bits, sizeof v);
        return v;
      }
      case 1:
        return static_cast<int8_t>(Byte()) * std::pow(10.0, static_cast<int8_t>(Byte()) % 40);
      case 2: {
        const double kSpecial[] = {std::numeric_limits<double>::quiet_NaN(),
                                   std::numeric_limits<double>::infinity(),
                                   -std::numeric_limits<double>::infinity(),
                                   0.0,
                                   1.7976931348623157e308,
                                   -1.7976931348623157e308,
                                   4.9e-324,
                                   1e-300};
        return kSpecial[Byte() % 8];
      }
      default:
        return static_cast<int8_t>(Byte()) / 16.0;
    }
  }

 private:
  const std::string& b_;
  size_t pos_ = 0;
};

// The report's plots on any labels and numbers: the SVG writer directly and
// through RenderReport (a result with hostile output_unit and position
// labels). Every <svg> is well-formed and shows the title literally.
inline std::string CheckSvgPlot(const std::string& bytes) {
  ByteReader in(bytes);
  svg::CategoryPlot p;
  p.title = in.String();
  p.x_title = in.String();
  p.y_title = in.String();
  p.width = static_cast<int16_t>(in.Byte() << 8 | in.Byte());
  p.height = static_cast<int16_t>(in.Byte() << 8 | in.Byte());
  for (int n = in.Byte() % 40, k = 0; k < n; ++k) p.categories.push_back(in.String());
  for (int m = in.Byte() % 5, j = 0; j < m; ++j) {
    svg::Series s;
    s.name = in.String();
    s.color = in.String();
    s.mark = in.Byte() % 2 ? svg::Mark::kPoint : svg::Mark::kBar;
    for (int n = in.Byte() % 45, k = 0; k < n; ++k) s.y.push_back(in.Number());
    p.series.push_back(s);
  }
  for (int n = in.Byte() % 3, k = 0; k < n; ++k) {
    const double y = in.Number();
    const std::string label = in.String();
    p.lines.push_back({y, label, in.String()});
  }
  const std::string out = svg::RenderCategoryPlot(p);
  if (std::string problem = CheckSvg(out); !problem.empty()) return "plot: " + problem;
  const size_t title_chars = std::max(300, std::min(4000, p.width)) / 8;  // as RenderCategoryPlot
  if (out.find("class=\"title\" font-size=\"13\">" + svg::EscapeXml(p.title, title_chars) +
               "</text>") == std::string::npos) {
    return "the title is not shown literally";
  }

  CalibrationResult r;
  r.output_unit = p.y_title;
  for (size_t k = 0; k < p.categories.size(); ++k) {
    PositionResidual pr;
    pr.label = p.categories[k];
    for (int i = 0; i < 3; ++i) {
      pr.residual[i] = in.Number();
      pr.normalized[i] = in.Number();
    }
    pr.norm = in.Number();
    r.residuals.push_back(pr);
  }
  const std::string html = RenderReport(r, ReportOptions()).html;
  if (std::string problem = CheckXmlChars(html); !problem.empty()) return "report: " + problem;
  size_t plots = 0;
  for (size_t at = html.find("<svg"); at != std::string::npos; at = html.find("<svg", at + 1)) {
    const size_t end = html.find("</svg>", at);
    if (end == std::string::npos) return "report: an unclosed <svg>";
    if (std::string problem = CheckSvg(html.substr(at, end + 6 - at)); !problem.empty())
      return "report plot: " + problem;
    ++plots;
  }
  // The two residual plots, and the normal probability plot when there are
  // three finite studentised values or more.
  size_t finite = 0;
  for (const auto& pr : r.residuals)
    for (int i = 0; i < 3; ++i) finite += std::isfinite(pr.normalized[i]);
  const size_t want = r.residuals.empty() ? 0u : finite >= 3 ? 3u : 2u;
  return plots == want ? "" : "report: not " + std::to_string(want) + " plots";
}

}  // namespace abical::fuzz

#endif  // ABICAL_TESTS_FUZZ_FUZZ_CHECKS_H_
