// The thermal calibration (thermal.h) against simulated plateaus.
#include <cmath>
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>

#include "abical/config.h"
#include "abical/model.h"
#include "abical/noise.h"
#include "abical/result.h"
#include "abical/simulate.h"
#include "estimation/fit.h"
#include "estimation/thermal.h"
#include "test_support.h"
#include "util/stats.h"

// apply.h (issue: QA commands) may land after this test; the reading check
// runs once it is there.
#if __has_include("abical/apply.h")
#include "abical/apply.h"
#define ABICAL_HAVE_APPLY 1
#endif

namespace abical {
namespace {

// Noiseless data fits to the round-off of the model evaluation (relative
// to each parameter's scale: 1 for scales, 1e-3 output units for biases).
constexpr double kNoiselessTolerance = 1e-9;
// A coefficient within this many reported sigmas of the truth.
constexpr double kSigmaBound = 4.0;
// Pooled over seeds and coefficients, mean(z^2) of unit-variance z is 1;
// 8 seeds x ~40 coefficients (correlated within a fit) keep it within
// [0.6, 1.5] far beyond 4 sigma of its sampling spread.
constexpr double kMinMeanZ2 = 0.6, kMaxMeanZ2 = 1.5;

const std::vector<double> kPlateausC = {25, 60, 100, 150};

// A quartz-flex ABI's temperature dependence, in output units (mA, 1.25 mA/g):
// biases ~3 ug/degC, scales ~1e-5 relative/degC, misalignments ~0.1"/degC.
ThermalTruth Truth() {
  ThermalTruth t;
  t.base = test::QuartzFlexTruth();
  t.thermal.t_ref_c = 83.75;  // the mean of kPlateausC, which the fit takes as T_ref
  t.thermal.orders = {2, 2, 1, 0};
  t.thermal.terms = ThermalTermsFor(t.thermal.orders);
  const double as = kArcsecToRad;
  const double per_c[15] = {4e-6,     -3e-6,      5e-6,      1.5e-5,    -1.0e-5,   2.0e-5,
                            0.1 * as, -0.15 * as, 0.08 * as, 0.12 * as, -0.1 * as, 0.05 * as};
  for (ThermalTerm& term : t.thermal.terms) {
    const double linear = per_c[Index(term.param_id)];
    term.value = term.power == 1 ? linear : -linear * 5e-3;  // curvature ~ 0.5%/degC of slope
  }
  return t;
}

ThermalFitOptions Options() {
  ThermalFitOptions o;
  o.thermal.orders = {2, 2, 1, 0};
  return o;
}

Dataset Simulate(uint64_t seed, double sigma, const std::vector<double>& temps = kPlateausC) {
  auto scheme = ResolveScheme("eight", kOptimalTiltDeg);
  SimulationOptions so;
  so.samples_per_position = 100;
  so.sigma = sigma;
  so.seed = seed;
  return SimulateThermalDataset(Truth(), *scheme, temps, so);
}

// The true value of joint column `column` of a thermal result.
double TruthOf(const ThermalTruth& t, const CalibrationResult& r, int column) {
  const int n0 = static_cast<int>(r.estimated.size());
  if (column < n0) return t.base.Get(r.estimated[column]);
  const ThermalTerm& term = r.thermal.terms[column - n0];
  return t.thermal.terms[t.thermal.IndexOf(term.param_id, term.power)].value;
}

TEST(ThermalFit, NoiselessRecoversEveryCoefficient) {
  Dataset d = Simulate(1, 0.0);
  ThermalFitOptions o = Options();
  o.base.noise.sigma_floor = 1e-6;  // zero scatter otherwise refused
  auto r = FitThermal(d, o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->model, "thermal");
  EXPECT_DOUBLE_EQ(r->thermal.t_ref_c, 83.75);
  ASSERT_EQ(r->thermal.terms.size(), 18u);  // bias 2x3, scale 2x3, mis 1x6
  const ThermalTruth t = Truth();
  for (ParamId id : TriadLinearParams()) {
    const double unit = BlockOf(id) == Block::kBias ? 1e-3 : 1.0;
    EXPECT_NEAR(r->calibration.Get(id), t.base.Get(id), kNoiselessTolerance * unit)
        << ParamName(id);
  }
  for (const ThermalTerm& term : r->thermal.terms) {
    const double truth = t.thermal.terms[t.thermal.IndexOf(term.param_id, term.power)].value;
    // Per degC^k: a coefficient's effect over the 62.5 degC half-range is what is fitted.
    const double unit =
        (BlockOf(term.param_id) == Block::kBias ? 1e-3 : 1.0) / std::pow(62.5, term.power);
    EXPECT_NEAR(term.value, truth, kNoiselessTolerance * unit)
        << ThermalTermName(term.param_id, term.power);
  }
}

TEST(ThermalFit, NoisyRunsWithinReportedSigmaAndSpreadMatches) {
  const ThermalTruth t = Truth();
  double sum_z2 = 0.0;
  int count = 0;
  for (uint64_t seed = 1; seed <= 8; ++seed) {
    auto r = FitThermal(Simulate(seed, 1e-4), Options());
    ASSERT_TRUE(r.ok()) << r.status().message();
    const int n0 = static_cast<int>(r->estimated.size());
    const int n = n0 + static_cast<int>(r->thermal.terms.size());
    ASSERT_EQ(r->thermal.cov_estimated.rows(), n);
    EXPECT_LT(r->sigma_rel_diff, 0.05) << "Ceres and information-matrix sigmas agree";
    for (int c = 0; c < n; ++c) {
      const double value =
          c < n0 ? r->calibration.Get(r->estimated[c]) : r->thermal.terms[c - n0].value;
      const double sigma = std::sqrt(r->thermal.cov_estimated(c, c));
      ASSERT_GT(sigma, 0.0);
      const double z = (value - TruthOf(t, *r, c)) / sigma;
      EXPECT_LT(std::abs(z), kSigmaBound) << "seed " << seed << " column " << c;
      sum_z2 += z * z;
      ++count;
    }
  }
  const double mean_z2 = sum_z2 / count;
  EXPECT_GT(mean_z2, kMinMeanZ2);
  EXPECT_LT(mean_z2, kMaxMeanZ2);
}

// An angle-setting error the fit is not told of (20 arcsec per position):
// chi2 rejects the given noise model, and the thermal fit, which estimates
// no variance component, scales sigma by chi2 / dof (noise.misfit estimate
// or scale) so that the coefficients stay within their sigma; `none` keeps
// the rejected sigma, and the scaled ones are exactly sqrt(chi2 / dof) x
// those.
TEST(ThermalFit, RejectedNoiseModelScalesSigmaByChi2) {
  const ThermalTruth t = Truth();
  auto scheme = ResolveScheme("eight", kOptimalTiltDeg);
  double sum_z2 = 0.0, sum_z2_none = 0.0;
  int count = 0;
  for (uint64_t seed = 1; seed <= 8; ++seed) {
    SimulationOptions so;
    so.samples_per_position = 100;
    so.sigma = 1e-5;
    so.angle_sigma_arcsec = 20.0;
    so.seed = seed;
    const Dataset d = SimulateThermalDataset(t, *scheme, kPlateausC, so);
    ThermalFitOptions none = Options();
    none.base.noise.misfit = "none";
    auto r = FitThermal(d, Options());
    auto plain = FitThermal(d, none);
    ASSERT_TRUE(r.ok() && plain.ok()) << r.status().message();
    ASSERT_LT(Chi2SurvivalFunction(r->fit.chi2_given, r->fit.dof), 1e-6);
    EXPECT_NEAR(r->fit.misfit_scale, r->fit.chi2_given / r->fit.dof, 1e-12 * r->fit.misfit_scale);
    EXPECT_EQ(plain->fit.misfit_scale, 1.0);
    bool warned = false;
    for (const std::string& w : r->warnings)
      warned |= w.find("sqrt(chi2 / dof)") != std::string::npos;
    EXPECT_TRUE(warned);
    const int n = r->thermal.cov_estimated.rows();
    for (int c = 0; c < n; ++c) {
      const double value = c < static_cast<int>(r->estimated.size())
                               ? r->calibration.Get(r->estimated[c])
                               : r->thermal.terms[c - r->estimated.size()].value;
      const double sigma = std::sqrt(r->thermal.cov_estimated(c, c));
      const double sigma_none = std::sqrt(plain->thermal.cov_estimated(c, c));
      EXPECT_NEAR(sigma / sigma_none, std::sqrt(r->fit.misfit_scale), 1e-6 * sigma / sigma_none);
      const double e = value - TruthOf(t, *r, c);
      sum_z2 += e * e / (sigma * sigma);
      sum_z2_none += e * e / (sigma_none * sigma_none);
      ++count;
    }
  }
  std::printf("mean z^2: scaled %.3f, unscaled %.3f over %d\n", sum_z2 / count, sum_z2_none / count,
              count);
  // Scaled: mean z^2 near 1 (1.11 measured; the angle error is not white
  // across axes, so a scale is only an approximation); unscaled: ~9000.
  EXPECT_GT(sum_z2 / count, kMinMeanZ2);
  EXPECT_LT(sum_z2 / count, kMaxMeanZ2);
  EXPECT_GT(sum_z2_none / count, 10.0);
}

TEST(ThermalFit, IsothermalFitOfTheSameDataIsBiased) {
  const Dataset d = Simulate(3, 1e-4);
  auto thermal = FitThermal(d, Options());
  ASSERT_TRUE(thermal.ok()) << thermal.status().message();
  FullFitOptions fo;
  fo.noise.misfit = "none";  // not estimated (honest_sigma_test: noise.misfit estimate)
  auto iso = FitFull(d, fo);
  ASSERT_TRUE(iso.ok()) << iso.status().message();
  // The isothermal fit sees a bias averaged over the plateaus and a misfit
  // far beyond its noise model.
  const ThermalTruth t = Truth();
  const Calibration at_ref = t.thermal.At(t.base, 83.75);
  const double iso_err = std::abs(iso->calibration.Get(pid::kScaleZ) - at_ref.Get(pid::kScaleZ));
  EXPECT_GT(iso_err / iso->Sigma(pid::kScaleZ), 10.0);
  EXPECT_LT(iso->fit.p_value, 1e-6);
  EXPECT_GT(thermal->fit.p_value, 1e-4);
}

TEST(ThermalFit, TooFewPlateausRefused) {
  auto r = FitThermal(Simulate(1, 1e-4, {25, 150}), Options());
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kUnobservable);
  EXPECT_NE(r.status().message().find("thermal bias order 2 needs 3 distinct temperature "
                                      "plateaus, the data has 2"),
            std::string::npos)
      << r.status().message();
  // Plateaus closer than the tolerance are one.
  auto merged = FitThermal(Simulate(1, 1e-4, {25, 26, 150}), Options());
  ASSERT_FALSE(merged.ok());
  EXPECT_NE(merged.status().message().find("the data has 2"), std::string::npos);
}

TEST(ThermalFit, PositionWithoutTemperatureRefused) {
  Dataset d = Simulate(1, 1e-4);
  d.positions[5].temp_mean_c = NAN;
  auto r = FitThermal(d, Options());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("has no temp_c"), std::string::npos);
  EXPECT_NE(r.status().message().find(d.positions[5].label), std::string::npos);
}

