// abical simulate --truth TRUTH.yaml [--scheme ...] --samples N --sigma S --seed K -o DATA.csv
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <utility>

#include "abical/config.h"
#include "abical/model.h"
#include "abical/simulate.h"
#include "abical/status.h"
#include "cli.h"

namespace abical::cli {
namespace {

const char kUsage[] =
    "abical simulate [CONFIG.yaml] --truth TRUTH.yaml [--scheme eight|twelve|FILE.yaml] "
    "[--tilt DEG] --samples N --sigma S [--angle-sigma-arcsec A] [--temps T1,T2,...] "
    "[--temp-noise C] --seed K -o DATA.csv "
    "[--continuous [--dwell S] [--dwell-jitter F] [--overshoot DEG] [--vibration V]]";

const std::vector<FlagSpec> kFlags = {
    {"--truth", true,
     "truth YAML: parameter names (docs/model.md) to values (angles rad; missing = 0, scale = 1)",
     "FILE"},
    {"--scheme", true, "eight, twelve or a scheme YAML (default: the config's plan.scheme)",
     "eight|twelve|FILE"},
    {"--tilt", true, "theta1 of the eight scheme in degrees (default 35.264)", "DEG", "35.264"},
    {"--samples", true, "samples per position (default: plan.samples_per_position)", "N"},
    {"--sigma", true, "per-sample output noise, 1 sigma, output units (default: noise.sigma)", "S"},
    {"--angle-sigma-arcsec", true, "angle-setting noise per position, 1 sigma (default: config)",
     "A"},
    {"--seed", true, "random seed (same seed, same file)", "K"},
    {"--rate", true, "sample rate for time_s in Hz (default 100)", "HZ", "100"},
    {"--temps", true,
     "temperature plateaus in degC, e.g. 25,60,100,150: the scheme at each, a temp_c column, "
     "and a truth that may hold thermal coefficients (bias_x_t1, ..., t_ref_c)",
     "T1,T2,..."},
    {"--temp-noise", true, "--temps: per-sample temperature noise, 1 sigma, degC (default 0)", "C",
     "0"},
    {"-o", true, "the CSV to write", "FILE.csv"},
    {"--continuous", false,
     "a continuous log (time_s,vx,vy,vz,temp_c; no position column) with table motion between "
     "the positions, as the acquisition system records it"},
    {"--dwell", true, "continuous: mean dwell per position in s (default 10)", "S", "10"},
    {"--dwell-jitter", true, "continuous: each dwell is dwell * (1 + F * U(-1,1)) (default 0)", "F",
     "0"},
    {"--overshoot", true, "continuous: arrival overshoot in deg (default 0.2)", "DEG", "0.2"},
    {"--vibration", true, "continuous: vibration while moving, output units (default 1e-3)", "V",
     "1e-3"},
};

// --temps T1,T2,...: the plateaus in degC; errors are usage errors.
Expected<std::vector<double>> ParseTemps(const std::string& list) {
  std::vector<double> temps;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ',')) {
    double t = 0.0;
    if (!ParseDecimal(item, &t) || std::abs(t) > limits::kMaxAbsTemperatureC) {
      return InvalidInput("--temps: '" + item + "' is not a temperature in degC (within +-" +
                          FormatDouble(limits::kMaxAbsTemperatureC) + ")");
    }
    if (temps.size() == static_cast<size_t>(limits::kMaxTemperaturePlateaus)) {
      return InvalidInput("--temps: more than " + std::to_string(limits::kMaxTemperaturePlateaus) +
                          " temperatures (the limit)");
    }
    temps.push_back(t);
  }
  if (temps.empty()) return InvalidInput("--temps: no temperatures");
  return temps;
}

// Writes the CSV `produce` makes, atomically, with every value checked finite
// before it is written (the flag ranges should see to it): after the header a
// number's text has no letter but e, and the plateau labels only C_
// (FormatDouble writes inf and nan in lower case). Nothing is written when
// one is not.
Status WriteFiniteCsv(
    const std::string& path,
    const std::function<void(const std::function<void(std::string_view)>&)>& produce,
    const std::vector<std::string>& inputs) {
  return WriteFileAtomicChecked(
      path,
      [&](const std::function<void(std::string_view)>& sink) {
        bool header = true, finite = true;
        produce([&](std::string_view piece) {
          const size_t body = header ? std::min(piece.find('\n'), piece.size()) : 0;
          header = header && body == piece.size();
          const std::string_view rest = piece.substr(body);
          if (rest.find("inf") != std::string_view::npos ||
              rest.find("nan") != std::string_view::npos)
            finite = false;
          if (finite) sink(piece);
        });
        if (finite) return Status::Ok();
        return InvalidInput(
            "the simulation gave a value that is not a finite number (a flag "
            "too large for the arithmetic); nothing written");
      },
      inputs);
}

