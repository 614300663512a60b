// Command templates and PCRE2 reply patterns of the lab's line protocols.
#include "lab/line_protocol.h"

#define PCRE2_CODE_UNIT_WIDTH 8
#include <pcre2.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "util/io_util.h"

namespace abical::lab {
namespace {

// One piece of a template: literal text, or a field with its spec.
struct Piece {
  bool field = false;
  std::string text;  // literal, or the field's name
  std::string spec;  // after ':'
};

Expected<std::vector<Piece>> Split(const std::string& t) {
  std::vector<Piece> out;
  std::string lit;
  for (size_t i = 0; i < t.size(); ++i) {
    const char c = t[i];
    if (c == '}') {
      if (i + 1 < t.size() && t[i + 1] == '}') {
        lit += '}';
        ++i;
        continue;
      }
      return InvalidInput("template '" + Printable(t) + "': a single '}' (write '}}' for a brace)");
    }
    if (c != '{') {
      lit += c;
      continue;
    }
    if (i + 1 < t.size() && t[i + 1] == '{') {
      lit += '{';
      ++i;
      continue;
    }
    const size_t close = t.find('}', i);
    if (close == std::string::npos)
      return InvalidInput("template '" + Printable(t) + "': a '{' without its '}'");
    const std::string inside = t.substr(i + 1, close - i - 1);
    if (!lit.empty()) out.push_back({false, lit, ""});
    lit.clear();
    const size_t colon = inside.find(':');
    Piece p{true, inside.substr(0, colon),
            colon == std::string::npos ? "" : inside.substr(colon + 1)};
    out.push_back(p);
    i = close;
  }
  if (!lit.empty()) out.push_back({false, lit, ""});
  return out;
}

// [sign][0][width][.precision][type] into a printf conversion.
Expected<std::string> PrintfSpec(const std::string& spec, bool number) {
  size_t i = 0;
  std::string flags;
  if (i < spec.size() && (spec[i] == '+' || spec[i] == ' ')) flags += spec[i++];
  if (i < spec.size() && spec[i] == '0') flags += spec[i++];
  std::string width, prec;
  while (i < spec.size() && std::isdigit(static_cast<unsigned char>(spec[i]))) width += spec[i++];
  if (i < spec.size() && spec[i] == '.') {
    ++i;
    while (i < spec.size() && std::isdigit(static_cast<unsigned char>(spec[i]))) prec += spec[i++];
    if (prec.empty()) return InvalidInput("format spec '" + spec + "': '.' without a precision");
  }
  char type = 0;
  if (i < spec.size()) type = spec[i++];
  if (i != spec.size() || width.size() > 3 || prec.size() > 2)
    return InvalidInput("format spec '" + spec + "' is not [sign][0][width][.precision][type]");
  if (!number) {
    if (!flags.empty() || !prec.empty() || type != 0)
      return InvalidInput("format spec '" + spec + "': a word takes only a width");
    return "%" + width + "s";
  }
  if (type == 0) return std::string();  // the shortest round trip
  if (std::string("fFeEgGd").find(type) == std::string::npos)
    return InvalidInput("format spec '" + spec + "': type '" + std::string(1, type) +
                        "' (expected f, F, e, E, g, G or d)");
  if (type == 'd') {
    if (!prec.empty()) return InvalidInput("format spec '" + spec + "': d takes no precision");
    return "%" + flags + width + ".0f";
  }
  return "%" + flags + width + (prec.empty() ? "" : "." + prec) + type;
}

}  // namespace

Status CheckTemplate(const std::string& templ, const std::vector<std::string>& names) {
  auto pieces = Split(templ);
  if (!pieces.ok()) return pieces.status();
  for (const Piece& p : *pieces) {
    if (!p.field) continue;
    if (std::find(names.begin(), names.end(), p.text) == names.end()) {
      std::string list;
      for (const auto& n : names) list += (list.empty() ? "{" : ", {") + n + "}";
      return InvalidInput("template '" + Printable(templ) + "': unknown field {" +
                          Printable(p.text) + "} (known: " + list + ")");
    }
    // Words are the fields named state and message; the others are numbers.
    const bool word = p.text == "state" || p.text == "message";
    if (auto s = PrintfSpec(p.spec, !word); !s.ok())
      return InvalidInput("template '" + Printable(templ) + "': " + s.status().message());
  }
  return Status::Ok();
}

Expected<std::string> FormatTemplate(const std::string& templ, const TemplateValues& values) {
  auto pieces = Split(templ);
  if (!pieces.ok()) return pieces.status();
  std::string out;
  for (const Piece& p : *pieces) {
    if (!p.field) {
      out += p.text;
      continue;
    }
    char buf[512];
    if (auto w = values.words.find(p.text); w != values.words.end()) {
      auto spec = PrintfSpec(p.spec, false);
      if (!spec.ok()) return spec.status();
      std::snprintf(buf, sizeof(buf), spec->c_str(), w->second.c_str());
      out += w->second.size() >= sizeof(buf) ? w->second : std::string(buf);
      continue;
    }
    auto n = values.numbers.find(p.text);
    if (n == values.numbers.end())
      return InvalidInput("template '" + Printable(templ) + "': no value for {" + p.text + "}");
    auto spec = PrintfSpec(p.spec, true);
    if (!spec.ok()) return spec.status();
    if (spec->empty()) {
      out += FormatDouble(n->second);
    } else {
      std::snprintf(buf, sizeof(buf), spec->c_str(), n->second);
      out += buf;
    }
  }
  return out;
}

struct Pattern::Code {
  pcre2_code* code = nullptr;
  pcre2_match_context* context = nullptr;
  ~Code() {
    if (context) pcre2_match_context_free(context);
    if (code) pcre2_code_free(code);
  }
};

Expected<Pattern> Pattern::Compile(const std::string& pattern) {
  int error = 0;
  PCRE2_SIZE offset = 0;
  pcre2_code* code = pcre2_compile(reinterpret_cast<PCRE2_SPTR>(pattern.data()), pattern.size(), 0,
                                   &error, &offset, nullptr);
  if (!code) {
    PCRE2_UCHAR msg[256];
    pcre2_get_error_message(error, msg, sizeof(msg));
    return InvalidInput("pattern '" + Printable(pattern) + "' at offset " + std::to_string(offset) +
                        ": " + reinterpret_cast<const char*>(msg));
  }
  Pattern p;
  p.code_ = std::make_shared<Code>();
  p.code_->code = code;
  p.code_->context = pcre2_match_context_create(nullptr);
  // Bounded work per reply (a reply of 64 KiB against any pattern).
  pcre2_set_match_limit(p.code_->context, 1000000);
  pcre2_set_depth_limit(p.code_->context, 10000);
  p.text_ = pattern;
  return p;
}

std::vector<std::string> Pattern::GroupNames() const {
  std::vector<std::string> names;
  if (!code_) return names;
  uint32_t count = 0, entry_size = 0;
  PCRE2_SPTR table = nullptr;
  pcre2_pattern_info(code_->code, PCRE2_INFO_NAMECOUNT, &count);
  pcre2_pattern_info(code_->code, PCRE2_INFO_NAMEENTRYSIZE, &entry_size);
  pcre2_pattern_info(code_->code, PCRE2_INFO_NAMETABLE, &table);
  for (uint32_t i = 0; i < count; ++i) {
    names.emplace_back(reinterpret_cast<const char*>(table + i * entry_size + 2));
  }
  return names;
}

std::optional<std::map<std::string, std::string>> Pattern::Match(const std::string& subject) const {
  if (!code_) return std::nullopt;
  pcre2_match_data* md = pcre2_match_data_create_from_pattern(code_->code, nullptr);
  const int rc = pcre2_match(code_->code, reinterpret_cast<PCRE2_SPTR>(subject.data()),
                             subject.size(), 0, 0, md, code_->context);
  std::optional<std::map<std::string, std::string>> out;
  if (rc >= 0) {
    out.emplace();
    PCRE2_SIZE* ov = pcre2_get_ovector_pointer(md);
    uint32_t count = 0, entry_size = 0;
    PCRE2_SPTR table = nullptr;
    pcre2_pattern_info(code_->code, PCRE2_INFO_NAMECOUNT, &count);
    pcre2_pattern_info(code_->code, PCRE2_INFO_NAMEENTRYSIZE, &entry_size);
    pcre2_pattern_info(code_->code, PCRE2_INFO_NAMETABLE, &table);
    for (uint32_t i = 0; i < count; ++i) {
      const PCRE2_SPTR e = table + i * entry_size;
      const int group = (e[0] << 8) | e[1];
      if (group >= rc || ov[2 * group] == PCRE2_UNSET) continue;
      (*out)[reinterpret_cast<const char*>(e + 2)] =
          subject.substr(ov[2 * group], ov[2 * group + 1] - ov[2 * group]);
    }
  }
  pcre2_match_data_free(md);
  return out;
}

Status CheckPattern(const std::string& pattern, const std::vector<std::string>& required) {
  auto p = Pattern::Compile(pattern);
  if (!p.ok()) return p.status();
  const std::vector<std::string> names = p->GroupNames();
  for (const std::string& r : required) {
    if (std::find(names.begin(), names.end(), r) == names.end())
      return InvalidInput("pattern '" + Printable(pattern) + "' has no named group (?P<" + r +
                          ">...)");
  }
  return Status::Ok();
}

bool ParseNumber(const std::string& text, double* out) {
  if (text.empty() || text.size() > 64 || std::isspace(static_cast<unsigned char>(text[0])))
    return false;
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size() || errno == ERANGE || !std::isfinite(v)) return false;
  *out = v;
  return true;
}

}  // namespace abical::lab