TEST(ThermalFit, DriftDuringDwellIsFlagged) {
  Dataset d = Simulate(1, 1e-4);
  d.positions[2].temp_min_c = d.positions[2].temp_mean_c - 1.5;
  d.positions[2].temp_max_c = d.positions[2].temp_mean_c + 1.5;
  auto r = FitThermal(d, Options());
  ASSERT_TRUE(r.ok()) << r.status().message();
  int flagged = 0;
  for (const auto& w : r->warnings)
    flagged += w.find("temperature drifted 3 degC") != std::string::npos &&
               w.find(d.positions[2].label) != std::string::npos;
  EXPECT_EQ(flagged, 1);
}

TEST(ThermalFit, IntermediateTemperatureWithinItsSigma) {
  const ThermalTruth t = Truth();
  const double temp_c = 80.0;  // between plateaus
  const Calibration truth_at = t.thermal.At(t.base, temp_c);
  int checked = 0;
  for (uint64_t seed = 11; seed <= 14; ++seed) {
    auto r = FitThermal(Simulate(seed, 1e-4), Options());
    ASSERT_TRUE(r.ok()) << r.status().message();
    const CalibrationResult at = AtTemperature(*r, temp_c);
    for (ParamId id : at.estimated) {
      EXPECT_LT(std::abs(at.calibration.Get(id) - truth_at.Get(id)), kSigmaBound * at.Sigma(id))
          << ParamName(id);
    }
#ifdef ABICAL_HAVE_APPLY
    // A reading at a cube corner, corrected at its temperature.
    const Eigen::Vector3d f_true = SpecificForceBody(truth_at, kOptimalTiltDeg, 90.0);
    const Eigen::Vector3d v = PredictOutput(truth_at, kOptimalTiltDeg, 90.0);
    const AppliedReading a = ApplyCalibration(at, v, Eigen::Matrix3d::Zero());
    for (int i = 0; i < 3; ++i) {
      ASSERT_GT(a.f_sigma[i], 0.0);
      EXPECT_LT(std::abs(a.f_g[i] - f_true[i]), kSigmaBound * a.f_sigma[i]) << "axis " << i;
      ++checked;
    }
#endif
  }
#ifdef ABICAL_HAVE_APPLY
  EXPECT_EQ(checked, 12);
#endif
}

