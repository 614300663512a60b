// The line-protocol template of a table or a simulator: command templates with
// Python/fmt-style fields ("MOVE:TILT {tilt:.6f}") and PCRE2 reply patterns
// with named groups ("^(?P<tilt>[-+0-9.eE]+),(?P<rotary>[-+0-9.eE]+)$").
#ifndef ABICAL_LAB_LINE_PROTOCOL_H_
#define ABICAL_LAB_LINE_PROTOCOL_H_

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "abical/status.h"

namespace abical::lab {

// The values a template may name: numbers ({tilt}, {rotary}, {vx}, ...) and
// words ({state}, {message}).
struct TemplateValues {
  std::map<std::string, double> numbers;
  std::map<std::string, std::string> words;
};

// Checks a template: balanced braces, every field one of `names` (numbers or
// words), every format spec one this formatter supports. "{{" and "}}" are
// literal braces. A spec is [sign][0][width][.precision][type] with sign
// '+' or ' ', type f F e E g G d (d: the number rounded to an integer) or
// none (the shortest text that reads back to the same double); words take
// no spec but a width.
Status CheckTemplate(const std::string& templ, const std::vector<std::string>& names);
// The text of `templ` with its fields filled in; errors name the field.
Expected<std::string> FormatTemplate(const std::string& templ, const TemplateValues& values);

// A compiled PCRE2 pattern (UTF-8 off: the bytes as they come) with a match
// limit, so that no reply can make a match run unbounded.
class Pattern {
 public:
  static Expected<Pattern> Compile(const std::string& pattern);
  Pattern() = default;
  bool empty() const { return !code_; }
  const std::string& text() const { return text_; }
  // The named groups of a match (those that took part), or nothing.
  std::optional<std::map<std::string, std::string>> Match(const std::string& subject) const;
  // The pattern's group names.
  std::vector<std::string> GroupNames() const;

 private:
  struct Code;
  std::shared_ptr<Code> code_;
  std::string text_;
};

// The checks of a reply pattern the config names: it compiles and has the
// named groups `required` (e.g. tilt and rotary for position.reply).
Status CheckPattern(const std::string& pattern, const std::vector<std::string>& required);

// "1.5" -> 1.5; false for anything that is not a whole finite number.
bool ParseNumber(const std::string& text, double* out);

}  // namespace abical::lab

#endif  // ABICAL_LAB_LINE_PROTOCOL_H_