// simulate --continuous: the log with table motion between the positions.
int RunContinuous(const Flags& flags, const Calibration& truth, const Scheme& scheme,
                  const SimulationOptions& o) {
  ContinuousSimulationOptions co;
  co.sample_rate_hz = o.sample_rate_hz;
  co.sigma = o.sigma;
  co.angle_sigma_arcsec = o.angle_sigma_arcsec;
  co.seed = o.seed;
  co.overshoot_deg = 0.2;
  co.vibration = 1e-3;
  struct Ranged {
    const char* flag;
    double* field;
    double min, max;
  };
  for (const Ranged& r :
       {Ranged{"--dwell", &co.dwell_s, 0.0, 1e300},  // bounded by the rows limit below
        Ranged{"--dwell-jitter", &co.dwell_jitter, 0.0, 1.0},
        Ranged{"--overshoot", &co.overshoot_deg, -limits::kMaxAbsTiltDeg, limits::kMaxAbsTiltDeg},
        Ranged{"--vibration", &co.vibration, 0.0, limits::kMaxNoiseSigma}}) {
    const char* flag = r.flag;
    double* field = r.field;
    auto v = flags.GetDoubleIn(flag, *field, r.min, r.max);
    if (!v.ok()) return UsageError("simulate", v.status().message(), kUsage);
    *field = *v;
  }
  if (!(co.dwell_s > 0) || co.dwell_jitter < 0 || co.dwell_jitter >= 1) {
    return UsageError("simulate", "--dwell must be > 0 and --dwell-jitter in [0, 1)", kUsage);
  }
  if (const double rows = ContinuousLogRows(scheme, co); !(rows <= limits::kMaxSimulatedRows)) {
    char b[96];
    std::snprintf(b, sizeof(b), "%.3g", rows);
    return Fail("simulate",
                InvalidInput("--continuous: the log would have about " + std::string(b) +
                             " rows (--dwell x positions x --rate); the limit is " +
                             std::to_string(static_cast<long long>(limits::kMaxSimulatedRows))));
  }
  Status s = WriteContinuousCsv(flags.Get("-o"), truth, scheme, co);
  if (!s.ok()) return Fail("simulate", s);
  std::cerr << "simulated a continuous log of " << scheme.positions.size() << " positions into "
            << flags.Get("-o") << "\n";
  return 0;
}

}  // namespace