TEST(ThermalFit, ResultYamlRoundTrip) {
  auto r = FitThermal(Simulate(2, 1e-4), Options());
  ASSERT_TRUE(r.ok()) << r.status().message();
  const std::string yaml = ResultToYaml(*r);
  EXPECT_NE(yaml.find("model: thermal"), std::string::npos);
  EXPECT_NE(yaml.find("    bias_x_t1: {value: "), std::string::npos);
  EXPECT_NE(yaml.find("    mis_zy_t1: {value: "), std::string::npos);
  auto back = ParseResultYaml(yaml, "r.yaml");
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->model, "thermal");
  EXPECT_EQ(back->estimated, r->estimated);
  ASSERT_EQ(back->thermal.terms.size(), r->thermal.terms.size());
  EXPECT_DOUBLE_EQ(back->thermal.t_ref_c, r->thermal.t_ref_c);
  for (size_t i = 0; i < r->thermal.terms.size(); ++i) {
    EXPECT_EQ(back->thermal.terms[i].param_id, r->thermal.terms[i].param_id);
    EXPECT_EQ(back->thermal.terms[i].power, r->thermal.terms[i].power);
    EXPECT_DOUBLE_EQ(back->thermal.terms[i].value, r->thermal.terms[i].value);
  }
  EXPECT_TRUE(back->thermal.cov_estimated.isApprox(r->thermal.cov_estimated, 1e-12));
  EXPECT_EQ(back->thermal.plateaus.size(), 4u);
  // An isothermal result has no thermal section and reads back without one.
  FullFitOptions fo;
  auto iso = FitFull(Simulate(2, 1e-4, {25}), fo);
  ASSERT_TRUE(iso.ok());
  const std::string iso_yaml = ResultToYaml(*iso);
  EXPECT_EQ(iso_yaml.find("thermal:"), std::string::npos);
  auto iso_back = ParseResultYaml(iso_yaml, "iso.yaml");
  ASSERT_TRUE(iso_back.ok());
  EXPECT_TRUE(iso_back->thermal.Empty());
}

