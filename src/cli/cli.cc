#include "cli.h"

#include <charconv>
#include <cmath>
#include <iostream>

#include "abical/json.h"

namespace abical::cli {

Expected<Flags> Flags::Parse(const std::vector<std::string>& args,
                             const std::vector<FlagSpec>& specs) {
  Flags f;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a.size() > 1 && a[0] == '-' && !(a.size() > 1 && (std::isdigit(a[1]) || a[1] == '.'))) {
      std::string name = a, value;
      bool inline_value = false;
      if (const size_t eq = a.find('='); eq != std::string::npos && a.rfind("--", 0) == 0) {
        name = a.substr(0, eq);
        value = a.substr(eq + 1);
        inline_value = true;
      }
      const FlagSpec* spec = nullptr;
      for (const auto& s : specs)
        if (s.name == name) spec = &s;
      if (spec == nullptr) return InvalidInput("unknown flag '" + name + "'");
      if (spec->takes_value) {
        if (!inline_value) {
          if (i + 1 >= args.size()) return InvalidInput("flag '" + name + "' needs a value");
          value = args[++i];
        }
      } else if (inline_value) {
        return InvalidInput("flag '" + name + "' takes no value");
      }
      f.values_[name] = value;
    } else {
      f.positional_.push_back(a);
    }
  }
  return f;
}

std::string Flags::Get(const std::string& name, const std::string& fallback) const {
  auto it = values_.find(name);
  return it == values_.end() ? fallback : it->second;
}

Expected<double> Flags::GetDouble(const std::string& name, double fallback) const {
  auto it = values_.find(name);
  if (it == values_.end()) return fallback;
  double v = 0.0;
  const std::string& s = it->second;
  auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc() || r.ptr != s.data() + s.size() || !std::isfinite(v)) {
    return InvalidInput("flag '" + name + "': expected a number, found '" + s + "'");
  }
  return v;
}

namespace {

// The integer written in `s`: digits (with an optional sign), or a number in
// any from_chars form (1e6) that is a whole number. Sets *out_of_range for a
// whole number beyond long long.
bool ParseWhole(const std::string& s, long long* v, bool* out_of_range) {
  *out_of_range = false;
  const char* b = s.data();
  const char* e = s.data() + s.size();
  if (b != e && *b == '+') ++b;
  auto r = std::from_chars(b, e, *v);
  if (r.ptr == e && b != e) {
    if (r.ec == std::errc()) return true;
    if (r.ec == std::errc::result_out_of_range) {
      *out_of_range = true;
      return true;
    }
  }
  double d = 0.0;
  auto rd = std::from_chars(b, e, d);
  if (b == e || rd.ptr != e) return false;
  if (rd.ec == std::errc::result_out_of_range) {  // 1e999: whole, and too big
    *out_of_range = true;
    return true;
  }
  if (rd.ec != std::errc() || !std::isfinite(d) || d != std::floor(d)) return false;
  if (std::abs(d) >= 9.2e18) {
    *out_of_range = true;
    return true;
  }
  *v = static_cast<long long>(d);
  return true;
}

}  // namespace

Expected<int> Flags::GetCount(const std::string& name, int fallback, int min, int max) const {
  auto it = values_.find(name);
  if (it == values_.end()) return fallback;
  const std::string& s = it->second;
  long long v = 0;
  bool out_of_range = false;
  if (!ParseWhole(s, &v, &out_of_range)) {
    return InvalidInput("flag '" + name + "': expected an integer, found '" + s + "'");
  }
  if (out_of_range || v < min || v > max) {
    return InvalidInput("flag '" + name + "': " + s + " is out of range (" + std::to_string(min) +
                        ".." + std::to_string(max) + ")");
  }
  return static_cast<int>(v);
}

Expected<uint64_t> Flags::GetSeed(const std::string& name, uint64_t fallback) const {
  auto it = values_.find(name);
  if (it == values_.end()) return fallback;
  const std::string& s = it->second;
  uint64_t v = 0;
  const bool negative = !s.empty() && s[0] == '-';
  auto r = std::from_chars(s.data() + negative, s.data() + s.size(), v);
  if (negative && r.ptr == s.data() + s.size() && r.ptr != s.data() + 1) {
    r.ec = std::errc::result_out_of_range;  // -5: a whole number, below 0
  }
  if (s.size() <= size_t{negative} || r.ptr != s.data() + s.size() ||
      (r.ec != std::errc() && r.ec != std::errc::result_out_of_range)) {
    return InvalidInput("flag '" + name + "': expected an integer, found '" + s + "'");
  }
  if (r.ec == std::errc::result_out_of_range) {
    return InvalidInput("flag '" + name + "': " + s + " is out of range (0..18446744073709551615)");
  }
  return v;
}

std::string HelpText(const std::string& usage, const std::string& about,
                     const std::vector<FlagSpec>& specs) {
  std::string s = "usage: " + usage + "\n\n" + about + "\n\nflags:\n";
  for (const auto& f : specs) {
    std::string left = "  " + f.name + (f.takes_value ? " VALUE" : "");
    if (left.size() < 28) left += std::string(28 - left.size(), ' ');
    s += left + " " + f.help + "\n";
  }
  s += "  --help                     show this text\n";
  return s;
}

Status CheckOutFormat(const Flags& f) {
  const std::string v = f.Get("--out-format", "yaml");
  if (v != "yaml" && v != "json") {
    return InvalidInput("flag '--out-format': expected yaml or json, found '" + v + "'");
  }
  return Status::Ok();
}

bool WantsJson(const Flags& f) {
  const std::string out = f.Get("-o");
  const bool json_name = out.size() >= 5 && out.compare(out.size() - 5, 5, ".json") == 0;
  return f.Get("--out-format") == "json" || (!f.Has("--out-format") && json_name);
}

Expected<std::string> OutputText(const Flags& f, const std::string& yaml_text) {
  if (!WantsJson(f)) return yaml_text;
  return YamlToJson(yaml_text, f.Get("-o"));
}

int Fail(const std::string& command, const Status& s) {
  std::cerr << "abical " << command << ": " << s.message() << "\n";
  return ExitCode(s);
}

int UsageError(const std::string& command, const std::string& message, const std::string& usage) {
  std::cerr << "abical " << command << ": " << message << "\nusage: " << usage << "\n(see abical "
            << command << " --help)\n";
  return 2;
}

}  // namespace abical::cli
