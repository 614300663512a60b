// abical apply RESULT.yaml DATA.csv -o OUT.csv [--row-sigma S]
#include <iostream>

#include "abical/apply.h"
#include "abical/result.h"
#include "abical/status.h"
#include "cli.h"

namespace abical::cli {
namespace {

const char kUsage[] =
    "abical apply RESULT.yaml DATA.csv -o OUT.csv [--row-sigma S] [--columns TARGET=SOURCE,...]";

const std::vector<FlagSpec> kFlags = {
    ColumnsFlag(),
    {"-o", true, "the CSV to write (atomically; never over an input)", "FILE.csv"},
    {"--row-sigma", true,
     "noise of one input row, 1 sigma, output units, all axes (default: the result's "
     "per-sample sigma fit.noise_sigma; 0 for the calibration's share alone)",
     "S"},
};

}  // namespace

int RunApply(const std::vector<std::string>& args) {
  for (const auto& a : args) {
    if (a == "--help" || a == "-h") {
      std::cout << HelpText(kUsage,
                            "Corrects each row's readings (columns vx, vy, vz) to the specific "
                            "force in g, the\ninclination and the gravity toolface, each with "
                            "its 1 sigma from the calibration\ncovariance and the row's noise. "
                            "Every other input column (position, angles,\ntime_s, temp_c, "
                            "anything else) is carried to the output row as written.",
                            kFlags);
      return 0;
    }
  }
  auto flags = Flags::Parse(args, kFlags);
  if (!flags.ok()) return UsageError("apply", flags.status().message(), kUsage);
  if (flags->positional().size() != 2) {
    return UsageError("apply", "expected RESULT.yaml and DATA.csv", kUsage);
  }
  if (!flags->Has("-o")) return UsageError("apply", "-o OUT.csv is required", kUsage);
  const std::string result_path = flags->positional()[0];
  const std::string data_path = flags->positional()[1];
  const std::string out_path = flags->Get("-o");
  ApplyOptions o;
  if (flags->Has("--row-sigma")) {
    auto s = flags->GetDouble("--row-sigma", 0.0);
    if (!s.ok()) return UsageError("apply", s.status().message(), kUsage);
    if (*s < 0.0) return UsageError("apply", "--row-sigma must be >= 0", kUsage);
    o.row_sigma.setConstant(*s);
  }
  if (Status s = ApplyColumnsFlag(*flags, &o.columns); !s.ok()) {
    return UsageError("apply", s.message(), kUsage);
  }
  if (Status s = CheckOutputs({out_path}, {"-o"}, {result_path, data_path}); !s.ok()) {
    return Fail("apply", s);
  }
  auto result = LoadResultFile(result_path);
  if (!result.ok()) return Fail("apply", result.status());
  // Streamed: read a row, write a row (a failed row leaves no output).
  Status s = WriteFileAtomicChecked(out_path,
                                    [&](const std::function<void(std::string_view)>& sink) {
                                      return ApplyCalibrationCsvTo(*result, data_path, o, sink);
                                    },
                                    {result_path, data_path});
  if (!s.ok()) return Fail("apply", s);
  std::cerr << "corrected readings written to " << out_path << "\n";
  return 0;
}

}  // namespace abical::cli
