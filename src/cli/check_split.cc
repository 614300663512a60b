// abical check-split CONFIG DATA [-o SPLIT.yaml] [--z Z] [--p P]
#include <iostream>

#include "abical/calibrate.h"
#include "abical/config.h"
#include "abical/ingest.h"
#include "abical/status.h"
#include "cli.h"
#include "progress.h"

namespace abical::cli {
namespace {

const char kUsage[] =
    "abical check-split CONFIG.yaml DATA.csv [-o SPLIT.yaml] [--z Z] [--p P] [--out-format "
    "yaml|json] [--columns TARGET=SOURCE,...]";

const std::vector<FlagSpec> kFlags = {
    {"-o", true, "write the split check as YAML (atomically; never over an input)", "FILE"},
    OutFormatFlag(),
    ColumnsFlag(),
    {"--z", true, "a split disagrees when any |z| exceeds this (default 4)", "Z", "4"},
    {"--p", true, "a split disagrees when the joint p-value is below this (default 0.001)", "P",
     "0.001"},
};

}  // namespace

int RunCheckSplit(const std::vector<std::string>& args) {
  for (const auto& a : args) {
    if (a == "--help" || a == "-h") {
      std::cout << HelpText(kUsage,
                            "Cuts DATA into two halves twice (by time: first half of the positions "
                            "against the second;\nalternating: every other position), calibrates "
                            "each half as `abical calibrate` would with\nCONFIG (every option from "
                            "the config's keys) and compares the halves as `abical compare`.\nExit "
                            "0: both splits agree; 1: a split disagrees or could not be made; 2: "
                            "bad input.",
                            kFlags);
      return 0;
    }
  }
  auto flags = Flags::Parse(args, kFlags);
  if (!flags.ok()) return UsageError("check-split", flags.status().message(), kUsage);
  if (Status s = CheckOutFormat(*flags); !s.ok())
    return UsageError("check-split", s.message(), kUsage);
  if (CsvColumns probe; !ApplyColumnsFlag(*flags, &probe).ok())
    return UsageError("check-split", ApplyColumnsFlag(*flags, &probe).message(), kUsage);
  if (flags->positional().size() != 2) {
    return UsageError("check-split", "expected CONFIG.yaml and DATA.csv", kUsage);
  }
  SplitCheckOptions so;
  auto z = flags->GetDouble("--z", so.max_abs_z);
  if (!z.ok()) return UsageError("check-split", z.status().message(), kUsage);
  auto p = flags->GetDouble("--p", so.min_p_value);
  if (!p.ok()) return UsageError("check-split", p.status().message(), kUsage);
  if (!(*z > 0.0)) return UsageError("check-split", "--z must be > 0", kUsage);
  if (!(*p > 0.0 && *p < 1.0)) return UsageError("check-split", "--p must be in (0, 1)", kUsage);
  so.max_abs_z = *z;
  so.min_p_value = *p;
  const std::string config_path = flags->positional()[0];
  const std::string data_path = flags->positional()[1];
  const std::string out_path = flags->Get("-o");
  auto config = LoadConfigFile(config_path);
  if (!config.ok()) return Fail("check-split", config.status());
  if (Status s = ApplyColumnsFlag(*flags, &config->ingest.columns); !s.ok())
    return UsageError("check-split", s.message(), kUsage);
  std::vector<std::string> inputs = {config_path, data_path};
  const std::string& scheme = config->ingest.scheme;
  if (scheme != "eight" && scheme != "twelve") inputs.push_back(scheme);
  if (Status s = CheckOutputs({out_path}, {"-o"}, inputs); !s.ok()) return Fail("check-split", s);
  ProgressLine reading("reading " + data_path, "MB");
  config->ingest.columns.progress = reading.Callback();
  auto obs = LoadObservations(data_path, config->ingest);
  reading.Done();
  if (!obs.ok()) return Fail("check-split", obs.status());
  for (const auto& note : obs->data.notes) std::cerr << "note: " << note << "\n";
  ProgressLine progress("check-split", "fits");  // a terminal only
  so.progress = progress.Callback();
  auto check = CheckSplit(*obs, *config, so);
  progress.Done();
  if (!check.ok()) return Fail("check-split", check.status());
  std::cout << FormatSplitCheck(*check);
  if (!out_path.empty()) {
    const Expected<std::string> text =
        OutputText(*flags, "abical_split_check: 1\n" + SplitCheckToYaml(*check));
    if (!text.ok()) return Fail("check-split", text.status());
    Status s = WriteFileAtomic(out_path, *text, inputs);
    if (!s.ok()) return Fail("check-split", s);
    std::cout << "split check written to " << out_path << "\n";
  }
  return check->Passed() ? 0 : 1;
}

}  // namespace abical::cli
