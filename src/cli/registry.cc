// abical registry init|add|list|show|trend|export: the calibration registry
// (include/abical/registry.h, docs/registry.md).
#include <iostream>
#include <map>

#include "abical/config.h"
#include "abical/model.h"
#include "abical/registry.h"
#include "abical/result.h"
#include "abical/status.h"
#include "cli.h"

namespace abical::cli {
namespace {

const char kUsage[] =
    "abical registry init [--registry URL]\n"
    "       abical registry add RESULT.yaml... [--serial S] [--time UTC] [--config C] [--registry "
    "URL]\n"
    "       abical registry list [--serial S] [--registry URL]\n"
    "       abical registry show SERIAL [--registry URL]\n"
    "       abical registry trend SERIAL [--config C] [--report trend.html] [--order 0|1|2] "
    "[--registry URL]\n"
    "       abical registry export SERIAL -o history.csv [--registry URL]";

FlagSpec RegistryFlag() {
  return {"--registry", true,
          "PATH or URL: a SQLite file (PATH or sqlite:///PATH) or postgresql://...; default the "
          "config's registry.path, else abical-registry.sqlite here"};
}
FlagSpec ConfigFlag(const char* what) { return {"--config", true, what}; }

const std::map<std::string, std::vector<FlagSpec>>& SubFlags() {
  static const std::map<std::string, std::vector<FlagSpec>> m = {
      {"add",
       {RegistryFlag(),
        {"--serial", true, "S: the unit's serial (default the result's provenance.unit.serial)"},
        {"--time", true,
         "UTC: when the calibration ran, YYYY-MM-DDTHH:MM:SSZ (default the result's "
         "provenance.run_utc)"},
        ConfigFlag("a config whose qa section and units give the stored QA verdict")}},
      {"init", {RegistryFlag()}},
      {"list", {RegistryFlag(), {"--serial", true, "S: only this unit's calibrations"}}},
      {"show", {RegistryFlag()}},
      {"trend",
       {RegistryFlag(),
        ConfigFlag("a config whose qa.NAME.min/max are the limits of the trend"),
        {"--report", true, "write the trend as a self-contained HTML page (atomically)"},
        {"--order", true,
         "0 (default: linear, quadratic when >= 5 points and significant), 1 or 2"}}},
      {"export", {RegistryFlag(), {"-o", true, "the CSV file to write (atomically)"}}},
  };
  return m;
}

}  // namespace

Expected<std::string> RegistryUrl(const Flags& f) {
  if (f.Has("--registry")) {
    if (f.Get("--registry").empty()) return InvalidInput("flag '--registry': empty");
    return f.Get("--registry");
  }
  if (f.Has("--config")) {
    auto config = LoadConfigFile(f.Get("--config"));
    if (!config.ok()) return config.status();
    if (!config->registry_path.empty()) return config->registry_path;
  }
  return std::string(kDefaultRegistryPath);
}

Expected<std::vector<std::string>> RegistryInputFiles(const Flags& f) {
  auto url = RegistryUrl(f);
  if (!url.ok()) return url.status();
  return RegistryFiles(*url);
}

// Names each skipped row on stderr; true when there was one.
bool ReportSkipped(const std::string& where, const std::vector<std::string>& skipped) {
  for (const std::string& s : skipped) {
    std::cerr << "registry: " << where << ": " << s << ": skipped (not used)\n";
  }
  return !skipped.empty();
}

// The latest calibration in the registry of NEW's serial that ran before NEW
// (and is not NEW itself), as a result; its source names the registry entry.
Expected<CalibrationResult> PreviousFromRegistry(const Flags& f, const std::string& new_path,
                                                 std::string* old_name, bool* rows_skipped) {
  auto text = ReadWholeFile(new_path);
  if (!text.ok()) return text.status();
  auto latest = ParseResultYaml(*text, new_path);
  if (!latest.ok()) return latest.status();
  const std::string serial = f.Has("--serial") ? f.Get("--serial") : latest->provenance.unit.serial;
  if (serial.empty()) {
    return InvalidInput(new_path + ": no provenance.unit.serial to look up (give --serial S)");
  }
  if (Status s = CheckRegistrySerial(serial, new_path); !s.ok()) return s;
  if (latest->provenance.run_utc.empty())
    return InvalidInput(new_path +
                        ": no provenance.run_utc: cannot tell which calibration is earlier");
  auto when = ParseUtc(latest->provenance.run_utc, new_path + ": provenance.run_utc");
  if (!when.ok()) return when.status();
  auto url = RegistryUrl(f);
  if (!url.ok()) return url.status();
  auto reg = Registry::Open(*url, RegistryAccess::kRead);
  if (!reg.ok()) return reg.status();
  std::vector<std::string> skipped;
  auto prev = reg->Previous(serial, *when, Sha256Hex(*text), &skipped);
  if (!prev.ok()) return prev.status();
  *rows_skipped = ReportSkipped(reg->Describe(), skipped);
  if (!*prev) {
    return InvalidInput("no calibration of serial '" + serial + "' before " +
                        latest->provenance.run_utc + " in " + reg->Describe());
  }
  *old_name = reg->Describe() + " calibration " + std::to_string((*prev)->id) + " (" +
              (*prev)->run_utc + ")";
  return ParseResultYaml((*prev)->result_yaml, *old_name);
}

namespace {

int Add(const Flags& f, Registry* reg) {
  if (f.positional().size() < 2) return UsageError("registry", "add: expected RESULT.yaml", kUsage);
  RegistryAddOptions o;
  o.serial = f.Get("--serial");
  o.run_utc = f.Get("--time");
  if (f.Has("--config")) {
    auto config = LoadConfigFile(f.Get("--config"));
    if (!config.ok()) return Fail("registry", config.status());
    o.qa = QaInputsFromConfig(*config);
  }
  int code = 0;
  for (size_t i = 1; i < f.positional().size(); ++i) {
    const std::string& path = f.positional()[i];
    o.source = path;
    auto text = ReadWholeFile(path);
    auto rec = text.ok() ? reg->Add(*text, o) : Expected<RegistryRecord>(text.status());
    if (!rec.ok()) {
      code = std::max(code, Fail("registry", rec.status()));
      continue;
    }
    std::cout << "added " << path << " as calibration " << rec->id << " of serial " << rec->serial
              << " (" << rec->run_utc << ", " << rec->qa_summary << ")\n";
  }
  return code;
}

int List(const Flags& f, Registry* reg) {
  if (f.positional().size() != 1) return UsageError("registry", "list takes no argument", kUsage);
  auto rows = reg->List(f.Get("--serial"));
  if (!rows.ok()) return Fail("registry", rows.status());
  std::cout << "id\tserial\trun_utc\tmodel\tqa\tsha256\tsource\n";
  for (const RegistryRecord& r : *rows) {
    // Every stored string through one escape: a tab, newline or ESC in the
    // database cannot forge a row or reach the terminal.
    std::cout << r.id << "\t" << EscapeText(r.serial) << "\t" << EscapeText(r.run_utc) << "\t"
              << EscapeText(r.model) << "\t" << EscapeText(r.qa_verdict) << "\t"
              << EscapeText(r.content_sha256.substr(0, 12)) << "\t" << EscapeText(r.source) << "\n";
  }
  std::cout << rows->size() << " calibration(s) in " << EscapeText(reg->Describe()) << "\n";
  return 0;
}

// The checked history of the SERIAL argument; rows that fail their check are
// named on stderr and left out, and *skipped set (exit at least 1).
Expected<std::vector<RegistryRecord>> HistoryOf(const Flags& f, Registry* reg, const char* sub,
                                                bool* skipped) {
  if (f.positional().size() != 2) return InvalidInput(std::string(sub) + ": expected the SERIAL");
  std::vector<std::string> bad;
  auto h = reg->History(f.positional()[1], &bad);
  if (!h.ok()) return h.status();
  *skipped = ReportSkipped(EscapeText(reg->Describe()), bad);
  if (h->empty()) {
    return InvalidInput("no " + std::string(bad.empty() ? "" : "usable ") +
                        "calibration of serial '" + EscapeText(f.positional()[1]) + "' in " +
                        EscapeText(reg->Describe()));
  }
  return h;
}

int Show(const Flags& f, Registry* reg) {
  bool skipped = false;
  auto h = HistoryOf(f, reg, "show", &skipped);
  if (!h.ok()) return Fail("registry", h.status());
  const auto e = [](const std::string& s) { return EscapeText(s); };
  for (const RegistryRecord& r : *h) {
    std::cout << "calibration " << r.id << ": serial " << e(r.serial) << ", " << e(r.run_utc)
              << ", model " << e(r.model) << ", " << e(r.qa_summary) << "\n  source " << e(r.source)
              << ", SHA-256 " << e(r.content_sha256) << ", added " << e(r.added_utc) << "\n";
    if (!r.input_hashes.empty()) std::cout << "  inputs " << e(r.input_hashes) << "\n";
    Calibration axes;
    for (const RegistryParam& p : r.parameters) axes.Set(p.id, p.value);
    for (const RegistryParam& p : r.parameters) {
      const PeopleValue v =
          PeopleValueOf(p.id, p.value, p.sigma, AxisScaleOf(p.id, axes), r.nominal_scale);
      std::cout << "  " << ParamName(p.id)
                << std::string(16 - std::string(ParamName(p.id)).size(), ' ') << FormatValueSigma(v)
                << "\n";
    }
  }
  return skipped ? 1 : 0;
}

int Trend(const Flags& f, Registry* reg) {
  TrendOptions o;
  auto inputs = RegistryInputFiles(f);
  if (!inputs.ok()) return Fail("registry", inputs.status());
  if (f.Has("--config")) {
    inputs->push_back(f.Get("--config"));
    auto config = LoadConfigFile(f.Get("--config"));
    if (!config.ok()) return Fail("registry", config.status());
    o.limits = config->qa;
  }
  auto order = f.GetCount("--order", 0, 0, 2);
  if (!order.ok()) return UsageError("registry", order.status().message(), kUsage);
  o.order = *order;
  const std::string report = f.Get("--report");
  if (Status s = CheckOutputs({report}, {"--report"}, *inputs); !s.ok()) return Fail("registry", s);
  bool skipped = false;
  auto h = HistoryOf(f, reg, "trend", &skipped);
  if (!h.ok()) return Fail("registry", h.status());
  auto t = ComputeTrend(f.positional()[1], *h, o);
  if (!t.ok()) return Fail("registry", t.status());
  std::cout << FormatTrend(*t);
  if (!report.empty()) {
    if (Status s = WriteFileAtomic(report, TrendReportHtml(*t, *h, o), *inputs); !s.ok())
      return Fail("registry", s);
    std::cout << "trend report written to " << report << "\n";
  }
  // Exit 1 when a parameter's trend is outside its QA limit at the latest
  // calibration, or when a stored row failed its check and was left out.
  for (const ParamTrend& p : t->params) {
    if (p.crossing == Crossing::kOutside) return 1;
  }
  return skipped ? 1 : 0;
}

int Export(const Flags& f, Registry* reg) {
  if (!f.Has("-o")) return UsageError("registry", "export: -o history.csv is required", kUsage);
  auto inputs = RegistryInputFiles(f);
  if (!inputs.ok()) return Fail("registry", inputs.status());
  if (Status s = CheckOutputs({f.Get("-o")}, {"-o"}, *inputs); !s.ok()) return Fail("registry", s);
  bool skipped = false;
  auto h = HistoryOf(f, reg, "export", &skipped);
  if (!h.ok()) return Fail("registry", h.status());
  if (Status s = WriteFileAtomic(f.Get("-o"), HistoryCsv(*h), *inputs); !s.ok())
    return Fail("registry", s);
  std::cout << h->size() << " calibration(s) of serial " << EscapeText(f.positional()[1])
            << " written to " << f.Get("-o") << "\n";
  return skipped ? 1 : 0;
}

int Init(const Flags& f, Registry* reg) {
  if (f.positional().size() != 1) return UsageError("registry", "init takes no argument", kUsage);
  std::cout << "registry " << EscapeText(reg->Describe()) << " ready (schema version "
            << reg->SchemaVersion() << ")\n";
  return 0;
}

}  // namespace

int RunRegistry(const std::vector<std::string>& args) {
  if (args.empty()) return UsageError("registry", "expected a subcommand", kUsage);
  const auto sub = SubFlags().find(args[0]);
  for (const auto& a : args) {
    if (a == "--help" || a == "-h") {
      std::vector<FlagSpec> all;
      for (const auto& [name, specs] : SubFlags()) {
        for (const FlagSpec& s : specs) {
          bool seen = false;
          for (const FlagSpec& t : all) seen = seen || t.name == s.name;
          if (!seen) all.push_back(s);
        }
      }
      std::cout << HelpText(
          kUsage,
          "The calibration registry: every calibration of a unit in a SQLite file or a "
          "PostgreSQL\nserver (docs/registry.md). init creates an empty one (add does too; "
          "the\nothers only read it); add stores results (refusing one already "
          "stored, by its SHA-256),\nlist and show read them back, trend fits each parameter "
          "against time (drift rate, chi2 of\nno drift, the date it leaves its QA limit, a "
          "recalibration interval), export writes a CSV.\nExit 0 ok; 1: trend finds a "
          "parameter outside its limit, or a stored row fails its check\n(named, and left "
          "out); 2: bad input or usage.",
          all);
      return 0;
    }
  }
  if (sub == SubFlags().end()) {
    return UsageError(
        "registry",
        "unknown subcommand '" + EscapeText(args[0]) + "' (init, add, list, show, trend or export)",
        kUsage);
  }
  auto flags = Flags::Parse(args, sub->second);
  if (!flags.ok()) return UsageError("registry", flags.status().message(), kUsage);
  auto url = RegistryUrl(*flags);
  if (!url.ok()) return Fail("registry", url.status());
  const std::string& s = sub->first;
  // Only add and init may create or change a database; the rest read it.
  const bool writes = s == "add" || s == "init";
  auto reg = Registry::Open(*url, writes ? RegistryAccess::kWrite : RegistryAccess::kRead);
  if (!reg.ok()) return Fail("registry", reg.status());
  if (s == "init") return Init(*flags, &*reg);
  if (s == "add") return Add(*flags, &*reg);
  if (s == "list") return List(*flags, &*reg);
  if (s == "show") return Show(*flags, &*reg);
  if (s == "trend") return Trend(*flags, &*reg);
  return Export(*flags, &*reg);
}

}  // namespace abical::cli
