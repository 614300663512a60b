// The shortcuts the speed work added must give exactly what the long way
// gives: the linear start (LinearFitOptions::start_only) against the whole
// linear fit, the per-problem trig memo and the trig-taking overload of
// EvaluateModelJacobian against the plain one, and the linear fit's per-axis
// studentised norm against the core's 3-D Mahalanobis norm (StudentisePositions
// over the linear model's whitened Jacobian).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include <Eigen/Dense>

#include "abical/simulate.h"
#include "estimation/linear_fit.h"
#include "estimation/problem.h"
#include "model/jacobian.h"
#include "noise/observation_noise.h"
#include "test_support.h"
#include "util/stats.h"

namespace abical {
namespace {

Dataset Noisy(uint64_t seed, double angle_sigma_arcsec = 0.0) {
  SimulationOptions o;
  o.samples_per_position = 50;
  o.sigma = 1e-5;
  o.angle_sigma_arcsec = angle_sigma_arcsec;
  o.seed = seed;
  Calibration truth = test::QuartzFlexTruth();
  truth.table = {3e-5, -4e-5, 2e-5};  // a misfit the linear model cannot absorb
  return SimulateDataset(truth, *ResolveScheme("twelve", 35.0), o);
}

TEST(SpeedPaths, StartOnlyGivesTheSameCalibrationAndStatistics) {
  for (uint64_t seed : {1u, 2u, 3u}) {
    const Dataset d = Noisy(seed, seed == 3 ? 2.0 : 0.0);
    LinearFitOptions o;
    auto full = FitLinear(d, o);
    o.start_only = true;
    auto start = FitLinear(d, o);
    ASSERT_TRUE(full.ok() && start.ok());
    for (ParamId id : AllParams()) {
      EXPECT_EQ(start->calibration.Get(id), full->calibration.Get(id)) << ParamName(id);
    }
    EXPECT_EQ(start->fit.noise_sigma, full->fit.noise_sigma);
    EXPECT_EQ(start->fit.chi2, full->fit.chi2);
    EXPECT_EQ(start->K, full->K);
    EXPECT_TRUE(start->residuals.empty());
    EXPECT_EQ(start->cov_estimated.size(), 0);
    EXPECT_EQ(full->residuals.size(), d.positions.size());
  }
}

TEST(SpeedPaths, TrigMemoAndOverloadAreBitForBitThePlainEvaluation) {
  NormalRng rng(7);
  AngleTrigMemo memo;
  for (int trial = 0; trial < 200; ++trial) {
    Calibration c = test::QuartzFlexTruth();
    for (double& m : c.mis) m = 0.3 * rng.Normal();
    for (double& t : c.table) t = 0.01 * rng.Normal();
    for (double& k : c.k2) k = 1e-3 * rng.Normal();
    // Up to three positions at the same parameters: the memo's hit path.
    const int positions = 1 + trial % 3;
    for (int p = 0; p < positions; ++p) {
      const double tilt = 400.0 * rng.Normal(), rotary = 400.0 * rng.Normal();
      ModelJacobian plain, fast;
      EvaluateModelJacobian(c.bias.data(), c.scale.data(), c.mis.data(), c.k2.data(),
                            c.table.data(), tilt * kDegToRad, rotary * kDegToRad, &plain);
      EvaluateModelJacobian(c.bias.data(), c.scale.data(), c.k2.data(), c.table.data(),
                            memo.Of(c.mis.data(), c.table.data()), tilt * kDegToRad,
                            rotary * kDegToRad, std::sin(rotary * kDegToRad),
                            std::cos(rotary * kDegToRad), &fast);
      EXPECT_EQ(plain.value, fast.value);
      EXPECT_EQ(plain.params, fast.params);
      EXPECT_EQ(plain.angles, fast.angles);
    }
  }
}

// The linear fit studentises each (position, axis) as a 1-D observation; with
// its diagonal noise model R_k is diagonal, so the position's Euclidean norm
// of the three is the 3-D Mahalanobis norm the full fit's StudentisePositions
// computes. Checked here with the 3-D call over the linear model's whitened
// Jacobian (12 unknowns (K, V0), block diagonal by axis).
TEST(SpeedPaths, LinearNormIsTheCoresMahalanobisNorm) {
  for (uint64_t seed : {4u, 5u}) {
    const Dataset d = Noisy(seed);
    auto r = FitLinear(d, LinearFitOptions{});
    ASSERT_TRUE(r.ok());
    auto noise = ComputeObservationNoise(d, r->calibration, NoiseOptions{});
    ASSERT_TRUE(noise.ok());
    const int n = static_cast<int>(d.positions.size());
    const Calibration ideal;
    Eigen::MatrixXd jw = Eigen::MatrixXd::Zero(3 * n, 12);
    std::vector<Eigen::Matrix3d> w(n);
    std::vector<Eigen::Vector3d> resid(n);
    for (int k = 0; k < n; ++k) {
      const Eigen::Vector3d f =
          SpecificForceBody(ideal, d.positions[k].tilt_deg, d.positions[k].rotary_deg);
      ASSERT_TRUE(SqrtInformation(noise->cov[k], &w[k]));
      for (int i = 0; i < 3; ++i) {
        jw.block<1, 3>(3 * k + i, 4 * i) = w[k](i, i) * f.transpose();
        jw(3 * k + i, 4 * i + 3) = w[k](i, i);
      }
      resid[k] = r->residuals[k].residual;
    }
    auto info = estimation::InformationAt(jw, 3, Eigen::VectorXd::Zero(n), {}, "test");
    ASSERT_TRUE(info.ok());
    std::vector<PositionResidual> core;
    Eigen::Vector3d ss;
    estimation::StudentisePositions(d.positions, resid, noise->cov, w, jw, *info, 4.0, &core, &ss);
    ASSERT_EQ(core.size(), r->residuals.size());
    for (int k = 0; k < n; ++k) {
      EXPECT_GT(core[k].norm, 0.1) << k;
      EXPECT_NEAR(r->residuals[k].norm, core[k].norm, 1e-9 * core[k].norm) << k;
      for (int i = 0; i < 3; ++i) {
        EXPECT_NEAR(r->residuals[k].normalized[i], core[k].normalized[i],
                    1e-9 * std::abs(core[k].normalized[i]) + 1e-12)
            << k << " " << i;
      }
    }
  }
}

}  // namespace
}  // namespace abical
