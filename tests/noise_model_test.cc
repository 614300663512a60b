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

#include "abical/calibrate.h"
#include "abical/config.h"
#include "abical/design.h"
#include "abical/model.h"
#include "abical/noise.h"
#include "abical/result.h"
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
// `run_mean`: the coloured noise's (flicker, random walk) mean over the run,
// from the first position's start to the last one's end, per axis: the part
// of the bias that the bias instability moved during the run (the bias a
// calibration measures is the bias of its run: docs/noise-model.md).
Dataset SimulateRun(const Calibration& truth, const Scheme& scheme, const NoiseModel& noise,
                    double dwell_s, double tau0, uint64_t seed, Eigen::Vector3d* run_mean) {
  const long per_dwell = std::lround(dwell_s / tau0), per_move = std::lround(kMoveS / tau0);
  const long np = static_cast<long>(scheme.positions.size());
  const long n = np * (per_dwell + per_move);
  const long run_first = per_move, run_last = n;  // [first position's start, last one's end)
  std::vector<double> y[3];
  for (int i = 0; i < 3; ++i) {
    // The white part and the coloured part drawn apart: the run mean is the coloured one's.
    AxisNoise white, coloured = noise.axis[i];
    white.white = coloured.white;
    coloured.white = {};
    y[i] = SimulateNoise(white, tau0, n, seed * 6 + i);
    const std::vector<double> c = SimulateNoise(coloured, tau0, n, seed * 6 + 3 + i);
    double sum = 0.0;
    for (long j = 0; j < n; ++j) y[i][j] += c[j];
    for (long j = run_first; j < run_last; ++j) sum += c[j];
    (*run_mean)[i] = sum / double(run_last - run_first);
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

// Per parameter (the 12 of the linear model, canonical order): the spread of
// the estimates about the truth (the bias about the run's own) and the mean
// reported sigma.
struct Spread {
  std::vector<ParamId> ids;
  std::vector<double> sd, reported;
  std::string noise_correlation;
  double mean_chi2 = 0.0;  // over the runs, for fit.dof
  int dof = 0;
};

Spread MonteCarlo(const Calibration& truth, const Scheme& scheme, const NoiseModel& noise,
                  double dwell_s, double tau0, bool use_model, int trials) {
  Config c;
  c.model.type = "linear";
  if (use_model) c.noise.model = std::make_shared<const NoiseModel>(noise);
  c.noise.model_path = use_model ? "model" : "";
  Spread s;
  for (ParamId id : TriadLinearParams()) s.ids.push_back(id);
  const size_t p = s.ids.size();
  std::vector<double> sum(p, 0.0), sq(p, 0.0);
  s.reported.assign(p, 0.0);
  for (int t = 0; t < trials; ++t) {
    Eigen::Vector3d run_mean;
    auto r = FitWithConfig(SimulateRun(truth, scheme, noise, dwell_s, tau0, 100 + t, &run_mean), c);
    EXPECT_TRUE(r.ok()) << r.status().message();
    if (!r.ok()) return s;
    s.noise_correlation = r->fit.noise_correlation;
    s.mean_chi2 += r->fit.chi2 / trials;
    s.dof = r->fit.dof;
    for (size_t k = 0; k < p; ++k) {
      const ParamId id = s.ids[k];
      // The bias against the run's own (scale 1: output units are g).
      const bool bias = BlockOf(id) == Block::kBias;
      const double e = r->calibration.Get(id) - truth.Get(id) - (bias ? run_mean[k] : 0.0);
      sum[k] += e, sq[k] += e * e;
      s.reported[k] += r->Sigma(id) / trials;
    }
  }
  for (size_t k = 0; k < p; ++k)
    s.sd.push_back(std::sqrt((sq[k] - sum[k] * sum[k] / trials) / (trials - 1)));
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
  std::vector<double> predicted;  // the design's sigma at the dwell, per parameter
  double dwell = 0;
  bool has_floor = false;
  Spread with, without;  // calibrate with the noise model, and with sigma^2 / n
};

// The design's advice for `target` (eight scheme, 10 s moves), then Monte
// Carlo runs at that dwell fitted by calibrate's path, with the noise model
// and without it (sigma^2 / n). Prints one line per parameter.
Regime RunRegime(const std::string& target, double tau0, int trials,
                 const NoiseModel& noise = QuartzFlexNoise(), bool plain = true) {
  Regime g;
  const Scheme scheme = EightPositionScheme(kOptimalTiltDeg);
  DesignModel base;
  base.nominal_scale = 1.0;
  auto targets = ParseSigmaTargets(target);
  EXPECT_TRUE(targets.ok());
  auto d = DesignDwell(scheme.positions, base, noise, *targets, kMoveS);
  EXPECT_TRUE(d.ok() && d->reached);
  if (!d.ok()) return g;
  g.dwell = std::ceil(d->dwell_s / tau0) * tau0;  // whole samples
  g.has_floor = d->has_floor;
  // (the prediction at the advised dwell: the simulated one is at most tau0 longer)
  for (const ParamSigma& ps : d->analysis.sigma) g.predicted.push_back(ps.sigma);
  g.with = MonteCarlo(Truth(), scheme, noise, g.dwell, tau0, true, trials);
  g.without = plain ? MonteCarlo(Truth(), scheme, noise, g.dwell, tau0, false, trials) : g.with;
  std::printf(
      "%s: dwell %.1f s (advised %.2f s, floor %s %.0f s), %d runs; mean chi2 %.2f for %d dof\n",
      target.c_str(), g.dwell, d->dwell_s, g.has_floor ? "at" : "none", d->floor_dwell_s, trials,
      g.with.mean_chi2, g.with.dof);
  for (size_t k = 0; k < g.with.ids.size() && k < g.predicted.size(); ++k) {
    std::printf(
        "  %-7s design %.3g  MC %.3g  reported %.3g  (s^2/n %.3g): MC/design %.3f "
        "reported/MC %.3f\n",
        ParamName(g.with.ids[k]), g.predicted[k], g.with.sd[k], g.with.reported[k],
        plain ? g.without.reported[k] : NAN, g.with.sd[k] / g.predicted[k],
        g.with.reported[k] / g.with.sd[k]);
  }
  return g;
}

// Below the white/flicker crossover (230 s; dwell 35 s): the advised
// dwell's predicted sigma and calibrate's reported sigma (noise model) against
// the spread of 150 simulated runs at that dwell (a standard deviation from
// 150 runs: 5.8 % sampling error; 3 of it allowed). The bias is compared with
// the run's own bias (what a calibration measures: the instability moves it).
// A bias target alone has no floor: the bias of the run keeps improving with
// the dwell (the flicker's share of it is the run's own bias).
TEST(NoiseModel, DwellAdviceAndCalibrateSigmaAgainstMonteCarlo) {
  const int trials = 150;
  const double tol = 3.0 / std::sqrt(2.0 * (trials - 1));
  const Regime g = RunRegime("bias:1.2ug", 0.1, trials);
  EXPECT_FALSE(g.has_floor);
  ASSERT_EQ(g.predicted.size(), 12u);
  const int bias_x = 0, scale_x = 3, mis_xy = 6;
  EXPECT_NEAR(g.with.sd[bias_x] / g.predicted[bias_x], 1.0, tol);
  EXPECT_NEAR(g.with.reported[bias_x] / g.with.sd[bias_x], 1.0, tol);
  EXPECT_NEAR(g.with.reported[scale_x] / g.with.sd[scale_x], 1.0, tol);
  EXPECT_NEAR(g.with.reported[mis_xy] / g.with.sd[mis_xy], 1.0, tol);
}

// Past the crossover (the advice 383 s, flicker-dominated), the position
// means' errors correlated across positions: the design's predicted sigma and
// calibrate's reported sigma of every one of the 12 parameters against the
// spread of 200 simulated runs at the advised dwell (5 % sampling error on a
// standard deviation; 0.15 allowed), the bias against the run's own. The
// means taken as independent (sigma^2 / n, no model) are far optimistic for
// the contrasts (scale, misalignment).
TEST(NoiseModel, FlickerRegimeAgainstMonteCarlo) {
  const int trials = 200;
  const Regime g = RunRegime("bias:0.45ug,scale:1.75ppm,mis:0.36arcsec", 0.5, trials);
  EXPECT_GT(g.dwell, 230.0);  // past the crossover
  EXPECT_TRUE(g.has_floor);
  EXPECT_EQ(g.with.noise_correlation, "full");
  ASSERT_EQ(g.predicted.size(), 12u);
  for (size_t k = 0; k < 12; ++k) {
    EXPECT_NEAR(g.with.sd[k] / g.predicted[k], 1.0, 0.15) << ParamName(g.with.ids[k]);
    EXPECT_NEAR(g.with.reported[k] / g.with.sd[k], 1.0, 0.15) << ParamName(g.with.ids[k]);
  }
  for (size_t k = 3; k < 12; ++k)
    EXPECT_LT(g.without.reported[k] / g.with.sd[k], 0.75) << ParamName(g.with.ids[k]);
}

// White noise, flicker and a random walk (K = 3e-8 g sqrt(Hz): its Allan
// deviation meets the flicker floor at 2200 s, and its share of the contrasts
// grows with the run), the advice past the white/flicker crossover (284 s):
// the same check as above, 200 runs, every parameter within 0.15.
TEST(NoiseModel, RandomWalkRegimeAgainstMonteCarlo) {
  NoiseModel noise = QuartzFlexNoise();
  for (AxisNoise& a : noise.axis) a.random_walk = {true, 3e-8, 0.0};
  const int trials = 200;
  const Regime g =
      RunRegime("bias:0.42ug,scale:2.5ppm,mis:0.5arcsec", 0.5, trials, noise, /*plain=*/false);
  EXPECT_GT(g.dwell, 230.0);
  ASSERT_EQ(g.predicted.size(), 12u);
  for (size_t k = 0; k < 12; ++k) {
    EXPECT_NEAR(g.with.sd[k] / g.predicted[k], 1.0, 0.15) << ParamName(g.with.ids[k]);
    EXPECT_NEAR(g.with.reported[k] / g.with.sd[k], 1.0, 0.15) << ParamName(g.with.ids[k]);
  }
}

// The full (Ceres) fit, calibrate's default, carries the same covariance as
// the linear fit with the noise model's correlation, also when its output
// unit is normalised (scale 2.5 output units per g: the noise model in
// output units is scaled with the data).
TEST(NoiseModel, FullFitCarriesTheCorrelationAsTheLinearFit) {
  NoiseModel noise = QuartzFlexNoise();
  for (AxisNoise& a : noise.axis) a.white.value *= 2.5, a.bias_instability.value *= 2.5;
  Calibration truth = Truth();
  for (int i = 0; i < 3; ++i) truth.scale[i] = 2.5, truth.bias[i] *= 2.5;
  Eigen::Vector3d run_mean;
  const Dataset data =
      SimulateRun(truth, EightPositionScheme(kOptimalTiltDeg), noise, 383.5, 0.5, 9, &run_mean);
  Config c;
  c.noise.model = std::make_shared<const NoiseModel>(noise);
  c.noise.model_path = "model";
  c.model.type = "linear";
  auto linear = FitWithConfig(data, c);
  c.model.type = "full";
  auto full = FitWithConfig(data, c);
  ASSERT_TRUE(linear.ok() && full.ok());
  EXPECT_EQ(linear->fit.noise_correlation, "full");
  EXPECT_EQ(full->fit.noise_correlation, "full");
  for (ParamId id : TriadLinearParams())
    EXPECT_NEAR(full->Sigma(id) / linear->Sigma(id), 1.0, 2e-3) << ParamName(id);
  // Not the independent means' sigma (the linear fit's, which has no misfit
  // step): the scale's is ~2x that (docs/noise-model.md).
  c.noise.model = nullptr;
  c.model.type = "linear";
  auto plain = FitWithConfig(data, c);
  ASSERT_TRUE(plain.ok());
  EXPECT_GT(full->Sigma(pid::kScaleX) / plain->Sigma(pid::kScaleX), 1.5);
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

// Targets out of reach under flicker: the design reports the floor dwell
// (within 5 % of the best ratio), not the grid's longest dwell.
TEST(NoiseModel, UnreachableTargetsAreReportedAtTheFloorDwell) {
  NoiseModel m = QuartzFlexNoise();
  DesignModel base;
  auto targets = ParseSigmaTargets("mis:0.01arcsec");
  ASSERT_TRUE(targets.ok());
  auto d = DesignDwell(EightPositionScheme(kOptimalTiltDeg).positions, base, m, *targets, kMoveS);
  ASSERT_TRUE(d.ok()) << d.status().message();
  EXPECT_FALSE(d->reached);
  ASSERT_TRUE(d->has_floor);
  EXPECT_EQ(d->dwell_s, d->floor_dwell_s);
  EXPECT_LT(d->dwell_s, 1e5);
  double worst = 0.0;
  for (const auto& s : d->analysis.sigma)
    if (s.id >= ParamId::kMisXY && s.id <= ParamId::kMisZY)
      worst = std::max(worst, std::abs(s.sigma_people) / 0.01);
  EXPECT_LE(worst, 1.05 * d->floor_ratio * (1 + 1e-9));
  EXPECT_GE(worst, d->floor_ratio * (1 - 1e-9));
}

// Each axis its own noise: white noise twice as large on x gives x's
// parameters twice the sigma of y's (the closed form of the eight scheme).
TEST(NoiseModel, DesignUsesEachAxisOwnNoise) {
  NoiseModel m;
  for (auto& a : m.axis) a.white = {true, 2e-5, 0.0};
  m.axis[0].white.value = 4e-5;
  DesignModel base;
  auto targets = ParseSigmaTargets("bias_y:5ug");
  ASSERT_TRUE(targets.ok());
  auto d = DesignDwell(EightPositionScheme(kOptimalTiltDeg).positions, base, m, *targets, 10.0);
  ASSERT_TRUE(d.ok()) << d.status().message();
  EXPECT_NEAR(d->dwell_s, 2e-5 * 2e-5 / (8 * 25e-12), 1e-6 * d->dwell_s);
  EXPECT_NEAR(std::abs(d->analysis.sigma[0].sigma_people), 10.0, 1e-6);  // bias_x
  EXPECT_NEAR(std::abs(d->analysis.sigma[1].sigma_people), 5.0, 1e-6);
  EXPECT_NEAR(std::abs(d->analysis.sigma[2].sigma_people), 5.0, 1e-6);
}

// The floor dwell is where the worst sigma / target comes within 5 % of its
// smallest over the dwell (white + flicker: the contrasts' floor).
TEST(NoiseModel, FloorDwellIsWithinFivePercentOfTheBestRatio) {
  DesignModel base;
  auto targets = ParseSigmaTargets("mis:1arcsec");
  ASSERT_TRUE(targets.ok());
  const auto positions = EightPositionScheme(kOptimalTiltDeg).positions;
  auto d = DesignDwell(positions, base, QuartzFlexNoise(), *targets, 10.0);
  ASSERT_TRUE(d.ok()) << d.status().message();
  ASSERT_TRUE(d->has_floor);
  double best = INFINITY;
  for (const auto& c : d->curve) best = std::min(best, c.second);
  EXPECT_NEAR(d->floor_ratio, best, 0.0);
  // Below the floor dwell the ratio is above 1.05 x the best, beyond it below.
  for (const auto& c : d->curve) {
    if (c.first < d->floor_dwell_s * 0.999) EXPECT_GT(c.second, 1.05 * best) << c.first;
    if (c.first > d->floor_dwell_s * 1.001 && c.first < 1e4) {
      EXPECT_LE(c.second, 1.05 * best) << c.first;
    }
  }
  EXPECT_GT(d->floor_dwell_s, 100.0);
  EXPECT_NEAR(d->bias_instability_sigma, 0.664 * 2e-6, 0.001 * 2e-6);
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
  EXPECT_NE(text.find("noise_correlation: full"), std::string::npos) << text;
  auto back = LoadResultFile(dir.File("r.yaml"));
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->fit.noise_correlation, "full");
  std::string bad = text;
  bad.replace(bad.find("noise_correlation: full"), 23, "noise_correlation: some");
  EXPECT_FALSE(ParseResultYaml(bad, "bad.yaml").ok());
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
  // (a bias target alone can always be met: the bias of the run has no
  // floor; the flicker floors the contrasts)
  EXPECT_EQ(
      test::RunCli("design --noise " + dir.File("n.yaml") + " --target mis:0.01arcsec").exit_code,
      1);
  EXPECT_EQ(test::RunCli("design --noise " + dir.File("n.yaml") + " --target bias:5ppm").exit_code,
            2);
  EXPECT_EQ(test::RunCli("design --target bias:5ug").exit_code, 2);
}

}  // namespace
}  // namespace abical