TEST(ThermalNames, ParseAndFormat) {
  EXPECT_EQ(ThermalTermName(pid::kBiasX, 1), "bias_x_t1");
  EXPECT_EQ(ThermalTermName(pid::kMisZY, 3), "mis_zy_t3");
  auto t = ThermalTermFromName("scale_y_t2");
  ASSERT_TRUE(t.has_value());
  EXPECT_EQ(t->param_id, pid::kScaleY);
  EXPECT_EQ(t->power, 2);
  EXPECT_FALSE(ThermalTermFromName("scale_y").has_value());
  EXPECT_FALSE(ThermalTermFromName("scale_y_t4").has_value());
  EXPECT_FALSE(ThermalTermFromName("tilt_zero_t1").has_value());  // the table is constant
  auto o = ParseThermalOrders("bias:2,scale:2,mis:1");
  ASSERT_TRUE(o.ok());
  EXPECT_EQ(FormatThermalOrders(*o), "bias:2,scale:2,mis:1,k2:0");
  EXPECT_FALSE(ParseThermalOrders("bias:4").ok());
  EXPECT_FALSE(ParseThermalOrders("offset:1").ok());
}

TEST(ThermalConfig, SectionReadAndEveryErrorReported) {
  auto c =
      ParseConfigYaml("thermal: {t_ref_c: 25, bias: 2, scale: 1, max_drift_c: 0.5}\n", "c.yaml");
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(c->thermal.orders.bias, 2);
  EXPECT_EQ(c->thermal.orders.scale, 1);
  EXPECT_DOUBLE_EQ(c->thermal.t_ref_c, 25.0);
  EXPECT_DOUBLE_EQ(c->thermal.max_drift_c, 0.5);
  auto defaults = ParseConfigYaml("plan: {scheme: eight}\n", "d.yaml");
  ASSERT_TRUE(defaults.ok());
  EXPECT_TRUE(std::isnan(defaults->thermal.t_ref_c));
  EXPECT_FALSE(defaults->thermal.orders.Any());
  auto bad = ParseConfigYaml("thermal:\n  bias: 5\n  offset: 1\n", "bad.yaml");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("bad.yaml:3: unknown key 'thermal.offset'"),
            std::string::npos)
      << bad.status().message();
  auto order = ParseConfigYaml("thermal:\n  bias: 5\n", "o.yaml");
  ASSERT_FALSE(order.ok());
  EXPECT_NE(order.status().message().find("thermal.bias must be an order 0..3"), std::string::npos);
}

