#include "cli.h"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <iostream>

#include "abical/result.h"
#include "abical/status.h"

namespace abical::cli {

namespace {

// The value's name in --help: the choices, the placeholder, or VALUE.
std::string TypeName(const FlagSpec& f) {
  if (!f.choices.empty()) {
    std::string s;
    for (const auto& c : f.choices) s += (s.empty() ? "" : "|") + c;
    return s;
  }
  return f.placeholder.empty() ? "VALUE" : f.placeholder;
}

// The specs as a CLI11 app: options write into `values[i]`, flags are
// counted, positionals go to `positional`. No help flag: each command answers
// --help itself (with its usage and examples).
void BuildApp(const std::vector<FlagSpec>& specs, CLI::App* app, std::vector<std::string>* values,
              std::vector<CLI::Option*>* options, std::vector<std::string>* positional) {
  app->set_help_flag();
  app->allow_extras();  // unknown flags are reported below, in our words
  values->assign(specs.size(), std::string());
  options->assign(specs.size(), nullptr);
  for (size_t i = 0; i < specs.size(); ++i) {
    const FlagSpec& f = specs[i];
    CLI::Option* o = nullptr;
    if (f.takes_value) {
      o = app->add_option(f.name, (*values)[i], f.help);
      o->type_name(TypeName(f))->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
      if (!f.default_value.empty()) o->default_str(f.default_value);
    } else {
      o = app->add_flag(f.name, f.help)->disable_flag_override();
    }
    (*options)[i] = o;
  }
  if (positional != nullptr) app->add_option("args", *positional)->expected(0, -1);
}

// CLI11's message for a flag it refused, in the words the tests and the
// users know: "flag '--model' needs a value", "flag '--x' takes no value".
std::string ParseErrorText(const CLI::ParseError& e) {
  const std::string what = e.what();
  const size_t colon = what.find(": ");
  if (dynamic_cast<const CLI::ArgumentMismatch*>(&e) != nullptr) {
    if (const size_t p = what.find(" was given a disallowed flag override");
        p != std::string::npos) {
      std::string name = what.substr(0, p);  // CLI11 names it without its dashes
      if (name.rfind("-", 0) != 0) name = (name.size() > 1 ? "--" : "-") + name;
      return "flag '" + name + "' takes no value";
    }
    if (colon != std::string::npos && what.find(" required ") != std::string::npos)
      return "flag '" + what.substr(0, colon) + "' needs a value";
  }
  return what;
}

}  // namespace

Expected<Flags> Flags::Parse(const std::vector<std::string>& args,
                             const std::vector<FlagSpec>& specs) {
  Flags f;
  CLI::App app;
  std::vector<std::string> values;
  std::vector<CLI::Option*> options;
  BuildApp(specs, &app, &values, &options, &f.positional_);
  try {
    std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11's order
    app.parse(reversed);
  } catch (const CLI::ParseError& e) {
    return InvalidInput(ParseErrorText(e));
  }
  for (const std::string& extra : app.remaining()) {
    if (extra.size() > 1 && extra[0] == '-') {
      const std::string name = extra.substr(0, extra.find('='));
      return InvalidInput("unknown flag '" + name + "'");
    }
    f.positional_.push_back(extra);
  }
  for (size_t i = 0; i < specs.size(); ++i) {
    if (options[i]->count() == 0) continue;
    const FlagSpec& spec = specs[i];
    const std::string& v = values[i];
    if (!spec.choices.empty() &&
        std::find(spec.choices.begin(), spec.choices.end(), v) == spec.choices.end()) {
      return InvalidInput(ChoiceError(spec.name, spec.choices, v));
    }
    f.values_[spec.name] = spec.takes_value ? v : std::string();
  }
  return f;
}

std::string ChoiceError(const std::string& flag, const std::vector<std::string>& choices,
                        const std::string& found) {
  std::string list;
  for (size_t i = 0; i < choices.size(); ++i) {
    if (i > 0) list += i + 1 == choices.size() ? " or " : ", ";
    list += choices[i];
  }
  if (choices.size() <= 2)
    return "flag '" + flag + "': expected " + list + ", found '" + found + "'";
  return "flag '" + flag + "': expected one of " + list + "; found '" + found + "'";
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
  if (!ParseDecimal(s, &v)) {  // decimal only: no hex float, inf, nan or 1e999
    return InvalidInput("flag '" + name + "': expected a number, found '" + s + "'");
  }
  return v;
}

Expected<double> Flags::GetDoubleIn(const std::string& name, double fallback, double min,
                                    double max) const {
  auto v = GetDouble(name, fallback);
  if (!v.ok()) return v;
  if (!(*v >= min && *v <= max)) {
    return InvalidInput("flag '" + name + "': " + (Has(name) ? Get(name) : FormatDouble(*v)) +
                        (Has(name) ? "" : " (from the config)") + " is out of range (" +
                        FormatDouble(min) + ".." + FormatDouble(max) + ")");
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

namespace {

// The examples at the end of each command's --help, by command name.
const std::map<std::string, std::vector<std::string>>& Examples() {
  static const auto* examples = new std::map<std::string, std::vector<std::string>>{
      {"calibrate",
       {"abical calibrate configs/eight_position.yaml datasets/abi_eight.csv -o result.yaml",
        "abical calibrate cfg.yaml log.csv --turntable all --loss huber --report report.html",
        "abical calibrate cfg.yaml imucal.csv --columns vx=acc_x,vy=acc_y,vz=acc_z"}},
      {"design",
       {"abical design configs/eight_position.yaml", "abical design --sweep-tilt 20:60:5",
        "abical design --optimize --positions 12 --turntable all -o design.yaml"}},
      {"simulate",
       {"abical simulate configs/eight_position.yaml --truth datasets/abi_truth.yaml --samples "
        "100 --sigma 1e-4 --seed 7 -o sim.csv",
        "abical simulate --truth datasets/abi_truth.yaml --samples 500 --sigma 1e-4 --seed 7 "
        "--continuous -o log.csv"}},
      {"montecarlo",
       {"abical montecarlo configs/eight_position.yaml datasets/abi_truth.yaml --trials 200 "
        "--seed 1 -o mc.yaml"}},
      {"report", {"abical report result.yaml -o report.html --config cfg.yaml"}},
      {"compare", {"abical compare old.yaml new.yaml --z 3"}},
      {"apply", {"abical apply result.yaml readings.csv -o corrected.csv"}},
      {"export",
       {"abical export result.yaml --to imu_tk -o acc.calib",
        "abical export result.yaml --to imucal -o acc_cal.json"}},
      {"check-split", {"abical check-split cfg.yaml log.csv -o split.yaml"}},
      {"noise",
       {"abical noise static.csv --rate 100 -o noise.yaml --report noise.html",
        "abical design --scheme eight --noise noise.yaml --target bias:5ug,mis:2arcsec --move-s "
        "20"}},
      {"run",
       {"abical run configs/lab_sim.yaml -o lab.csv --result lab.yaml",
        "abical run lab.yaml --dry-run",
        "abical run lab.yaml -o lab.csv --resume --result lab.yaml"}},
      {"instruments",
       {"abical instruments --truth datasets/abi_truth.yaml",
        "abical instruments --truth truth.yaml --pty --noise noise.yaml --rate 100"}},
      {"registry",
       {"abical registry add result.yaml --registry lab.sqlite",
        "abical registry trend SN1234 --config cfg.yaml --report trend.html",
        "abical compare result.yaml --against-registry"}},
  };
  return *examples;
}

}  // namespace

std::string HelpText(const std::string& usage, const std::string& about,
                     const std::vector<FlagSpec>& specs) {
  CLI::App app;
  std::vector<std::string> values;
  std::vector<CLI::Option*> options;
  BuildApp(specs, &app, &values, &options, nullptr);
  app.add_flag("--help", "show this text");
  app.add_flag("--version", "print the version and the git commit it was built from");
  CLI::Formatter formatter;
  formatter.column_width(30);
  std::string flags = formatter.make_groups(&app, CLI::AppFormatMode::Normal);
  // CLI11's group title is "Options:"; the pages (and the completion) say "flags:".
  if (const size_t p = flags.find("Options:"); p != std::string::npos)
    flags.replace(p, 8, "flags:");
  while (!flags.empty() && flags.front() == '\n') flags.erase(flags.begin());
  std::string s = "usage: " + usage + "\n\n" + about + "\n\n" + flags;
  // "abical NAME ...": the command's examples.
  const size_t b = usage.find(' ') + 1, e = usage.find(' ', b);
  const auto it = Examples().find(usage.substr(b, e == std::string::npos ? e : e - b));
  if (it != Examples().end()) {
    s += "\nexamples:\n";
    for (const auto& x : it->second) s += "  " + x + "\n";
  }
  return s;
}

Status CheckOutFormat(const Flags& f) {
  const std::string v = f.Get("--out-format", "yaml");
  if (v != "yaml" && v != "json")
    return InvalidInput(ChoiceError("--out-format", {"yaml", "json"}, v));
  return Status::Ok();
}

Status ApplyColumnsFlag(const Flags& f, CsvColumns* columns) {
  if (!f.Has("--columns")) return Status::Ok();
  auto map = ParseColumnMap(f.Get("--columns"), "flag '--columns'");
  if (!map.ok()) return map.status();
  columns->map = *map;
  columns->origin = "--columns";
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
