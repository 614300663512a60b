// abical noise LOG [-o NOISE.yaml] [--report noise.html] [--rate HZ] [...]
#include <cmath>
#include <iostream>

#include "abical/noise.h"
#include "abical/status.h"
#include "cli.h"

namespace abical::cli {
namespace {

const char kUsage[] =
    "abical noise LOG [-o NOISE.yaml] [--report noise.html] [--rate HZ] [--from-s T] [--to-s T] "
    "[--longest-still] [--format auto|csv|imu_tk] [--columns TARGET=SOURCE,...] [--nominal-scale "
    "S] "
    "[--out-format yaml|json]";

const std::vector<FlagSpec> kFlags = {
    ColumnsFlag(),
    {"-o", true, "write the noise model and the Allan table as YAML (atomically)"},
    OutFormatFlag(),
    {"--report", true, "write a self-contained HTML page with the log-log Allan plots"},
    {"--rate", true, "HZ: the sample rate of a log without a time_s column"},
    {"--from-s", true, "T: use only samples at or after this time (s, the log's time)"},
    {"--to-s", true, "T: use only samples at or before this time (s)"},
    {"--longest-still", false,
     "use only the log's longest still interval (static detection, as calibrate)"},
    {"--format", true, "auto (default), csv (time_s, vx, vy, vz) or imu_tk (t x y z)"},
    {"--nominal-scale", true,
     "S: output units per g, for the ug columns of the summary and report (default 1)"},
};

Status ReadOptions(const Flags& f, AllanOptions* o, double* nominal) {
  auto rate = f.GetDouble("--rate", o->rate_hz);
  if (!rate.ok()) return rate.status();
  if (f.Has("--rate") && !(*rate >= limits::kMinSampleRateHz && *rate <= limits::kMaxSampleRateHz))
    return InvalidInput("flag '--rate': " + f.Get("--rate") + " is out of range (" +
                        FormatDouble(limits::kMinSampleRateHz) + ".." +
                        FormatDouble(limits::kMaxSampleRateHz) + " Hz)");
  auto from = f.GetDouble("--from-s", o->from_s);
  if (!from.ok()) return from.status();
  auto to = f.GetDouble("--to-s", o->to_s);
  if (!to.ok()) return to.status();
  auto scale =
      f.GetDoubleIn("--nominal-scale", 1.0, limits::kMinNominalScale, limits::kMaxNominalScale);
  if (!scale.ok()) return scale.status();
  o->rate_hz = *rate, o->from_s = *from, o->to_s = *to;
  o->longest_still = f.Has("--longest-still");
  o->format = f.Get("--format", "auto");
  if (Status s = ApplyColumnsFlag(f, &o->columns); !s.ok()) return s;
  *nominal = *scale;
  return o->Validate();
}

}  // namespace

int RunNoise(const std::vector<std::string>& args) {
  for (const auto& a : args) {
    if (a == "--help" || a == "-h") {
      std::cout << HelpText(kUsage,
                            "The overlapping Allan deviation per axis of a static log (octave "
                            "averaging times,\n68.3 % chi-square intervals from the equivalent "
                            "degrees of freedom) and the fitted\nnoise terms with their sigma: "
                            "white N, bias instability B, rate random walk K,\nquantisation Q "
                            "(docs/noise.md). The -o file's noise: block feeds calibrate and "
                            "design\n(--noise). Exit 0: done; 2: bad input.",
                            kFlags);
      return 0;
    }
  }
  auto flags = Flags::Parse(args, kFlags);
  if (!flags.ok()) return UsageError("noise", flags.status().message(), kUsage);
  if (Status s = CheckOutFormat(*flags); !s.ok()) return UsageError("noise", s.message(), kUsage);
  if (flags->positional().size() != 1) return UsageError("noise", "expected one LOG", kUsage);
  AllanOptions options;
  double nominal = 1.0;
  if (Status s = ReadOptions(*flags, &options, &nominal); !s.ok())
    return UsageError("noise", s.message(), kUsage);
  const std::string log = flags->positional()[0];
  const std::string out_path = flags->Get("-o"), report_path = flags->Get("--report");
  if (Status s = CheckOutputs({out_path, report_path}, {"-o", "--report"}, {log}); !s.ok())
    return Fail("noise", s);
  auto a = AnalyzeAllanLog(log, options);
  if (!a.ok()) return Fail("noise", a.status());
  std::cout << FormatAllan(*a, nominal);
  if (!out_path.empty()) {
    const Expected<std::string> text = OutputText(*flags, AllanToYaml(*a));
    if (!text.ok()) return Fail("noise", text.status());
    if (Status s = WriteFileAtomic(out_path, *text, {log}); !s.ok()) return Fail("noise", s);
    std::cout << "noise model written to " << out_path << "\n";
  }
  if (!report_path.empty()) {
    if (Status s = WriteFileAtomic(report_path, AllanReportHtml(*a, nominal), {log}); !s.ok())
      return Fail("noise", s);
    std::cout << "report written to " << report_path << "\n";
  }
  return 0;
}

}  // namespace abical::cli
