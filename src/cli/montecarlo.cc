// abical montecarlo CONFIG TRUTH.yaml --trials N --seed S [-o MC.yaml] [--threads T]
#include <unistd.h>

#include <cstdio>
#include <iostream>

#include "abical/calibrate.h"
#include "abical/config.h"
#include "abical/simulate.h"
#include "abical/status.h"
#include "cli.h"
#include "progress.h"

namespace abical::cli {
namespace {

const char kUsage[] =
    "abical montecarlo CONFIG.yaml TRUTH.yaml --trials N --seed S [-o MC.yaml] [--threads T] "
    "[--out-format yaml|json]";

const std::vector<FlagSpec> kFlags = {
    {"--trials", true, "number of simulated runs (>= 2)", "N"},
    {"--seed", true, "random seed; trial i uses a seed derived from S and i (default 1)", "S", "1"},
    {"--threads", true, "worker threads (default: every core); results do not depend on it", "T"},
    {"-o", true, "write the per-parameter statistics as YAML (atomically)", "FILE"},
    OutFormatFlag(),
};

}  // namespace

int RunMonteCarlo(const std::vector<std::string>& args) {
  for (const auto& a : args) {
    if (a == "--help" || a == "-h") {
      std::cout << HelpText(kUsage,
                            "Simulates N runs of the config's plan (scheme, samples, noise) "
                            "from TRUTH.yaml, fits\neach as calibrate would, and compares the "
                            "scatter of the estimates with the reported\nsigmas (ratio within "
                            "4 standard errors) and the mean NEES with its chi2 interval.\n"
                            "Exit 0 when they agree, 1 when not.",
                            kFlags);
      return 0;
    }
  }
  auto flags = Flags::Parse(args, kFlags);
  if (!flags.ok()) return UsageError("montecarlo", flags.status().message(), kUsage);
  if (Status s = CheckOutFormat(*flags); !s.ok())
    return UsageError("montecarlo", s.message(), kUsage);
  if (flags->positional().size() != 2) {
    return UsageError("montecarlo", "expected CONFIG.yaml and TRUTH.yaml", kUsage);
  }
  if (!flags->Has("--trials")) return UsageError("montecarlo", "--trials is required", kUsage);
  auto trials = flags->GetCount("--trials", 0, 2, limits::kMaxTrials);
  auto seed = flags->GetSeed("--seed", 1);
  auto threads = flags->GetCount("--threads", 0, 0, limits::kMaxThreads);
  for (const Status* s : {&trials.status(), &seed.status(), &threads.status()}) {
    if (!s->ok()) return UsageError("montecarlo", s->message(), kUsage);
  }
  const std::string config_path = flags->positional()[0];
  const std::string truth_path = flags->positional()[1];
  const std::string out_path = flags->Get("-o");
  auto config = LoadConfigFile(config_path);
  if (!config.ok()) return Fail("montecarlo", config.status());
  std::vector<std::string> inputs = {config_path, truth_path};
  if (config->plan.scheme != "eight" && config->plan.scheme != "twelve")
    inputs.push_back(config->plan.scheme);
  if (Status s = CheckOutputs({out_path}, {"-o"}, inputs); !s.ok()) return Fail("montecarlo", s);
  auto truth = LoadTruthFile(truth_path);
  if (!truth.ok()) return Fail("montecarlo", truth.status());

  MonteCarloOptions o;
  o.trials = *trials;
  o.seed = *seed;
  o.threads = *threads;
  ProgressLine progress("montecarlo", "trials");  // a terminal only
  if (ProgressFn cb = progress.Callback())
    o.progress = [cb](int done, int total) { cb(done, total); };
  auto summary = RunMonteCarlo(*config, *truth, o);
  progress.Done();
  if (!summary.ok()) return Fail("montecarlo", summary.status());
  std::cout << FormatMonteCarlo(*summary);
  if (!out_path.empty()) {
    const Expected<std::string> text = OutputText(*flags, MonteCarloToYaml(*summary));
    if (!text.ok()) return Fail("montecarlo", text.status());
    Status s = WriteFileAtomic(out_path, *text, inputs);
    if (!s.ok()) return Fail("montecarlo", s);
    std::cout << "statistics written to " << out_path << "\n";
  }
  return summary->AllOk() ? 0 : 1;
}

}  // namespace abical::cli
