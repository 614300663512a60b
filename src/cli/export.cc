// abical export RESULT.yaml --to imu_tk|imucal -o FILE [--accel-unit m/s2|g]
#include <iostream>

#include "abical/result.h"
#include "abical/status.h"
#include "cli.h"

namespace abical::cli {
namespace {

const char kUsage[] = "abical export RESULT.yaml --to imu_tk|imucal -o FILE [--accel-unit m/s2|g]";

const std::vector<FlagSpec> kFlags = {
    {"--to",
     true,
     "imu_tk (its .calib text: misalignment, scale, bias) or imucal (its JSON)",
     "",
     "",
     {"imu_tk", "imucal"}},
    {"-o", true, "the file to write (atomically; never over an input)", "FILE"},
    {"--accel-unit",
     true,
     "the peers' unit (m/s2: 9.80665 m/s2 per g) or g",
     "",
     "m/s2",
     {"m/s2", "g"}},
};

}  // namespace

int RunExport(const std::vector<std::string>& args) {
  for (const auto& a : args) {
    if (a == "--help" || a == "-h") {
      std::cout << HelpText(kUsage,
                            "Writes a calibration in the format imu_tk or imucal reads (the "
                            "linear part, v = K f + bias;\nthe conventions are in "
                            "include/abical/result.h).",
                            kFlags);
      return 0;
    }
  }
  auto flags = Flags::Parse(args, kFlags);
  if (!flags.ok()) return UsageError("export", flags.status().message(), kUsage);
  const std::string to = flags->Get("--to");
  if (to != "imu_tk" && to != "imucal") {
    return UsageError("export", "flag '--to': expected imu_tk or imucal, found '" + to + "'",
                      kUsage);
  }
  const std::string unit = flags->Get("--accel-unit", "m/s2");
  if (unit != "m/s2" && unit != "g") {
    return UsageError("export", "flag '--accel-unit': expected m/s2 or g, found '" + unit + "'",
                      kUsage);
  }
  if (flags->positional().size() != 1) return UsageError("export", "expected RESULT.yaml", kUsage);
  if (!flags->Has("-o")) return UsageError("export", "-o FILE is required", kUsage);
  const std::string result_path = flags->positional()[0];
  if (Status s = CheckOutputs({flags->Get("-o")}, {"-o"}, {result_path}); !s.ok()) {
    return Fail("export", s);
  }
  auto result = LoadResultFile(result_path);
  if (!result.ok()) return Fail("export", result.status());
  const double per_g = unit == "g" ? 1.0 : 9.80665;
  auto text = to == "imu_tk" ? ToImuTkCalib(*result, per_g)
                             : ToImucalJson(*result, per_g, unit == "g" ? "g" : "m/s^2");
  if (!text.ok()) return Fail("export", text.status());
  if (Status s = WriteFileAtomic(flags->Get("-o"), *text, {result_path}); !s.ok()) {
    return Fail("export", s);
  }
  std::cout << to << " calibration written to " << flags->Get("-o") << "\n";
  return 0;
}

}  // namespace abical::cli
