// Correlations and the 1 sigma of K and K^-1 in the result.
#include "model/covariance.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include "abical/calibrate.h"
#include "abical/result.h"
#include "abical/simulate.h"
#include "test_support.h"
#include "util/stats.h"

namespace abical {
namespace {

CalibrationResult Fitted(uint64_t seed) {
  SimulationOptions so;
  so.samples_per_position = 100;
  so.sigma = 2e-5;
  so.seed = seed;
  auto r =
      FitWithConfig(SimulateDataset(test::QuartzFlexTruth(), EightPositionScheme(), so), Config());
  EXPECT_TRUE(r.ok()) << r.status().message();
  return *r;
}

TEST(Covariance, CorrelationOfAKnownMatrix) {
  Eigen::MatrixXd c(3, 3);
  c << 4, 2, 0, 2, 9, -3, 0, -3, 1;
  const Eigen::MatrixXd rho = CorrelationFromCovariance(c);
  EXPECT_DOUBLE_EQ(rho(0, 1), 2.0 / 6.0);
  EXPECT_DOUBLE_EQ(rho(1, 2), -1.0);
  EXPECT_DOUBLE_EQ(rho(2, 2), 1.0);
  Eigen::MatrixXd z = Eigen::MatrixXd::Zero(2, 2);
  z(0, 0) = 1.0;  // a zero variance: correlations 0, not NaN
  EXPECT_EQ(CorrelationFromCovariance(z)(0, 1), 0.0);
}

TEST(Covariance, KSigmaMatchesSamplingTheParameterCovariance) {
  const CalibrationResult r = Fitted(5);
  const KUncertainty u = PropagateToK(r.calibration, r.estimated, r.cov_estimated);
  const int p = static_cast<int>(r.estimated.size());
  const Eigen::MatrixXd l = r.cov_estimated.llt().matrixL();
  constexpr int kDraws = 4000;
  NormalRng rng(777);
  Eigen::Matrix<double, 18, 1> sum = Eigen::Matrix<double, 18, 1>::Zero(), sum2 = sum;
  for (int k = 0; k < kDraws; ++k) {
    Eigen::VectorXd z(p);
    for (int i = 0; i < p; ++i) z[i] = rng.Normal();
    const Eigen::VectorXd dp = l * z;
    Calibration c = r.calibration;
    for (int i = 0; i < p; ++i) c.Set(r.estimated[i], c.Get(r.estimated[i]) + dp[i]);
    const Eigen::Matrix3d k3 = KFromCalibration(c), ki = k3.inverse();
    Eigen::Matrix<double, 18, 1> y;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) y[3 * i + j] = k3(i, j), y[9 + 3 * i + j] = ki(i, j);
    sum += y;
    sum2 += y.cwiseAbs2();
  }
  const Eigen::Matrix<double, 18, 1> mean = sum / kDraws;
  const Eigen::Matrix<double, 18, 1> sd =
      ((sum2 / kDraws - mean.cwiseAbs2()) * kDraws / (kDraws - 1.0)).cwiseSqrt();
  // 4 standard errors of a sample sigma of kDraws draws, plus the cancellation
  // in sum2/N - mean^2 for elements near 1.25 with sigma ~1e-5 (relative
  // round-off ~ 1e-16 * 1.25^2 / 1e-10 ~ 1e-6: negligible).
  const double tol = 4.0 / std::sqrt(2.0 * (kDraws - 1));
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      EXPECT_NEAR(sd[3 * i + j] / u.K_sigma(i, j), 1.0, tol) << "K " << i << j;
      EXPECT_NEAR(sd[9 + 3 * i + j] / u.K_inv_sigma(i, j), 1.0, tol) << "K_inv " << i << j;
    }
  }
}

TEST(Covariance, ResultFileCarriesCorrelationAndKSigmaAndReadsBack) {
  const CalibrationResult r = Fitted(6);
  const std::string yaml = ResultToYaml(r);
  for (const char* key : {"\nK_sigma:", "\nK_inv_sigma:", "\n  correlation:", "\n  predicted:",
                          "\n  chi2:", "\n  dof:", "\n  p_value:"}) {
    EXPECT_NE(yaml.find(key), std::string::npos) << key;
  }
  auto back = ParseResultYaml(yaml, "r.yaml");
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->estimated, r.estimated);
  EXPECT_LT((back->cov_estimated - r.cov_estimated).norm(), 1e-15 * r.cov_estimated.norm());
  EXPECT_EQ(ResultToYaml(*back).find("K_sigma"), ResultToYaml(r).find("K_sigma"));
}

TEST(Covariance, HeldParametersCarryNoUncertainty) {
  Calibration c = test::QuartzFlexTruth();
  const KUncertainty u = PropagateToK(c, {}, Eigen::MatrixXd());
  EXPECT_EQ(u.K_sigma, Eigen::Matrix3d::Zero());
  // Only the scale of x estimated: only row 0 of K has a sigma.
  Eigen::MatrixXd cov(1, 1);
  cov << 1e-10;
  const KUncertainty v = PropagateToK(c, {pid::kScaleX}, cov);
  EXPECT_GT(v.K_sigma(0, 0), 0.0);
  EXPECT_EQ(v.K_sigma(1, 1), 0.0);
  EXPECT_NEAR(v.K_sigma(0, 0), 1e-5 * std::cos(c.mis[0]) * std::cos(c.mis[1]), 1e-18);
}

}  // namespace
}  // namespace abical
