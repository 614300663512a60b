// The full nonlinear fit (fit.h) against synthetic truths with fixed seeds.
#include "estimation/fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "abical/result.h"
#include "abical/simulate.h"
#include "estimation/linear_fit.h"
#include "model/jacobian.h"
#include "noise/observation_noise.h"
#include "test_schemes.h"
#include "test_support.h"
#include "util/stats.h"

namespace abical {
namespace {

// Where both models coincide the two estimators must agree to round-off of
// a well-conditioned 12-parameter solve (the contract is 1e-9).
constexpr double kSameFit = 1e-9;
// A noiseless fit recovers the truth to the solver's round-off (every
// parameter is O(1e-4..1) in its file unit).
constexpr double kNoiseless = 1e-10;
// "Within 4 sigma": the usual bound of a noisy estimate against its sigma.
constexpr double kWithinSigmas = 4.0;
// Probability that a correct sigma is rejected by a spread check (per
// parameter): chi-square quantiles at this level give the bounds.
constexpr double kSpreadFalseAlarm = 1e-4;

constexpr double kAs = kArcsecToRad;

using test::Grid45;

Calibration TruthWithTable() {
  Calibration c = test::QuartzFlexTruth();
  c.table = {20 * kAs, -15 * kAs, 25 * kAs};  // tilt_zero, tilt_axis_level, rotary_nonorth
  return c;
}

const std::vector<ParamId> kAllTable = {pid::kTiltZero, pid::kTiltAxisLevel, pid::kRotaryNonorth};

SimulationOptions Sim(uint64_t seed, double sigma, double angle_arcsec) {
  SimulationOptions o;
  o.samples_per_position = 100;
  o.sigma = sigma;
  o.angle_sigma_arcsec = angle_arcsec;
  o.seed = seed;
  return o;
}

// Bounds on (RMS of z) / 1 for N independent z ~ N(0, 1): sqrt(chi2_N / N).
std::pair<double, double> SpreadBounds(int n) {
  return {std::sqrt(Chi2Quantile(kSpreadFalseAlarm / 2, n) / n),
          std::sqrt(Chi2Quantile(1.0 - kSpreadFalseAlarm / 2, n) / n)};
}

TEST(FullFit, EqualsLinearWithoutTurntableErrorsOrK2) {
  const Calibration truth = test::QuartzFlexTruth();
  for (const Scheme& scheme : {EightPositionScheme(), TwelvePositionScheme(), Grid45()}) {
    for (uint64_t seed : {1, 2, 3, 4, 5}) {
      const Dataset d = SimulateDataset(truth, scheme, Sim(seed, 1e-5, 0.0));
      auto lin = FitLinear(d, LinearFitOptions{});
      auto full = FitFull(d, FullFitOptions{});
      ASSERT_TRUE(lin.ok()) << lin.status().message();
      ASSERT_TRUE(full.ok()) << full.status().message();
      ASSERT_EQ(full->estimated, lin->estimated);
      for (ParamId id : TriadLinearParams()) {
        const double a = lin->calibration.Get(id), b = full->calibration.Get(id);
        EXPECT_LE(std::abs(a - b), kSameFit * std::abs(a))
            << scheme.name << " seed " << seed << " " << ParamName(id);
        EXPECT_LE(std::abs(lin->Sigma(id) - full->Sigma(id)), kSameFit * lin->Sigma(id))
            << scheme.name << " seed " << seed << " sigma of " << ParamName(id);
      }
      EXPECT_NEAR(full->fit.chi2, lin->fit.chi2, kSameFit * lin->fit.chi2);
      EXPECT_EQ(full->solver.termination, "CONVERGENCE");
    }
  }
}

TEST(FullFit, NoiselessRecoveryOfTurntableErrorsAndK2) {
  Calibration truth = TruthWithTable();
  truth.k2 = {2e-4, -3e-4, 1e-4};
  // Noiseless samples have zero scatter: the floor stands in for it.
  FullFitOptions o;
  o.noise.sigma_floor = 1e-6;
  o.turntable = kAllTable;
  o.nonlinearity = true;
  const Dataset d = SimulateDataset(truth, Grid45(), Sim(1, 0.0, 0.0));
  auto r = FitFull(d, o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->estimated.size(), 18u);
  for (ParamId id : AllParams()) {
    EXPECT_NEAR(r->calibration.Get(id), truth.Get(id), kNoiseless) << ParamName(id);
  }
  EXPECT_LT(r->fit.chi2, 1e-12);
}

struct SeedStats {
  std::vector<double> sum_z, sum_z2, max_abs_z;
  explicit SeedStats(int p) : sum_z(p, 0.0), sum_z2(p, 0.0), max_abs_z(p, 0.0) {}
  void Add(ParamId id, double z) {
    const int i = Index(id);
    sum_z[i] += z;
    sum_z2[i] += z * z;
    max_abs_z[i] = std::max(max_abs_z[i], std::abs(z));
  }
};

// The recovery claim of docs/estimators.md's "Why the full model": run this test to
// print the table.
TEST(FullFitRecovery, TurntableErrorsOnTheGrid) {
  const Calibration truth = TruthWithTable();
  const Scheme grid = Grid45();
  constexpr int kSeeds = 20;
  FullFitOptions fo;
  fo.turntable = kAllTable;
  fo.noise.angle_sigma_arcsec = 2.0;
  LinearFitOptions lo;
  lo.noise.angle_sigma_arcsec = 2.0;

  // The linear fit's error from the unmodelled turntable errors, predicted
  // by the model Jacobian and the weights it used (1 / diag Sigma_k):
  //   b = (J12' W J12)^-1 J12' W dv,   dv = v(truth) - v(truth without table errors).
  // On this symmetric grid the errors are orthogonal to the 12 columns under
  // equal weights; the weights (scatter of each position, angle noise) break
  // the symmetry and let residuals of ~100 sigma leak into the estimates.
  Calibration ideal_table = truth;
  ideal_table.table = {0.0, 0.0, 0.0};
  const int rows = 3 * static_cast<int>(grid.positions.size());
  Eigen::MatrixXd j12(rows, kNumTriadLinear);
  Eigen::VectorXd dv(rows);
  for (size_t k = 0; k < grid.positions.size(); ++k) {
    const Position& p = grid.positions[k];
    const ModelJacobian mj = EvaluateModelJacobian(ideal_table, p.tilt_deg, p.rotary_deg);
    j12.middleRows<3>(3 * k) = mj.params.leftCols<kNumTriadLinear>();
    dv.segment<3>(3 * k) = PredictOutput(truth, p.tilt_deg, p.rotary_deg) -
                           PredictOutput(ideal_table, p.tilt_deg, p.rotary_deg);
  }
  auto predicted_error = [&](const Dataset& d) {
    const auto noise = ComputeObservationNoise(d, ideal_table, lo.noise);
    Eigen::VectorXd w(rows);
    for (int k = 0; k < rows / 3; ++k)
      for (int i = 0; i < 3; ++i) w[3 * k + i] = 1.0 / noise->cov[k](i, i);
    const Eigen::MatrixXd jtw = j12.transpose() * w.asDiagonal();
    return Eigen::VectorXd((jtw * j12).ldlt().solve(jtw * dv));
  };

  SeedStats full(kNumParams), lin(kNumTriadLinear), pred(kNumTriadLinear);
  std::vector<double> full_sigma(kNumParams, 0.0), lin_sigma(kNumTriadLinear, 0.0);
  for (int seed = 1; seed <= kSeeds; ++seed) {
    const Dataset d = SimulateDataset(truth, grid, Sim(seed, 1e-5, 2.0));
    auto f = FitFull(d, fo);
    auto l = FitLinear(d, lo);
    ASSERT_TRUE(f.ok()) << f.status().message();
    ASSERT_TRUE(l.ok()) << l.status().message();
    ASSERT_EQ(f->estimated.size(), 15u);
    for (ParamId id : f->estimated) {
      const double z = (f->calibration.Get(id) - truth.Get(id)) / f->Sigma(id);
      EXPECT_LE(std::abs(z), kWithinSigmas) << "seed " << seed << " " << ParamName(id);
      full.Add(id, z);
      full_sigma[Index(id)] += f->Sigma(id) / kSeeds;
    }
    const Eigen::VectorXd b = predicted_error(d);
    for (ParamId id : TriadLinearParams()) {
      const double z = (l->calibration.Get(id) - truth.Get(id)) / l->Sigma(id);
      // The linear fit's error is the predicted leak plus its own noise.
      EXPECT_NEAR(z, b[Index(id)] / l->Sigma(id), kWithinSigmas)
          << "seed " << seed << " " << ParamName(id);
      lin.Add(id, z);
      pred.Add(id, b[Index(id)] / l->Sigma(id));
      lin_sigma[Index(id)] += l->Sigma(id) / kSeeds;
    }
  }
  // The spread about the truth matches the reported sigma.
  const auto [lo_b, hi_b] = SpreadBounds(kSeeds);
  for (int i : {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 15, 16, 17}) {
    const ParamId id = ParamFromIndex(i);
    const double rms_z = std::sqrt(full.sum_z2[Index(id)] / kSeeds);
    EXPECT_GT(rms_z, lo_b) << ParamName(id);
    EXPECT_LT(rms_z, hi_b) << ParamName(id);
  }
  // The linear fit is far off wherever the errors leak in (predicted RMS >
  // 10 sigma), and there is at least one such parameter.
  constexpr double kAliasSigmas = 10.0;
  int aliased = 0;
  std::printf(
      "| parameter | full: max abs(error)/sigma | full: RMS error/sigma | full sigma | "
      "linear: RMS error/sigma | linear: predicted RMS | linear sigma |\n"
      "|---|---|---|---|---|---|---|\n");
  for (int i : {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 15, 16, 17}) {
    const ParamId id = ParamFromIndex(i);
    // Angles in arcsec, the rest in file units.
    const double u = IsAngle(id) ? kRadToArcsec : 1.0;
    const char* unit = IsAngle(id) ? "\"" : "";
    std::printf("| %s | %.2f | %.2f | %.3g%s |", ParamName(id), full.max_abs_z[Index(id)],
                std::sqrt(full.sum_z2[Index(id)] / kSeeds), full_sigma[Index(id)] * u, unit);
    if (Index(id) < kNumTriadLinear) {
      const double rms_lin = std::sqrt(lin.sum_z2[Index(id)] / kSeeds);
      const double rms_pred = std::sqrt(pred.sum_z2[Index(id)] / kSeeds);
      if (rms_pred > kAliasSigmas) {
        ++aliased;
        EXPECT_GT(rms_lin, kAliasSigmas) << ParamName(id);
      }
      std::printf(" %.1f | %.1f | %.3g%s |\n", rms_lin, rms_pred, lin_sigma[Index(id)] * u, unit);
    } else {
      std::printf(" not in the model | | |\n");
    }
  }
  EXPECT_GT(aliased, 0);
}

// With the table's angle-setting noise dominating the sensor noise, the
// reported sigma must still be the spread of the estimates, and chi2 must
// follow its dof: the angle noise is in each position's covariance.
TEST(FullFit, AngleNoiseDominatesAndSigmaStaysRight) {
  const Calibration truth = TruthWithTable();
  const Scheme grid = Grid45();
  constexpr int kSeeds = 200;
  FullFitOptions fo;
  fo.turntable = kAllTable;
  fo.noise.angle_sigma_arcsec = 10.0;
  std::vector<double> sum_z2(kNumParams, 0.0);
  double sum_chi2 = 0.0;
  int dof = 0;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    // 1e-6 per sample: the angle noise (10" ~ 5e-5 g) is ~500 times the noise
    // of a mean (1e-7). Far smaller sensor noise (1e-8 per mean) would expose
    // the second order of the angle error (1 - cos(10") ~ 1e-9 g), which the
    // linearised covariance leaves out: the spread of the scales then exceeds
    // their sigma by 25%.
    const Dataset d = SimulateDataset(truth, grid, Sim(1000 + seed, 1e-6, 10.0));
    auto f = FitFull(d, fo);
    ASSERT_TRUE(f.ok()) << f.status().message();
    for (ParamId id : f->estimated) {
      const double z = (f->calibration.Get(id) - truth.Get(id)) / f->Sigma(id);
      sum_z2[Index(id)] += z * z;
    }
    sum_chi2 += f->fit.chi2;
    dof = f->fit.dof;
  }
  const auto [lo_b, hi_b] = SpreadBounds(kSeeds);
  for (int i : {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 15, 16, 17}) {
    const ParamId id = ParamFromIndex(i);
    const double rms_z = std::sqrt(sum_z2[Index(id)] / kSeeds);
    EXPECT_GT(rms_z, lo_b) << ParamName(id);
    EXPECT_LT(rms_z, hi_b) << ParamName(id);
  }
  // Sum of kSeeds chi2 with `dof` each: chi2 with kSeeds * dof.
  const double total_dof = static_cast<double>(kSeeds) * dof;
  EXPECT_GT(sum_chi2, Chi2Quantile(kSpreadFalseAlarm / 2, total_dof));
  EXPECT_LT(sum_chi2, Chi2Quantile(1.0 - kSpreadFalseAlarm / 2, total_dof));
}

// The same data fitted as if the table set its angles exactly: the reported
// sigma is then far too small (this is what the test above guards against).
TEST(FullFit, IgnoringAngleNoiseUnderstatesSigma) {
  const Dataset d = SimulateDataset(TruthWithTable(), Grid45(), Sim(7, 1e-6, 10.0));
  FullFitOptions with, without;
  with.turntable = without.turntable = kAllTable;
  with.noise.angle_sigma_arcsec = 10.0;
  without.noise.misfit = "none";  // not estimated (honest_sigma_test: noise.misfit estimate)
  auto a = FitFull(d, with);
  auto b = FitFull(d, without);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_GT(a->Sigma(pid::kMisXY) / b->Sigma(pid::kMisXY), 10.0);
  EXPECT_GT(b->fit.chi2, 100.0 * b->fit.dof);
  EXPECT_LT(a->fit.p_value, 1.0);
  EXPECT_GT(a->fit.p_value, 1e-4);
}

// The first position whose table was at rotary 270 is logged at 90.
Dataset WithGrossRotaryError(const Dataset& d, std::string* label) {
  Dataset bad = d;
  for (PositionData& p : bad.positions) {
    if (p.rotary_deg == 270.0 && p.tilt_deg == 45.0) {
      p.rotary_deg = 90.0;
      *label = p.label;
      return bad;
    }
  }
  return bad;
}

TEST(FullFit, GrossErrorIsFlaggedAndRobustLossKeepsTheRest) {
  const Calibration truth = TruthWithTable();
  for (const std::string loss : {"cauchy", "huber"}) {
    for (uint64_t seed : {11, 12, 13}) {
      std::string bad_label;
      const Dataset d =
          WithGrossRotaryError(SimulateDataset(truth, Grid45(), Sim(seed, 1e-5, 2.0)), &bad_label);
      ASSERT_FALSE(bad_label.empty());
      FullFitOptions o;
      o.turntable = kAllTable;
      o.noise.angle_sigma_arcsec = 2.0;
      o.robust.loss = loss;
      auto r = FitFull(d, o);
      ASSERT_TRUE(r.ok()) << r.status().message();
      for (const PositionResidual& p : r->residuals) {
        EXPECT_EQ(p.outlier, p.label == bad_label)
            << loss << " seed " << seed << " position " << p.label << " norm " << p.norm;
      }
      for (ParamId id : r->estimated) {
        EXPECT_LE(std::abs(r->calibration.Get(id) - truth.Get(id)), kWithinSigmas * r->Sigma(id))
            << loss << " seed " << seed << " " << ParamName(id);
      }
    }
  }
}

// One seed of the gross-error data and the plain fit's options (2 arcsec of
// declared angle noise, the three table errors estimated).
Dataset GrossErrorRun(std::string* bad_label) {
  return WithGrossRotaryError(SimulateDataset(TruthWithTable(), Grid45(), Sim(11, 1e-5, 2.0)),
                              bad_label);
}
FullFitOptions GrossErrorOptions() {
  FullFitOptions o;
  o.turntable = kAllTable;
  o.noise.angle_sigma_arcsec = 2.0;
  return o;
}

TEST(FullFit, GrossErrorWithoutRobustLossStandsOut) {
  std::string bad_label;
  const Dataset d = GrossErrorRun(&bad_label);
  const FullFitOptions o = GrossErrorOptions();
  auto r = FitFull(d, o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const PositionResidual* worst = &r->residuals.front();
  for (const PositionResidual& p : r->residuals)
    if (p.norm > worst->norm) worst = &p;
  EXPECT_EQ(worst->label, bad_label);
  EXPECT_TRUE(worst->outlier);
}

// A 180 deg error is no angle-setting noise: REML asks for more than the
// component's limit, which is not applied; the sigma are then scaled by
// chi2 / dof rather than left where chi2 rejects them.
TEST(FullFit, MisfitBeyondTheComponentFallsBackToChi2Scaling) {
  std::string bad_label;
  const Dataset d = GrossErrorRun(&bad_label);
  const FullFitOptions o = GrossErrorOptions();
  FullFitOptions none = o;
  none.noise.misfit = "none";
  auto r = FitFull(d, o);
  auto plain = FitFull(d, none);
  ASSERT_TRUE(r.ok() && plain.ok());
  EXPECT_EQ(r->fit.misfit_component.rfind("beyond_", 0), 0u) << r->fit.misfit_component;
  EXPECT_FALSE(r->fit.misfit_applied);
  EXPECT_GT(r->fit.chi2_given, 10.0 * r->fit.dof);
  EXPECT_NEAR(r->fit.misfit_scale, r->fit.chi2_given / r->fit.dof, 1e-9 * r->fit.misfit_scale);
  for (ParamId id : r->estimated) {
    EXPECT_EQ(r->calibration.Get(id), plain->calibration.Get(id)) << ParamName(id);
    EXPECT_NEAR(r->Sigma(id) / plain->Sigma(id), std::sqrt(r->fit.misfit_scale),
                1e-6 * std::sqrt(r->fit.misfit_scale))
        << ParamName(id);
  }
  bool warned = false;
  for (const std::string& w : r->warnings)
    warned |= w.find("sqrt(chi2 / dof)") != std::string::npos;
  EXPECT_TRUE(warned);
}

TEST(FullFit, NonConvergenceIsAnErrorWithCeresMessage) {
  // One Levenberg-Marquardt step from the linear start cannot reach the
  // minimum when the turntable errors must first be found.
  const Dataset d = SimulateDataset(TruthWithTable(), Grid45(), Sim(3, 1e-5, 0.0));
  FullFitOptions o;
  o.turntable = kAllTable;
  o.max_iterations = 1;
  auto r = FitFull(d, o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kNotConverged);
  EXPECT_NE(r.status().message().find("did not converge (NO_CONVERGENCE)"), std::string::npos)
      << r.status().message();
  EXPECT_NE(r.status().message().find("Maximum number of iterations"), std::string::npos)
      << r.status().message();
  o.max_iterations = 200;
  EXPECT_TRUE(FitFull(d, o).ok());
}

TEST(FullFit, SolverInfoAndHeldRoundTripThroughTheResultFile) {
  const Dataset d = SimulateDataset(TruthWithTable(), EightPositionScheme(), Sim(5, 1e-5, 0.0));
  FullFitOptions o;
  o.turntable = kAllTable;
  o.hold_unobservable = true;
  auto r = FitFull(d, o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE(r->solver.used);
  EXPECT_EQ(r->solver.termination, "CONVERGENCE");
  EXPECT_GT(r->solver.iterations, 0);
  EXPECT_LE(r->solver.final_cost, r->solver.initial_cost);
  // Ceres' cost is half the sum of squared whitened residuals.
  EXPECT_NEAR(2.0 * r->solver.final_cost, r->fit.chi2, 1e-9 * r->fit.chi2);
  auto back = ParseResultYaml(ResultToYaml(*r), "roundtrip");
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->model, "full");
  EXPECT_TRUE(back->solver.used);
  EXPECT_EQ(back->solver.termination, r->solver.termination);
  EXPECT_EQ(back->solver.message, r->solver.message);
  EXPECT_EQ(back->solver.iterations, r->solver.iterations);
  EXPECT_DOUBLE_EQ(back->solver.initial_cost, r->solver.initial_cost);
  EXPECT_DOUBLE_EQ(back->solver.final_cost, r->solver.final_cost);
  EXPECT_EQ(back->held, r->held);
  EXPECT_EQ(back->estimated, r->estimated);
}

TEST(FullFit, SingleRowPositionsTakeTheirSigmaFromTheResiduals) {
  // One row per position: the same means, no scatter. The residual-based
  // sigma must be close to the true sigma of a mean and the fit unchanged.
  const Calibration truth = TruthWithTable();
  const Dataset many = SimulateDataset(truth, Grid45(), Sim(21, 1e-5, 0.0));
  Dataset one = many;
  for (PositionData& p : one.positions) {
    p.count = 1;
    p.stddev.setZero();
  }
  one.total_samples = static_cast<long>(one.positions.size());
  FullFitOptions o;
  o.turntable = kAllTable;
  auto a = FitFull(many, o);
  auto b = FitFull(one, o);
  ASSERT_TRUE(a.ok()) << a.status().message();
  ASSERT_TRUE(b.ok()) << b.status().message();
  EXPECT_EQ(b->fit.sigma_source, "residuals");
  // chi2 equals its dof by construction of the residual sigma, up to the one
  // re-solve with the new weights (which moves the fit by a fraction of sigma).
  EXPECT_NEAR(b->fit.chi2, b->fit.dof, 0.01 * b->fit.dof);
  // 96 - 15 = 81 dof, 27 per axis: the estimated sigma of a mean (1e-6) is
  // good to ~14% (1 sigma); 4 sigma of that.
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(b->fit.noise_sigma[i], 1e-6, 0.55e-6);
  for (ParamId id : b->estimated) {
    EXPECT_LE(std::abs(b->calibration.Get(id) - truth.Get(id)), kWithinSigmas * b->Sigma(id))
        << ParamName(id);
  }
}

// FullFitOptions::diagnostics false (the Monte Carlo's trials) leaves out
// the predicted covariance and the residuals, and gives the same estimates
// and the same Ceres covariance to the bit, and chi2 to its summation order:
// with table errors and angle noise, and with a misfit that the REML
// component absorbs.
TEST(FullFit, WithoutDiagnosticsTheSameEstimatesCovarianceAndChi2) {
  Calibration truth = test::QuartzFlexTruth();
  truth.table[0] = 20 * kAs;
  for (double angle_sigma : {0.0, 3.0, 30.0}) {
    SCOPED_TRACE("angle sigma in the data " + std::to_string(angle_sigma));
    SimulationOptions so;
    so.seed = 17;
    so.angle_sigma_arcsec = angle_sigma;
    const Dataset d = SimulateDatasetStatistics(truth, Grid45(), so);
    FullFitOptions o;
    o.turntable = {pid::kTiltZero, pid::kTiltAxisLevel};
    o.noise.angle_sigma_arcsec = angle_sigma == 3.0 ? 3.0 : 0.0;  // 30: a misfit
    auto full = FitFull(d, o);
    o.diagnostics = false;
    auto lean = FitFull(d, o);
    ASSERT_TRUE(full.ok()) << full.status().message();
    ASSERT_TRUE(lean.ok()) << lean.status().message();
    EXPECT_EQ(lean->estimated, full->estimated);
    EXPECT_EQ(lean->calibration.ToArray(), full->calibration.ToArray());
    EXPECT_EQ(lean->cov_estimated, full->cov_estimated);
    EXPECT_NEAR(lean->fit.chi2, full->fit.chi2, 1e-13 * full->fit.chi2);
    EXPECT_EQ(lean->fit.p_value > 0.01, full->fit.p_value > 0.01);
    EXPECT_EQ(lean->fit.misfit_scale, full->fit.misfit_scale);
    EXPECT_EQ(lean->fit.rms, full->fit.rms);
    EXPECT_TRUE(lean->residuals.empty());
    EXPECT_EQ(lean->cov_predicted.size(), 0);
    EXPECT_FALSE(full->residuals.empty());
  }
}

}  // namespace
}  // namespace abical
