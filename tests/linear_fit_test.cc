// The paper's estimator (linear_fit.h) against synthetic truths: noiseless
// recovery, noisy recovery within 4 sigma over many seeds with a chi-square
// check of the spread, the residual-variance sigma of one-row positions, and
// the refusals.
#include "estimation/linear_fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include <Eigen/Dense>

#include "abical/simulate.h"
#include "test_support.h"
#include "util/stats.h"

namespace abical {
namespace {

// Noiseless data through exact arithmetic of a 4x4 least-squares problem:
// the recovered parameters are exact up to round-off (~1e-15 of the outputs).
constexpr double kNoiseless = 1e-10;
// Two-sided acceptance of every chi-square check: a correct estimator fails
// one of them with probability 2e-3 (the seeds are fixed, so a pass is
// reproducible; the level says how surprising a failure would be).
constexpr double kChi2Alpha = 1e-3;
// Reported sigmas come from each position's sample scatter of 100 samples
// (relative s.d. of a variance ~14%, of a pooled sigma ~3%): 15% is > 4 s.d.
constexpr double kSigmaRel = 0.15;

void ExpectChi2Acceptable(double chi2, double dof, const std::string& what) {
  const double p = Chi2SurvivalFunction(chi2, dof);
  EXPECT_GT(p, kChi2Alpha) << what << ": chi2 = " << chi2 << " for " << dof << " dof is too large";
  EXPECT_LT(p, 1.0 - kChi2Alpha) << what << ": chi2 = " << chi2 << " for " << dof
                                 << " dof is too small (sigmas overstated?)";
}

// A truth with large angles (degrees), to show that no small-angle
// approximation is made anywhere.
Calibration LargeAngleTruth() {
  Calibration c = test::QuartzFlexTruth();
  c.mis = {0.021, -0.034, 0.017, 0.045, -0.028, 0.011};
  return c;
}

void ExpectExactRecovery(const CalibrationResult& r, const Calibration& truth) {
  for (ParamId id : TriadLinearParams()) {
    const double tol =
        BlockOf(id) == Block::kScale ? kNoiseless * std::abs(truth.Get(id)) : kNoiseless;
    EXPECT_NEAR(r.calibration.Get(id), truth.Get(id), tol) << ParamName(id);
  }
  EXPECT_LT((r.K - KFromCalibration(truth)).norm(), kNoiseless);
  EXPECT_LT((r.K_inv * r.K - Eigen::Matrix3d::Identity()).norm(), kNoiseless);
}

TEST(LinearFit, NoiselessRecoveryOfAll12Parameters) {
  Scheme ten;  // a design that is neither of the named schemes
  for (int k = 0; k < 10; ++k) ten.positions.push_back({17.0 + 31.0 * k, 11.0 + 67.0 * k});
  for (const Calibration& truth : {test::QuartzFlexTruth(), LargeAngleTruth()}) {
    for (const Scheme& scheme : {EightPositionScheme(), TwelvePositionScheme(), ten}) {
      SimulationOptions o;
      o.sigma = 0.0;
      // One row per position: sigma from the (zero) residuals.
      o.samples_per_position = 1;
      auto r1 = FitLinear(SimulateDataset(truth, scheme, o), LinearFitOptions{});
      ASSERT_TRUE(r1.ok()) << r1.status().message();
      ExpectExactRecovery(*r1, truth);
      // Many rows of zero scatter: the floor gives the weights.
      o.samples_per_position = 10;
      LinearFitOptions lo;
      lo.noise.sigma_floor = 1e-6;
      auto r2 = FitLinear(SimulateDataset(truth, scheme, o), lo);
      ASSERT_TRUE(r2.ok()) << r2.status().message();
      ExpectExactRecovery(*r2, truth);
      EXPECT_EQ(r2->fit.sigma_source, "scatter");
    }
  }
}

// Closed forms for the eight scheme at atan(1/sqrt 2) with equal noise:
// sum_k h h^T = diag(8/3, 8/3, 8/3, 8), so per axis var(V0) = s^2/8 and
// var(K_ij) = 3 s^2/8 (s = sigma of a position mean); the exact parameters
// follow to first order in the misalignments (~1e-4, so ~1e-8 relative).
double EightSigma(ParamId id, double mean_sigma, const Calibration& truth) {
  switch (BlockOf(id)) {
    case Block::kBias:
      return mean_sigma / std::sqrt(8.0);
    case Block::kScale:
      return mean_sigma * std::sqrt(3.0 / 8.0);
    default:
      return mean_sigma * std::sqrt(3.0 / 8.0) / truth.scale[IndexInBlock(id) / 2];
  }
}

TEST(LinearFit, NoisyRecoveryWithin4SigmaAndChi2OfTheSpread) {
  constexpr int kSeeds = 30;
  const Calibration truth = test::QuartzFlexTruth();
  const Scheme scheme = EightPositionScheme();
  SimulationOptions o;
  o.samples_per_position = 100;
  o.sigma = 2e-6;  // mA per sample: a quartz-flex read at ~1 Hz
  const double mean_sigma = o.sigma / std::sqrt(o.samples_per_position);
  std::vector<double> chi2_param(kNumTriadLinear, 0.0);
  double chi2_mahalanobis = 0.0, chi2_fit = 0.0;
  int fit_dof = 0;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    o.seed = 1000 + seed;
    auto r = FitLinear(SimulateDataset(truth, scheme, o), LinearFitOptions{});
    ASSERT_TRUE(r.ok()) << r.status().message();
    ASSERT_EQ(r->fit.sigma_source, "scatter");
    Eigen::VectorXd delta(kNumTriadLinear);
    for (ParamId id : TriadLinearParams()) {
      delta[Index(id)] = r->calibration.Get(id) - truth.Get(id);
      const double reported = r->Sigma(id);
      const double expected = EightSigma(id, mean_sigma, truth);
      EXPECT_NEAR(reported / expected, 1.0, kSigmaRel) << ParamName(id) << " seed " << seed;
      EXPECT_LT(std::abs(delta[Index(id)]), 4.0 * reported) << ParamName(id) << " seed " << seed;
      chi2_param[Index(id)] += std::pow(delta[Index(id)] / expected, 2);
    }
    chi2_mahalanobis += delta.dot(r->cov_estimated.ldlt().solve(delta));
    chi2_fit += r->fit.chi2;
    fit_dof += r->fit.dof;
  }
  // Per parameter: the errors over independent seeds, in the exact sigma of
  // the design, are chi-square with kSeeds dof.
  for (ParamId id : TriadLinearParams()) {
    ExpectChi2Acceptable(chi2_param[Index(id)], kSeeds, ParamName(id));
  }
  // Jointly, in the reported covariance: chi-square with 12 kSeeds dof.
  ExpectChi2Acceptable(chi2_mahalanobis, 12.0 * kSeeds, "Mahalanobis, all parameters");
  // The fits' own residual chi-squares add up too.
  ExpectChi2Acceptable(chi2_fit, fit_dof, "residual chi2 of the fits");
}

// One row per position: the scatter is unknown, so the weights are equal and
// the covariance is scaled by the residual variance of each axis, RSS over
// n - 4 (3n - 12 in all).
TEST(LinearFit, OneRowPerPositionUsesTheResidualVariance) {
  constexpr int kSeeds = 100;
  const Calibration truth = test::QuartzFlexTruth();
  const Scheme scheme = TwelvePositionScheme();  // sum f f^T = 4 I, sum f = 0
  SimulationOptions o;
  o.samples_per_position = 1;
  o.sigma = 2e-6;
  const int n = static_cast<int>(scheme.positions.size());
  const int dof_axis = n - 4;
  std::vector<double> chi2_variance(3, 0.0);
  std::vector<double> chi2_param(kNumTriadLinear, 0.0);
  for (int seed = 1; seed <= kSeeds; ++seed) {
    o.seed = 5000 + seed;
    auto r = FitLinear(SimulateDataset(truth, scheme, o), LinearFitOptions{});
    ASSERT_TRUE(r.ok()) << r.status().message();
    ASSERT_EQ(r->fit.sigma_source, "residuals");
    ASSERT_EQ(r->fit.dof, 3 * n - 12);
    for (int i = 0; i < 3; ++i) {
      // Reported sigma^2(bias_i) = s_i^2 / 12, s_i^2 the residual variance:
      // dof s_i^2 / sigma^2 is chi-square with dof degrees of freedom.
      const double bias_sigma_true = o.sigma / std::sqrt(static_cast<double>(n));
      const double ratio = std::pow(r->Sigma(pid::kBiasX + i) / bias_sigma_true, 2);
      chi2_variance[i] += dof_axis * ratio;
      // The same residual variance scales the axis' other parameters.
      EXPECT_NEAR(std::pow(r->Sigma(pid::kScaleX + i) / (o.sigma / 2.0), 2), ratio, 1e-6 * ratio);
      EXPECT_NEAR(r->fit.noise_sigma[i], o.sigma * std::sqrt(ratio), 1e-9 * o.sigma);
    }
    for (ParamId id : TriadLinearParams()) {
      const double sigma_true = BlockOf(id) == Block::kBias ? o.sigma / std::sqrt(12.0)
                                : BlockOf(id) == Block::kScale
                                    ? o.sigma / 2.0
                                    : o.sigma / 2.0 / truth.scale[IndexInBlock(id) / 2];
      const double delta = r->calibration.Get(id) - truth.Get(id);
      EXPECT_LT(std::abs(delta), 4.0 * sigma_true) << ParamName(id) << " seed " << seed;
      chi2_param[Index(id)] += std::pow(delta / sigma_true, 2);
    }
  }
  for (int i = 0; i < 3; ++i) {
    ExpectChi2Acceptable(chi2_variance[i], dof_axis * kSeeds,
                         std::string("residual variance of axis ") + "xyz"[i]);
  }
  for (ParamId id : TriadLinearParams()) {
    ExpectChi2Acceptable(chi2_param[Index(id)], kSeeds, ParamName(id));
  }
}

TEST(LinearFit, RefusesTooFewPositionsAndRankDeficientDesigns) {
  const Calibration truth = test::QuartzFlexTruth();
  SimulationOptions o;
  o.samples_per_position = 20;
  Scheme three;
  three.positions = {{0, 0}, {0, 90}, {90, 0}};
  auto r = FitLinear(SimulateDataset(truth, three, o), LinearFitOptions{});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("at least 4"), std::string::npos) << r.status().message();

  Scheme flat;  // every gravity direction in the body x-y plane
  for (double psi : {0.0, 60.0, 120.0, 180.0, 240.0, 300.0}) flat.positions.push_back({0.0, psi});
  r = FitLinear(SimulateDataset(truth, flat, o), LinearFitOptions{});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kUnobservable);
  for (const char* p : {"scale_z", "mis_xz", "mis_yz"}) {
    EXPECT_NE(r.status().message().find(p), std::string::npos) << r.status().message();
  }

  // Four single-row positions leave no degrees of freedom for the sigma.
  Scheme four;
  four.positions = {{0, 0}, {0, 90}, {90, 0}, {180, 0}};
  o.samples_per_position = 1;
  r = FitLinear(SimulateDataset(truth, four, o), LinearFitOptions{});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("degrees of freedom"), std::string::npos)
      << r.status().message();
}

}  // namespace
}  // namespace abical