int RunSimulate(const std::vector<std::string>& args) {
  for (const auto& a : args) {
    if (a == "--help" || a == "-h") {
      std::cout << HelpText(kUsage, "Writes a simulated run of the scheme through the model.",
                            kFlags);
      return 0;
    }
  }
  auto flags = Flags::Parse(args, kFlags);
  if (!flags.ok()) return UsageError("simulate", flags.status().message(), kUsage);
  Config c;
  if (flags->positional().size() == 1) {
    auto loaded = LoadConfigFile(flags->positional()[0]);
    if (!loaded.ok()) return Fail("simulate", loaded.status());
    c = *loaded;
  } else if (!flags->positional().empty()) {
    return UsageError("simulate", "at most one positional argument (the config)", kUsage);
  }
  if (!flags->Has("--truth")) return UsageError("simulate", "--truth is required", kUsage);
  if (!flags->Has("-o")) return UsageError("simulate", "-o DATA.csv is required", kUsage);
  if (!flags->Has("--seed")) return UsageError("simulate", "--seed is required", kUsage);
  std::vector<double> temps;
  if (flags->Has("--temps")) {
    auto parsed = ParseTemps(flags->Get("--temps"));
    if (!parsed.ok()) return UsageError("simulate", parsed.status().message(), kUsage);
    temps = std::move(*parsed);
  }
  auto temp_noise = flags->GetDoubleIn("--temp-noise", 0.0, 0.0, limits::kMaxTemperatureNoiseC);
  if (!temp_noise.ok()) return UsageError("simulate", temp_noise.status().message(), kUsage);
  Expected<ThermalTruth> thermal_truth = InvalidInput("no thermal truth");
  Expected<Calibration> truth = InvalidInput("no truth");
  if (!temps.empty()) {
    thermal_truth = LoadThermalTruthFile(flags->Get("--truth"));
    if (!thermal_truth.ok()) return Fail("simulate", thermal_truth.status());
  } else {
    truth = LoadTruthFile(flags->Get("--truth"));
    if (!truth.ok()) return Fail("simulate", truth.status());
  }
  // Ranges (limits.h) that keep every number of the log finite.
  auto tilt = flags->GetDoubleIn("--tilt", c.plan.tilt_deg, -limits::kMaxAbsTiltDeg,
                                 limits::kMaxAbsTiltDeg);
  auto samples =
      flags->GetCount("--samples", c.plan.samples_per_position, 1, limits::kMaxSamplesPerPosition);
  auto sigma = flags->GetDoubleIn("--sigma", c.noise.sigma, 0.0, limits::kMaxNoiseSigma);
  auto angle = flags->GetDoubleIn("--angle-sigma-arcsec", c.noise.angle_sigma_arcsec, 0.0,
                                  limits::kMaxAngleSigmaArcsec);
  auto seed = flags->GetSeed("--seed", 1);
  auto rate =
      flags->GetDoubleIn("--rate", 100.0, limits::kMinSampleRateHz, limits::kMaxSampleRateHz);
  for (const Status* s : {&tilt.status(), &samples.status(), &sigma.status(), &angle.status(),
                          &seed.status(), &rate.status()}) {
    if (!s->ok()) return UsageError("simulate", s->message(), kUsage);
  }
  SimulationOptions o;
  o.samples_per_position = *samples;
  o.sigma = *sigma;
  o.angle_sigma_arcsec = *angle;
  o.seed = *seed;
  o.sample_rate_hz = *rate;
  // The one check of the options (the Python module's too).
  if (Status v = o.Validate(); !v.ok()) return UsageError("simulate", v.message(), kUsage);
  auto scheme = ResolveScheme(flags->Get("--scheme", c.plan.scheme), *tilt);
  if (!scheme.ok()) return Fail("simulate", scheme.status());
  if (Status enough = CheckCalibrationScheme(*scheme, flags->Get("--scheme", c.plan.scheme));
      !enough.ok()) {
    return Fail("simulate", enough);
  }
  std::vector<std::string> inputs = {flags->Get("--truth")};
  if (!flags->positional().empty()) inputs.push_back(flags->positional()[0]);
  if (const std::string spec = flags->Get("--scheme", c.plan.scheme);
      spec != "eight" && spec != "twelve") {
    inputs.push_back(spec);
  }
  if (Status s = CheckOutputs({flags->Get("-o")}, {"-o"}, inputs); !s.ok()) {
    return Fail("simulate", s);
  }
  if (flags->Has("--continuous")) {
    if (!truth.ok()) {
      return UsageError("simulate", "--continuous does not combine with --temps", kUsage);
    }
    return RunContinuous(*flags, *truth, *scheme, o);
  }
  const double rows = static_cast<double>(scheme->positions.size()) *
                      static_cast<double>(std::max<size_t>(1, temps.size())) *
                      o.samples_per_position;
  if (rows > limits::kMaxSimulatedRows) {
    return Fail(
        "simulate",
        InvalidInput("--samples " + std::to_string(o.samples_per_position) + " x " +
                     std::to_string(scheme->positions.size()) + " positions" +
                     (temps.empty() ? "" : " x " + std::to_string(temps.size()) + " temperatures") +
                     " is " + FormatDouble(rows) + " rows; the limit is " +
                     std::to_string(static_cast<long long>(limits::kMaxSimulatedRows))));
  }
  // Streamed: the rows go to the temporary file as they are made.
  Status s = WriteFiniteCsv(
      flags->Get("-o"),
      [&](const std::function<void(std::string_view)>& sink) {
        if (temps.empty()) {
          SimulateCsvTo(*truth, *scheme, o, sink);
        } else {
          SimulateThermalCsvTo(*thermal_truth, *scheme, temps, o, *temp_noise, sink);
        }
      },
      inputs);
  if (!s.ok()) return Fail("simulate", s);
  std::cerr << "simulated " << scheme->positions.size() * std::max<size_t>(1, temps.size())
            << " positions x " << o.samples_per_position << " samples into " << flags->Get("-o")
            << "\n";
  return 0;
}

}  // namespace abical::cli
