// abical compare OLD.yaml NEW.yaml [--config C] [--z Z] [-o DRIFT.yaml]
#include <iostream>

#include "abical/config.h"
#include "abical/qa.h"
#include "abical/result.h"
#include "abical/status.h"
#include "cli.h"

namespace abical::cli {
namespace {

const char kUsage[] =
    "abical compare OLD.yaml NEW.yaml [--config CONFIG.yaml] [--z Z] [-o DRIFT.yaml] [--out-format "
    "yaml|json]\n"
    "       abical compare NEW.yaml --against-registry [--registry URL] [--serial S] [...]";

const std::vector<FlagSpec> kFlags = {
    {"--config", true, "a config whose qa.NAME.drift entries limit the allowed change", "FILE"},
    {"--z", true, "significance threshold in sigma of the change (default 3)", "Z", "3"},
    {"-o", true, "write the comparison as YAML (atomically)", "FILE"},
    OutFormatFlag(),
    {"--against-registry", false,
     "compare NEW.yaml with the previous calibration of its serial in the registry"},
    {"--registry", true,
     "PATH or URL of the registry (default: the config's registry.path, else "
     "abical-registry.sqlite)"},
    {"--serial", true, "S: the serial to look up (default NEW's provenance.unit.serial)"},
};

}  // namespace

int RunCompare(const std::vector<std::string>& args) {
  for (const auto& a : args) {
    if (a == "--help" || a == "-h") {
      std::cout << HelpText(
          kUsage,
          "Compares two calibrations parameter by parameter: the change, its "
          "sigma from both\ncovariances, the z-score, flags beyond Z sigma or "
          "beyond the configured drift limits, and each result's QA verdict.\nExit 0: no "
          "significant drift and both pass; 1: drift or a QA check fails; 2: "
          "results in different units.",
          kFlags);
      return 0;
    }
  }
  auto flags = Flags::Parse(args, kFlags);
  if (!flags.ok()) return UsageError("compare", flags.status().message(), kUsage);
  if (Status s = CheckOutFormat(*flags); !s.ok()) return UsageError("compare", s.message(), kUsage);
  const bool against = flags->Has("--against-registry");
  if (flags->positional().size() != (against ? 1u : 2u)) {
    return UsageError(
        "compare",
        against ? "expected NEW.yaml with --against-registry" : "expected OLD.yaml and NEW.yaml",
        kUsage);
  }
  auto z = flags->GetDouble("--z", 3.0);
  if (!z.ok()) return UsageError("compare", z.status().message(), kUsage);
  {
    DriftOptions check;  // the one check of the options (the Python module's too)
    check.z_threshold = *z;
    if (Status v = check.Validate(); !v.ok()) return UsageError("compare", v.message(), kUsage);
  }
  const std::string new_path = flags->positional()[against ? 0 : 1];
  const std::string old_path = against ? std::string() : flags->positional()[0];
  const std::string out_path = flags->Get("-o");
  std::vector<std::string> inputs = {new_path};
  if (!against) inputs.push_back(old_path);
  if (flags->Has("--config")) inputs.push_back(flags->Get("--config"));
  if (against) {
    // The registry is an input too: no output may replace the database.
    auto files = RegistryInputFiles(*flags);
    if (!files.ok()) return Fail("compare", files.status());
    inputs.insert(inputs.end(), files->begin(), files->end());
  }
  if (Status s = CheckOutputs({out_path}, {"-o"}, inputs); !s.ok()) return Fail("compare", s);
  DriftOptions o;
  o.z_threshold = *z;
  if (flags->Has("--config")) {
    auto config = LoadConfigFile(flags->Get("--config"));
    if (!config.ok()) return Fail("compare", config.status());
    o.limits = config->qa;
    o.qa = QaInputsFromConfig(*config);
  }
  std::string old_name;
  bool rows_skipped = false;
  auto old_result = against ? PreviousFromRegistry(*flags, new_path, &old_name, &rows_skipped)
                            : LoadResultFile(old_path);
  if (!old_result.ok()) return Fail("compare", old_result.status());
  auto new_result = LoadResultFile(new_path);
  if (!new_result.ok()) return Fail("compare", new_result.status());
  auto compared = CompareResults(*old_result, *new_result, o);
  if (!compared.ok()) return Fail("compare", compared.status());
  const DriftReport& d = *compared;
  if (against) std::cout << "previous calibration: " << old_name << "\n";
  std::cout << FormatDrift(d, *new_result);
  if (!out_path.empty()) {
    const Expected<std::string> text = OutputText(*flags, DriftToYaml(d));
    if (!text.ok()) return Fail("compare", text.status());
    Status s = WriteFileAtomic(out_path, *text, inputs);
    if (!s.ok()) return Fail("compare", s);
  }
  // Exit 1 on drift or when either result fails its QA verdict (as report does)
  // (and when a stored registry row failed its check and was skipped).
  return d.Failed() || rows_skipped ? 1 : 0;
}

}  // namespace abical::cli
