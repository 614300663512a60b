// The noise model in design and calibrate (design_dwell.h, noise.model):
// the dwell advice and the calibration's sigma against Monte Carlo runs of the
// same coloured noise.
#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "abical/allan.h"
#include "abical/calibrate.h"
#include "abical/config.h"
#include "abical/design_dwell.h"
#include "abical/scheme.h"
#include "test_support.h"

namespace abical {
namespace {

// White 20 ug/sqrt(Hz) and a bias instability of 2 ug (floor 1.33 ug, met
// by the white noise near 230 s).
NoiseModel QuartzFlexNoise() {
  NoiseModel m;
  for (auto& a : m.axis) {
    a.white = {true, 2e-5, 0.0};
    a.bias_instability = {true, 2e-6, 0.0};
  }
  return m;
}

constexpr double kMoveS = 10.0;  // the table's move between positions

// One simulated run of the eight scheme: every axis' noise continuous over the
// whole run (moves too), each position the mean of its dwell.
// `run_mean`: the noise's mean over the whole run, per axis: the part of the
// bias that the bias instability moved during the run (the bias a calibration
// measures is the bias of its run).
Dataset SimulateRun(const Calibration& truth, const Scheme& scheme, const NoiseModel& noise,
                    double dwell_s, double tau0, uint64_t seed, Eigen::Vector3d* run_mean) {
  const long per_dwell = std::lround(dwell_s / tau0), per_move = std::lround(kMoveS / tau0);
  const long n = static_cast<long>(scheme.positions.size()) * (per_dwell + per_move);
  std::vector<double> y[3];
  for (int i = 0; i < 3; ++i) {
    // The white part and the coloured part drawn apart: the run mean is the coloured one's.
    AxisNoise white, coloured = noise.axis[i];
    white.white = coloured.white;
    coloured.white = {};
    y[i] = SimulateNoise(white, tau0, n, seed * 6 + i);
    const std::vector<double> c = SimulateNoise(coloured, tau0, n, seed * 6 + 3 + i);
    double sum = 0.0;
    for (long j = 0; j < n; ++j) y[i][j] += c[j], sum += c[j];
    (*run_mean)[i] = sum / double(n);
  }
  Dataset d;
  d.source = "mc";
  for (size_t k = 0; k < scheme.positions.size(); ++k) {
    const Position& pos = scheme.positions[k];
    PositionData p;
    p.label = std::to_string(k + 1);
    p.tilt_deg = pos.tilt_deg, p.rotary_deg = pos.rotary_deg;
    const long first = static_cast<long>(k) * (per_dwell + per_move) + per_move;
    const Eigen::Vector3d v = PredictOutput(truth, pos.tilt_deg, pos.rotary_deg);
    Eigen::Vector3d sum = Eigen::Vector3d::Zero(), sq = Eigen::Vector3d::Zero();
    for (long j = first; j < first + per_dwell; ++j)
      for (int i = 0; i < 3; ++i) sum[i] += y[i][j], sq[i] += y[i][j] * y[i][j];
    p.count = per_dwell;
    const Eigen::Vector3d mean = sum / double(per_dwell);
    p.mean = v + mean;
    p.stddev = ((sq - double(per_dwell) * mean.cwiseProduct(mean)) / double(per_dwell - 1))
                   .cwiseMax(0.0)
                   .cwiseSqrt();
    p.time_first_s = first * tau0;
    p.time_last_s = (first + per_dwell - 1) * tau0;
    p.temp_mean_c = p.temp_min_c = p.temp_max_c = NAN;
    p.first_line = first + 2, p.last_line = first + per_dwell + 1;
    d.positions.push_back(p);
    d.total_samples += per_dwell;
  }
  return d;
}

struct Spread {
  double sd_bias = 0, sd_scale = 0, sd_mis = 0;     // spread of the estimates
  double rep_bias = 0, rep_scale = 0, rep_mis = 0;  // mean reported sigma
};

Spread MonteCarlo(const Calibration& truth, const Scheme& scheme, const NoiseModel& noise,
                  double dwell_s, double tau0, bool use_model, int trials) {
  Config c;
  c.model.type = "linear";
  if (use_model) c.noise.model = std::make_shared<const NoiseModel>(noise);
  c.noise.model_path = use_model ? "model" : "";
  Spread s;
  double sum[3] = {0, 0, 0}, sq[3] = {0, 0, 0};
  const ParamId ids[3] = {pid::kBiasX, pid::kScaleX, pid::kMisXY};
  for (int t = 0; t < trials; ++t) {
    Eigen::Vector3d run_mean;
    auto r = FitWithConfig(SimulateRun(truth, scheme, noise, dwell_s, tau0, 100 + t, &run_mean), c);
    EXPECT_TRUE(r.ok()) << r.status().message();
    if (!r.ok()) return s;
    for (int k = 0; k < 3; ++k) {
      // The bias against the run's own (scale 1: output units are g).
      const double e =
          r->calibration.Get(ids[k]) - truth.Get(ids[k]) - (k == 0 ? run_mean[0] : 0.0);
      sum[k] += e, sq[k] += e * e;
    }
    s.rep_bias += r->Sigma(pid::kBiasX) / trials;
    s.rep_scale += r->Sigma(pid::kScaleX) / trials;
    s.rep_mis += r->Sigma(pid::kMisXY) / trials;
  }
  auto sd = [&](int k) { return std::sqrt((sq[k] - sum[k] * sum[k] / trials) / (trials - 1)); };
  s.sd_bias = sd(0), s.sd_scale = sd(1), s.sd_mis = sd(2);
  return s;
}

Calibration Truth() {
  Calibration c;
  for (int i = 0; i < 3; ++i) c.scale[i] = 1.0;  // output in g
  c.bias[0] = 2e-3, c.bias[1] = -1e-3, c.bias[2] = 5e-4;
  c.mis[0] = 1e-4;
  return c;
}

struct Regime {
  double sd_predicted = 0;  // the design's bias_x sigma at the dwell
  double dwell = 0, floor = 0;
  Spread with, without;  // calibrate with the noise model, and with sigma^2 / n
};

Regime RunRegime(const std::string& target, double tau0, int trials) {
  Regime g;
  const Scheme scheme = EightPositionScheme(kOptimalTiltDeg);
  DesignModel base;
  base.nominal_scale = 1.0;
  auto targets = ParseSigmaTargets(target);
  EXPECT_TRUE(targets.ok());
  const NoiseModel noise = QuartzFlexNoise();
  auto d = DesignDwell(scheme.positions, base, noise, *targets, kMoveS);
  EXPECT_TRUE(d.ok() && d->reached && d->has_floor);
  if (!d.ok()) return g;
  g.dwell = std::ceil(d->dwell_s / tau0) * tau0;  // whole samples
  g.floor = d->floor_dwell_s;
  g.sd_predicted = d->analysis.sigma[0].sigma;  // bias_x, file units
  g.with = MonteCarlo(Truth(), scheme, noise, g.dwell, tau0, true, trials);
  g.without = MonteCarlo(Truth(), scheme, noise, g.dwell, tau0, false, trials);
  std::printf(
      "%s: dwell %.1f s (floor %.0f s). bias: design %.3g MC %.3g reported %.3g "
      "(s^2/n %.3g); scale: MC %.3g reported %.3g (s^2/n %.3g); mis: MC %.3g reported "
      "%.3g (s^2/n %.3g)\n",
      target.c_str(), g.dwell, g.floor, g.sd_predicted, g.with.sd_bias, g.with.rep_bias,
      g.without.rep_bias, g.with.sd_scale, g.with.rep_scale, g.without.rep_scale, g.with.sd_mis,
      g.with.rep_mis, g.without.rep_mis);
  return g;
}

// Below the white/flicker crossover (dwell 41 s of 230 s): the advised
// dwell's predicted sigma and calibrate's reported sigma (noise model) against
// the spread of 150 simulated runs at that dwell (a standard deviation from
// 150 runs: 5.8 % sampling error; 3 of it allowed). The bias is compared with
// the run's own bias (what a calibration measures: the instability moves it).
TEST(NoiseModel, DwellAdviceAndCalibrateSigmaAgainstMonteCarlo) {
  const int trials = 150;
  const double tol = 3.0 / std::sqrt(2.0 * (trials - 1));
  const Regime g = RunRegime("bias:1.2ug", 0.1, trials);
  EXPECT_NEAR(g.with.sd_bias / g.sd_predicted, 1.0, tol);
  EXPECT_NEAR(g.with.rep_bias / g.with.sd_bias, 1.0, tol);
  EXPECT_NEAR(g.with.rep_scale / g.with.sd_scale, 1.0, tol);
  EXPECT_NEAR(g.with.rep_mis / g.with.sd_mis, 1.0, tol);
}

// Past the crossover (dwell 359 s, flicker-dominated): what the model does
// NOT capture, measured (docs/noise.md): the position means' errors are
// correlated between positions, so the bias (common mode) is 1.6x better than
// predicted and the contrasts (scale, mis) up to ~20 % worse; sigma^2 / n is
// optimistic for them by ~2x. Checked as bounds with 60 runs (9 % sampling error).
TEST(NoiseModel, FlickerRegimeLimitsOfTheModel) {
  const Regime g = RunRegime("bias:0.6ug", 0.5, 60);
  EXPECT_LT(g.with.sd_bias / g.sd_predicted, 0.85);    // conservative on the bias
  EXPECT_GT(g.with.rep_scale / g.with.sd_scale, 0.7);  // model: at most ~30 % optimistic
  EXPECT_GT(g.with.rep_mis / g.with.sd_mis, 0.7);
  EXPECT_LT(g.without.rep_scale / g.with.sd_scale, 0.7);  // sigma^2 / n: far more
  EXPECT_LT(g.without.rep_mis / g.with.sd_mis, 0.7);
}

TEST(NoiseModel, TargetsParse) {
  auto t = ParseSigmaTargets("bias:5ug,mis:2arcsec,scale:10ppm,bias_z:3ug");
  ASSERT_TRUE(t.ok()) << t.status().message();
  ASSERT_EQ(t->size(), 4u);
  EXPECT_EQ((*t)[0].params.size(), 3u);
  EXPECT_EQ((*t)[1].params.size(), 6u);
  EXPECT_EQ((*t)[3].params.size(), 1u);
  EXPECT_FALSE(ParseSigmaTargets("bias:5ppm").ok());
  EXPECT_FALSE(ParseSigmaTargets("bias:-1ug").ok());
  EXPECT_FALSE(ParseSigmaTargets("tilt:5ug").ok());
  EXPECT_FALSE(ParseSigmaTargets("").ok());
}

// White noise alone: the dwell for a bias target is the closed form of the
// eight scheme, and there is no floor.
TEST(NoiseModel, WhiteNoiseHasNoFloor) {
  NoiseModel m;
  for (auto& a : m.axis) a.white = {true, 2e-5, 0.0};
  DesignModel base;
  auto targets = ParseSigmaTargets("bias:5ug");
  ASSERT_TRUE(targets.ok());
  auto d = DesignDwell(EightPositionScheme(kOptimalTiltDeg).positions, base, m, *targets, 0.0);
  ASSERT_TRUE(d.ok()) << d.status().message();
  EXPECT_TRUE(d->reached);
  EXPECT_FALSE(d->has_floor);
  EXPECT_NEAR(std::abs(d->analysis.sigma[0].sigma_people), 5.0, 1e-6);
  // sigma_bias = sigma_mean / sqrt(8) for the eight scheme: N^2 / T = 8 x 25 ug^2.
  EXPECT_NEAR(d->dwell_s, 2e-5 * 2e-5 / (8 * 25e-12), 1e-6 * d->dwell_s);
  EXPECT_NEAR(d->total_s, 8 * d->dwell_s, 1e-9);
}

TEST(NoiseModel, ParseRefusesBadFiles) {
  EXPECT_FALSE(ParseNoiseModelYaml("noise: {x: {}}", "t").ok());
  EXPECT_FALSE(ParseNoiseModelYaml("noise: 3", "t").ok());
  EXPECT_FALSE(ParseNoiseModelYaml("noise: {x: {white: {value: -1}}, y: {}, z: {}}", "t").ok());
  auto ok = ParseNoiseModelYaml(
      "noise:\n  x: {white: {value: 1e-5, sigma: 1e-7}, random_walk: {absent: true}}\n"
      "  y: {white: {value: 1e-5}}\n  z: {bias_instability: {value: 1e-6, tau_s: 10}}\n",
      "t");
  ASSERT_TRUE(ok.ok()) << ok.status().message();
  EXPECT_TRUE(ok->axis[0].white.present);
  EXPECT_FALSE(ok->axis[0].random_walk.present);
  EXPECT_NEAR(ok->MeanVariance(0, 4.0), 1e-10 / 4.0, 1e-22);
  EXPECT_NEAR(ok->axis[2].bias_instability_tau_s, 10.0, 0);
}

}  // namespace
}  // namespace abical