TEST(ThermalCli, SimulateThenCalibrate) {
  test::TempDir dir;
  test::WriteText(dir.File("truth.yaml"),
                  "bias_x: 2.1e-3\nscale_x: 1.25\nscale_y: 1.25\nscale_z: 1.25\n"
                  "bias_x_t1: 4e-6\nscale_z_t1: 2e-5\nscale_z_t2: -1e-7\nt_ref_c: 25\n");
  test::WriteText(dir.File("config.yaml"), "noise: {sigma: 1e-4}\n");
  auto sim = test::RunCli("simulate --truth " + dir.File("truth.yaml") +
                          " --temps 25,60,150 --samples 50 --sigma 1e-4 --seed 3 -o " +
                          dir.File("data.csv"));
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  EXPECT_NE(test::ReadText(dir.File("data.csv")).find("temp_c"), std::string::npos);
  auto cal = test::RunCli("calibrate " + dir.File("config.yaml") + " " + dir.File("data.csv") +
                          " --thermal bias:1,scale:2 -o " + dir.File("r.yaml"));
  ASSERT_EQ(cal.exit_code, 0) << cal.err;
  auto r = LoadResultFile(dir.File("r.yaml"));
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->model, "thermal");
  const int i = r->thermal.IndexOf(pid::kScaleZ, 1);
  ASSERT_GE(i, 0);
  const int col = static_cast<int>(r->estimated.size()) + i;
  // T_ref is the mean plateau temperature: the slope there is t1 + 2 t2 dT.
  const double t_ref = (25.0 + 60.0 + 150.0) / 3.0;
  EXPECT_NEAR(r->thermal.t_ref_c, t_ref, 1e-12);
  const double slope = 2e-5 + 2 * -1e-7 * (t_ref - 25);
  EXPECT_LT(std::abs(r->thermal.terms[i].value - slope),
            kSigmaBound * std::sqrt(r->thermal.cov_estimated(col, col)));
  // Too few plateaus: exit 2, a clear message, no result file.
  auto few = test::RunCli("calibrate " + dir.File("config.yaml") + " " + dir.File("data.csv") +
                          " --thermal bias:1,scale:3 -o " + dir.File("r3.yaml"));
  EXPECT_EQ(few.exit_code, 2);
  EXPECT_FALSE(test::FileExists(dir.File("r3.yaml")));
  EXPECT_NE(few.err.find("needs 4 distinct temperature plateaus"), std::string::npos) << few.err;
  auto bad = test::RunCli("calibrate " + dir.File("config.yaml") + " " + dir.File("data.csv") +
                          " --thermal bias:x");
  EXPECT_EQ(bad.exit_code, 2);
