// abical registry add|list|show|trend|export: the calibration registry
// (include/abical/registry.h, docs/registry.md).
#include <iostream>
#include <map>

#include "abical/config.h"
#include "abical/registry.h"
#include "abical/result.h"
#include "abical/result_io.h"
#include "abical/units.h"
#include "cli.h"
#include "internal/io_util.h"
#include "internal/sha256.h"

namespace abical::cli {
namespace {

const char kUsage[] =
    "abical registry add RESULT.yaml... [--serial S] [--time UTC] [--config C] [--registry URL]\n"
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

// The latest calibration in the registry of NEW's serial that ran before NEW
// (and is not NEW itself), as a result; its source names the registry entry.
Expected<CalibrationResult> PreviousFromRegistry(const Flags& f, const std::string& new_path,
                                                 std::string* old_name) {
  auto text = ReadWholeFile(new_path);
  if (!text.ok()) return text.status();
  auto latest = ParseResultYaml(*text, new_path);
  if (!latest.ok()) return latest.status();
  const std::string serial = f.Has("--serial") ? f.Get("--serial") : latest->provenance.unit.serial;
  if (serial.empty()) {
    return InvalidInput(new_path + ": no provenance.unit.serial to look up (give --serial S)");
  }
  if (latest->provenance.run_utc.empty())
    return InvalidInput(new_path +
                        ": no provenance.run_utc: cannot tell which calibration is earlier");
  auto when = ParseUtc(latest->provenance.run_utc, new_path + ": provenance.run_utc");
  if (!when.ok()) return when.status();
  auto url = RegistryUrl(f);
  if (!url.ok()) return url.status();
  auto reg = Registry::Open(*url);
  if (!reg.ok()) return reg.status();
  auto prev = reg->Previous(serial, *when, Sha256Hex(*text));
  if (!prev.ok()) return prev.status();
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
    std::cout << r.id << "\t" << r.serial << "\t" << r.run_utc << "\t" << r.model << "\t"
              << r.qa_verdict << "\t" << r.content_sha256.substr(0, 12) << "\t" << r.source << "\n";
  }
  std::cout << rows->size() << " calibration(s) in " << reg->Describe() << "\n";
  return 0;
}

Expected<std::vector<RegistryRecord>> HistoryOf(const Flags& f, Registry* reg, const char* sub) {
  if (f.positional().size() != 2) return InvalidInput(std::string(sub) + ": expected the SERIAL");
  auto h = reg->History(f.positional()[1]);
  if (!h.ok()) return h.status();
  if (h->empty()) {
    return InvalidInput("no calibration of serial '" + f.positional()[1] + "' in " +
                        reg->Describe());
  }
  return h;
}

int Show(const Flags& f, Registry* reg) {
  auto h = HistoryOf(f, reg, "show");
  if (!h.ok()) return Fail("registry", h.status());
  for (const RegistryRecord& r : *h) {
    std::cout << "calibration " << r.id << ": serial " << r.serial << ", " << r.run_utc
              << ", model " << r.model << ", " << r.qa_summary << "\n  source " << r.source
              << ", SHA-256 " << r.content_sha256 << ", added " << r.added_utc << "\n";
    if (!r.input_hashes.empty()) std::cout << "  inputs " << r.input_hashes << "\n";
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
  return 0;
}

int Trend(const Flags& f, Registry* reg) {
  auto h = HistoryOf(f, reg, "trend");
  if (!h.ok()) return Fail("registry", h.status());
  TrendOptions o;
  std::vector<std::string> inputs;
  if (f.Has("--config")) {
    inputs.push_back(f.Get("--config"));
    auto config = LoadConfigFile(f.Get("--config"));
    if (!config.ok()) return Fail("registry", config.status());
    o.limits = config->qa;
  }
  auto order = f.GetCount("--order", 0, 0, 2);
  if (!order.ok()) return UsageError("registry", order.status().message(), kUsage);
  o.order = *order;
  const std::string report = f.Get("--report");
  if (Status s = CheckOutputs({report}, {"--report"}, inputs); !s.ok()) return Fail("registry", s);
  auto t = ComputeTrend(f.positional()[1], *h, o);
  if (!t.ok()) return Fail("registry", t.status());
  std::cout << FormatTrend(*t);
  if (!report.empty()) {
    if (Status s = WriteFileAtomic(report, TrendReportHtml(*t, *h, o), inputs); !s.ok())
      return Fail("registry", s);
    std::cout << "trend report written to " << report << "\n";
  }
  // Exit 1 when a parameter's trend is outside its QA limit at the latest calibration.
  for (const ParamTrend& p : t->params) {
    if (p.crossing == Crossing::kOutside) return 1;
  }
  return 0;
}

int Export(const Flags& f, Registry* reg) {
  if (!f.Has("-o")) return UsageError("registry", "export: -o history.csv is required", kUsage);
  if (Status s = CheckOutputs({f.Get("-o")}, {"-o"}, {}); !s.ok()) return Fail("registry", s);
  auto h = HistoryOf(f, reg, "export");
  if (!h.ok()) return Fail("registry", h.status());
  if (Status s = WriteFileAtomic(f.Get("-o"), HistoryCsv(*h)); !s.ok()) return Fail("registry", s);
  std::cout << h->size() << " calibration(s) of serial " << f.positional()[1] << " written to "
            << f.Get("-o") << "\n";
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
          "PostgreSQL\nserver (docs/registry.md). add stores results (refusing one already "
          "stored, by its SHA-256),\nlist and show read them back, trend fits each parameter "
          "against time (drift rate, chi2 of\nno drift, the date it leaves its QA limit, a "
          "recalibration interval), export writes a CSV.\nExit 0 ok; 1: trend finds a "
          "parameter outside its limit; 2: bad input or usage.",
          all);
      return 0;
    }
  }
  if (sub == SubFlags().end()) {
    return UsageError("registry",
                      "unknown subcommand '" + args[0] + "' (add, list, show, trend or export)",
                      kUsage);
  }
  auto flags = Flags::Parse(args, sub->second);
  if (!flags.ok()) return UsageError("registry", flags.status().message(), kUsage);
  auto url = RegistryUrl(*flags);
  if (!url.ok()) return Fail("registry", url.status());
  auto reg = Registry::Open(*url);
  if (!reg.ok()) return Fail("registry", reg.status());
  const std::string& s = sub->first;
  if (s == "add") return Add(*flags, &*reg);
  if (s == "list") return List(*flags, &*reg);
  if (s == "show") return Show(*flags, &*reg);
  if (s == "trend") return Trend(*flags, &*reg);
  return Export(*flags, &*reg);
}

}  // namespace abical::cli