namespace abical {
namespace {

// calibrate --noise and noise.model (relative to the config): the model's
// variance at each dwell, sigma_source noise_model, the file recorded in the
// provenance; a log without time_s is refused.
TEST(NoiseModelCli, CalibrateTakesTheNoiseModel) {
  test::TempDir dir;
  test::WriteText(dir.File("n.yaml"),
                  "noise:\n  x: {white: {value: 4e-7}, bias_instability: {value: 2e-7}}\n"
                  "  y: {white: {value: 4e-7}}\n  z: {white: {value: 4e-7}}\n");
  test::WriteText(dir.File("c.yaml"), "noise:\n  model: n.yaml\n");
  const std::string data = test::SourceDir() + "/datasets/abi_eight.csv";
  auto r =
      test::RunCli("calibrate " + dir.File("c.yaml") + " " + data + " -o " + dir.File("r.yaml"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string text = test::ReadText(dir.File("r.yaml"));
  EXPECT_NE(text.find("sigma_source: noise_model"), std::string::npos);
  EXPECT_NE(text.find("role: \"noise_model\""), std::string::npos);
  r = test::RunCli("calibrate " + dir.File("c.yaml") + " " + data + " --noise " +
                   dir.File("missing.yaml"));
  EXPECT_EQ(r.exit_code, 2);
  // The same log without its time_s column: no dwell, refused naming time_s.
  std::string no_time;
  std::istringstream in(test::ReadText(data));
  for (std::string line; std::getline(in, line);) {
    size_t a = 0;
    for (int k = 0; k < 3; ++k) a = line.find(',', a) + 1;
    no_time += line.substr(0, a) + line.substr(line.find(',', a) + 1) + "\n";
  }
  test::WriteText(dir.File("nt.csv"), no_time);
  test::WriteText(dir.File("e.yaml"), "");
  r = test::RunCli("calibrate " + dir.File("e.yaml") + " " + dir.File("nt.csv"));
  ASSERT_EQ(r.exit_code, 0) << r.err;  // the log itself is fine
  r = test::RunCli("calibrate " + dir.File("e.yaml") + " " + dir.File("nt.csv") + " --noise " +
                   dir.File("n.yaml"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("time_s"), std::string::npos) << r.err;
}

TEST(NoiseModelCli, DesignDwell) {
  test::TempDir dir;
  test::WriteText(dir.File("n.yaml"),
                  "noise:\n  x: {white: {value: 2e-5}, bias_instability: {value: 1e-6}}\n"
                  "  y: {white: {value: 2e-5}, bias_instability: {value: 1e-6}}\n"
                  "  z: {white: {value: 2e-5}, bias_instability: {value: 1e-6}}\n");
  auto r = test::RunCli("design --scheme eight --noise " + dir.File("n.yaml") +
                        " --target bias:5ug,mis:2arcsec --move-s 30 -o " + dir.File("d.yaml"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("dwell per position: 2.0"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("floor: beyond"), std::string::npos) << r.out;
  EXPECT_NE(test::ReadText(dir.File("d.yaml")).find("dwell_s:"), std::string::npos);
  // Unreachable: exit 1. Bad target unit: exit 2. --target without --noise: exit 2.
  EXPECT_EQ(
      test::RunCli("design --noise " + dir.File("n.yaml") + " --target bias:0.01ug").exit_code, 1);
  EXPECT_EQ(test::RunCli("design --noise " + dir.File("n.yaml") + " --target bias:5ppm").exit_code,
            2);
  EXPECT_EQ(test::RunCli("design --target bias:5ug").exit_code, 2);
}

}  // namespace
}  // namespace abical