#ifdef ABICAL_HAVE_APPLY
  // apply at an intermediate temperature, noiseless readings: each row is
  // corrected with the parameters at its own temp_c.
  auto mid = test::RunCli("simulate --truth " + dir.File("truth.yaml") +
                          " --temps 80 --samples 1 --sigma 0 --seed 1 -o " + dir.File("mid.csv"));
  ASSERT_EQ(mid.exit_code, 0) << mid.err;
  auto applied = test::RunCli("apply " + dir.File("r.yaml") + " " + dir.File("mid.csv") + " -o " +
                              dir.File("out.csv") + " --row-sigma 0");
  ASSERT_EQ(applied.exit_code, 0) << applied.err;
  const std::string out = test::ReadText(dir.File("out.csv"));
  auto scheme = ResolveScheme("eight", kOptimalTiltDeg);
  size_t at = out.find('\n') + 1;
  int rows = 0;
  for (const Position& p : scheme->positions) {
    // position,tilt_deg,rotary_deg,fx_g,fy_g,fz_g,fx_sigma_g,...
    std::vector<double> v;
    size_t end = out.find('\n', at);
    std::string line = out.substr(at, end - at);
    at = end + 1;
    size_t c = line.find(',');
    while (c != std::string::npos) {
      v.push_back(std::strtod(line.c_str() + c + 1, nullptr));
      c = line.find(',', c + 1);
    }
    ASSERT_GE(v.size(), 8u) << line;
    const Eigen::Vector3d f = SpecificForceBody(Calibration(), p.tilt_deg, p.rotary_deg);
    for (int i = 0; i < 3; ++i) {
      ASSERT_GT(v[5 + i], 0.0);
      EXPECT_LT(std::abs(v[2 + i] - f[i]), kSigmaBound * v[5 + i]) << line;
    }
    ++rows;
  }
  EXPECT_EQ(rows, 8);
  // Without temp_c a thermal result is refused.
  test::WriteText(dir.File("notemp.csv"), "vx,vy,vz\n0.1,1.2,0.1\n");
  auto notemp = test::RunCli("apply " + dir.File("r.yaml") + " " + dir.File("notemp.csv") + " -o " +
                             dir.File("o2.csv"));
  EXPECT_EQ(notemp.exit_code, 2);
  EXPECT_NE(notemp.err.find("needs each row's temp_c"), std::string::npos) << notemp.err;
#endif
}

}  // namespace
}  // namespace abical
