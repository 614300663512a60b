// abical calibrate CONFIG DATA [-o RESULT] [flags]
#include <cstdio>
#include <iostream>
#include <optional>

#include "abical/calibrate.h"
#include "abical/config.h"
#include "abical/ingest.h"
#include "abical/noise.h"
#include "abical/options.h"
#include "abical/qa.h"
#include "abical/report.h"
#include "abical/result.h"
#include "abical/status.h"
#include "cli.h"
#include "progress.h"

namespace abical::cli {
namespace {

std::string Fixed2(double v) {
  char b[32];
  std::snprintf(b, sizeof(b), "%.2f", v);
  return b;
}

// A tumble log's still interval: no commanded position, so no "deg from the
// ideal gravity direction" (that would compare it with itself); its fitted
// gravity direction is in the summary once the fit is done.
std::string DescribeStillInterval(const StaticInterval& iv, size_t k) {
  return "still interval " + std::to_string(k + 1) + ": static " + Fixed2(iv.detected_start_s) +
         "-" + Fixed2(iv.detected_end_s) + " s, used " + Fixed2(iv.used_start_s) + "-" +
         Fixed2(iv.used_end_s) + " s (lines " + std::to_string(iv.first_line) + "-" +
         std::to_string(iv.last_line) + ", " + std::to_string(iv.count) + " samples)";
}

const char kUsage[] =
    "abical calibrate CONFIG.yaml DATA.csv [-o RESULT.yaml] [--model full|linear] "
    "[--turntable LIST] [--nonlinearity] [--drift none|bias] [--thermal bias:2,scale:2,mis:1] "
    "[--loss "
    "none|huber|cauchy] [--loss-scale S] "
    "[--angle-sigma-arcsec A|auto] [--sigma-floor S] [--hold-unobservable] [--scheme "
    "eight|twelve|FILE] [--min-dwell S] [--settle S] [--rate HZ] [--report FILE.html] "
    "[--orientation known|unknown] [--gravity G] [--gravity-unit g|m/s2] [--format "
    "auto|csv|imu_tk] [--row-sigma mean|sample] [--split-check] [--out-format yaml|json] "
    "[--columns TARGET=SOURCE,...]";

const std::vector<FlagSpec> kFlags = {
    {"-o", true, "write the result YAML here (atomically; never over an input)", "FILE"},
    OutFormatFlag(),
    ColumnsFlag(),
    {"--model", true, "full (default) or linear: overrides model.type", "", "full",
     choices::ToVector(choices::kModelType)},
    {"--turntable", true,
     "comma list of turntable errors to estimate (tilt_zero, tilt_axis_level, rotary_nonorth, "
     "tilt_scale, rotary_scale, tilt_h1c, tilt_h1s, rotary_h1c, rotary_h1s), 'all' (the nine) "
     "or 'none': overrides model.turntable",
     "LIST"},
    {"--nonlinearity", false, "estimate k2_x, k2_y, k2_z: sets model.nonlinearity"},
    {"--drift",
     true,
     "bias: estimate a linear bias drift in time (bias_x_dt, bias_y_dt, bias_z_dt, output units "
     "per s about the positions' mean time; needs time_s); none: not: overrides model.drift",
     "none|bias",
     "",
     {"none", "bias"}},
    {"--thermal", true,
     "polynomial orders in temperature, e.g. bias:2,scale:2,mis:1 (groups left out: 0; "
     "'none': isothermal): overrides the config's thermal orders; needs temp_c",
     "ORDERS"},
    {"--loss", true, "none, huber or cauchy: overrides robust.loss", "", "none",
     choices::ToVector(choices::kLoss)},
    {"--loss-scale", true, "robust loss scale in sigma: overrides robust.loss_scale", "S"},
    {"--angle-sigma-arcsec", true,
     "table angle-setting noise, 1 sigma, or auto (estimated): overrides "
     "noise.angle_sigma_arcsec",
     "A|auto"},
    {"--sigma-floor", true, "lower bound on per-sample sigma: overrides noise.sigma_floor", "S"},
    {"--hold-unobservable", false,
     "hold parameters the positions cannot separate instead of refusing"},
    {"--scheme", true,
     "a continuous log (no position column): the positions its static intervals are, in "
     "order (default: plan.scheme)",
     "eight|twelve|FILE"},
    {"--min-dwell", true,
     "continuous log: shortest static interval in s (default 0.3): overrides static.min_dwell_s",
     "S"},
    {"--settle", true,
     "continuous log: extra cut at each end of a static interval in s (default 0: the "
     "detection's own): overrides static.settle_s",
     "S"},
    {"--rate", true,
     "continuous or tumble log without a time_s column: its sample rate in Hz: overrides "
     "sensor.rate_hz",
     "HZ"},
    {"--orientation", true,
     "known (default: a turntable log) or unknown: a handheld tumble, calibrated from the "
     "magnitude of gravity alone (model gravity_norm): overrides ingest.orientation",
     "", "known", choices::ToVector(choices::kOrientation)},
    {"--gravity", true,
     "--orientation unknown: local gravity, in --gravity-unit: overrides gravity.local", "G"},
    {"--gravity-unit", true, "g or m/s2: overrides gravity.unit", "", "g",
     choices::ToVector(choices::kGravityUnit)},
    {"--format", true,
     "--orientation unknown: the log's format, auto (default), csv or imu_tk (t x y z text): "
     "overrides ingest.format",
     "", "auto", choices::ToVector(choices::kLogFormat)},
    {"--row-sigma", true,
     "averaged rows with columns sx, sy, sz: mean (the sigma of each row's mean) or sample (of "
     "one of the n samples it averages, column n): overrides ingest.row_sigma",
     "", "", choices::ToVector(choices::kRowSigma)},
    {"--split-check", false,
     "also calibrate two halves of the log (by time, and alternating positions) and check that "
     "they agree (abical check-split): a split_check section in the result and the report; "
     "exit 1 when they do not"},
    {"--noise", true,
     "NOISE.yaml (abical noise -o): each position mean's variance at least the model's Allan "
     "variance at its dwell (needs time_s): overrides noise.model"},
    {"--report", true,
     "also write the HTML report (abical report), QA limits from the config's qa section",
     "FILE.html"},
};

}  // namespace

// The flags over the config's values; a bad flag returns its exit code.
std::optional<int> ApplyFlags(const Flags& flags, Config* c) {
  if (flags.Has("--model")) c->model.type = flags.Get("--model");
  if (flags.Has("--turntable")) {
    auto t = ParseTurntableList(flags.Get("--turntable"));
    if (!t.ok()) return UsageError("calibrate", t.status().message(), kUsage);
    c->model.turntable = *t;
  }
  if (flags.Has("--nonlinearity")) c->model.nonlinearity = true;
  if (flags.Has("--drift")) c->model.drift = flags.Get("--drift");
  if (flags.Has("--thermal")) {
    auto t = ParseThermalOrders(flags.Get("--thermal"));
    if (!t.ok()) return UsageError("calibrate", t.status().message(), kUsage);
    c->thermal.orders = *t;
  }
  if (flags.Has("--hold-unobservable")) c->model.hold_unobservable = true;
  if (flags.Has("--noise")) {
    auto model = LoadNoiseModelFile(flags.Get("--noise"));
    if (!model.ok()) return Fail("calibrate", model.status());
    c->noise.model_path = flags.Get("--noise");
    c->noise.model = std::make_shared<const NoiseModel>(*model);
  }
  if (flags.Has("--loss")) c->robust.loss = flags.Get("--loss");
  // --angle-sigma-arcsec auto: estimated (REML) instead of given.
  const bool angle_auto =
      flags.Has("--angle-sigma-arcsec") && flags.Get("--angle-sigma-arcsec") == "auto";
  if (angle_auto) c->noise.angle_sigma_auto = true;
  for (auto [flag, field] : {std::pair{"--loss-scale", &c->robust.loss_scale},
                             std::pair{"--angle-sigma-arcsec", &c->noise.angle_sigma_arcsec},
                             std::pair{"--sigma-floor", &c->noise.sigma_floor}}) {
    if (angle_auto && field == &c->noise.angle_sigma_arcsec) continue;
    const double max = field == &c->noise.angle_sigma_arcsec ? limits::kMaxAngleSigmaArcsec
                       : field == &c->noise.sigma_floor      ? limits::kMaxNoiseSigma
                                                             : 1e300;
    auto v =
        flags.Has(flag) ? flags.GetDoubleIn(flag, *field, -max, max) : Expected<double>(*field);
    if (!v.ok()) {
      const bool angle = field == &c->noise.angle_sigma_arcsec;
      return UsageError("calibrate",
                        v.status().message() + (angle ? " or the word auto (estimated)" : ""),
                        kUsage);
    }
    *field = *v;
  }
  if (flags.Has("--gravity-unit")) c->gravity.unit = flags.Get("--gravity-unit");
  if (auto v = flags.GetDouble("--gravity", c->gravity.local); v.ok()) {
    c->gravity.local = *v;
  } else {
    return UsageError("calibrate", v.status().message(), kUsage);
  }
  if (flags.Has("--orientation")) c->ingest.orientation = flags.Get("--orientation");
  if (c->ingest.orientation != "known" && c->ingest.orientation != "unknown") {
    return UsageError("calibrate", "--orientation must be known or unknown", kUsage);
  }
  if (c->ingest.orientation == "unknown" &&
      (c->model.nonlinearity || !c->model.turntable.empty() || c->thermal.orders.Any())) {
    return UsageError("calibrate",
                      "--orientation unknown (model gravity_norm) estimates no k2, "
                      "no turntable errors and no thermal model",
                      kUsage);
  }
  if (flags.Has("--format")) c->ingest.format = flags.Get("--format");
  if (flags.Has("--row-sigma")) c->ingest.row_sigma = flags.Get("--row-sigma");
  if (flags.Has("--scheme")) c->ingest.scheme = flags.Get("--scheme");
  if (Status s = ApplyColumnsFlag(flags, &c->ingest.columns); !s.ok())
    return UsageError("calibrate", s.message(), kUsage);
  for (auto [flag, field] : {std::pair{"--min-dwell", &c->ingest.static_detect.min_dwell_s},
                             std::pair{"--settle", &c->ingest.static_detect.settle_s},
                             std::pair{"--rate", &c->ingest.static_detect.rate_hz}}) {
    auto v = flags.GetDouble(flag, *field);
    if (!v.ok()) return UsageError("calibrate", v.status().message(), kUsage);
    *field = *v;
  }
  return std::nullopt;
}

// What static detection used (and, summarised, what it rejected), on stderr.
void PrintIntervals(const Observations& obs) {
  for (size_t k = 0; k < obs.intervals.size(); ++k) {
    const auto& iv = obs.intervals[k];
    if (!iv.rejected.empty()) continue;
    std::cerr << "static: "
              << (obs.OrientationKnown() ? DescribeInterval(iv, obs.scheme)
                                         : DescribeStillInterval(iv, k))
              << "\n";
  }
  if (const std::string r = SummariseRejected(obs.intervals); !r.empty()) {
    std::cerr << "static: " << r << "\n";
  }
}

int RunCalibrate(const std::vector<std::string>& args) {
  for (const auto& a : args) {
    if (a == "--help" || a == "-h") {
      std::cout << HelpText(kUsage,
                            "Fits the calibration to the positions in DATA.csv (the positions "
                            "come from its angles)\nand prints a summary; -o writes the result "
                            "file.",
                            kFlags);
      return 0;
    }
  }
  auto flags = Flags::Parse(args, kFlags);
  if (!flags.ok()) return UsageError("calibrate", flags.status().message(), kUsage);
  if (Status s = CheckOutFormat(*flags); !s.ok())
    return UsageError("calibrate", s.message(), kUsage);
  // A bad --columns is a usage error, found before any file is read.
  if (CsvColumns probe; !ApplyColumnsFlag(*flags, &probe).ok())
    return UsageError("calibrate", ApplyColumnsFlag(*flags, &probe).message(), kUsage);
  if (flags->positional().size() != 2) {
    return UsageError("calibrate", "expected CONFIG.yaml and DATA.csv", kUsage);
  }
  // The run's time goes into the result: a bad SOURCE_DATE_EPOCH is refused before any work.
  if (auto epoch = SourceDateEpoch(); !epoch.ok()) return Fail("calibrate", epoch.status());
  const std::string config_path = flags->positional()[0];
  const std::string data_path = flags->positional()[1];
  // Every input is hashed as it is read (provenance: the digests of the bytes parsed).
  const InputDigestScope digests;
  auto config = LoadConfigFile(config_path);
  if (!config.ok()) return Fail("calibrate", config.status());
  Config c = *config;
  if (std::optional<int> bad = ApplyFlags(*flags, &c)) return *bad;
  if (Status s = c.Validate(); !s.ok()) return Fail("calibrate", s);
  const std::string out_path = flags->Get("-o");
  const std::string report_path = flags->Get("--report");
  // Every input, including a scheme file the flags or the config name; the
  // outputs are checked against them and each other before any work.
  std::vector<std::string> inputs = {config_path, data_path};
  if (c.ingest.scheme != "eight" && c.ingest.scheme != "twelve") inputs.push_back(c.ingest.scheme);
  if (!c.noise.model_path.empty()) inputs.push_back(c.noise.model_path);
  if (Status s = CheckOutputs({out_path, report_path}, {"-o", "--report"}, inputs); !s.ok()) {
    return Fail("calibrate", s);
  }

  ProgressLine reading("reading " + data_path, "MB");  // a terminal only
  c.ingest.columns.progress = reading.Callback();
  auto obs = LoadObservations(data_path, c.ingest);
  reading.Done();
  if (!obs.ok()) return Fail("calibrate", obs.status());
  for (const auto& note : obs->data.notes) std::cerr << "note: " << note << "\n";
  PrintIntervals(*obs);
  Expected<CalibrationResult> result = Calibrate(*obs, c);
  if (!result.ok()) return Fail("calibrate", result.status());
  // Where the result came from: the inputs' digests as they were read.
  std::vector<std::pair<std::string, std::string>> roles = {{"config", config_path},
                                                            {"data", data_path}};
  if (c.ingest.scheme != "eight" && c.ingest.scheme != "twelve")
    roles.push_back({"scheme", c.ingest.scheme});
  if (!c.noise.model_path.empty()) roles.push_back({"noise_model", c.noise.model_path});
  std::vector<std::string> argv = {"abical", "calibrate"};
  argv.insert(argv.end(), args.begin(), args.end());
  auto provenance = RecordProvenance(JoinCommandLine(argv), roles, config_path, c.unit);
  if (!provenance.ok()) return Fail("calibrate", provenance.status());
  result->provenance = *provenance;
  for (const auto& w : result->warnings) std::cerr << "warning: " << w << "\n";
  std::cout << FormatSummary(*result);
  std::optional<SplitCheck> split;
  if (flags->Has("--split-check")) {
    ProgressLine progress("split check", "fits");
    SplitCheckOptions so;
    so.progress = progress.Callback();
    auto check = CheckSplit(*obs, c, so);
    progress.Done();
    if (!check.ok()) return Fail("calibrate", check.status());
    split = std::move(*check);
    std::cout << FormatSplitCheck(*split);
  }
  if (!out_path.empty()) {
    const Expected<std::string> text = OutputText(
        *flags, ResultFileText(*result, *obs) + (split ? SplitCheckToYaml(*split) : std::string()));
    if (!text.ok()) return Fail("calibrate", text.status());
    Status s = WriteFileAtomic(out_path, *text, inputs);
    if (!s.ok()) return Fail("calibrate", s);
    std::cout << "result written to " << out_path << "\n";
  }
  if (!report_path.empty()) {
    ReportOptions ro;
    ro.qa = QaInputsFromConfig(c);
    ro.gravity_local = c.gravity.local;
    ro.limits = c.qa;
    ro.limits_source = config_path;
    ro.result_source = out_path.empty() ? data_path : out_path;
    ro.split_check = split ? &*split : nullptr;
    const Report rep = RenderReport(*result, ro);
    for (const auto& n : rep.notes) std::cerr << "note: " << n << "\n";
    std::vector<std::string> report_inputs = inputs;
    if (!out_path.empty()) report_inputs.push_back(out_path);
    Status s = WriteFileAtomic(report_path, rep.html, report_inputs);
    if (!s.ok()) return Fail("calibrate", s);
    std::cout << FormatVerdict(rep.verdict);
    std::cout << "report written to " << report_path
              << (rep.QaPassed() ? "" : " (QA FAILED: see the report)") << "\n";
    // One rule with `abical report` and `compare`: exit 1 when a QA check fails.
    if (!rep.QaPassed()) return 1;
  }
  // A split check that does not pass is a failed check, like a QA limit.
  if (split && !split->Passed()) return 1;
  return 0;
}

}  // namespace abical::cli
