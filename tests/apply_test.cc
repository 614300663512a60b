// Applying a calibration: corrected specific force, inclination, toolface
// and their propagated sigma, checked against a Monte Carlo.
#include "abical/apply.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

#include "abical/calibrate.h"
#include "abical/result.h"
#include "abical/simulate.h"
#include "test_support.h"
#include "util/stats.h"

namespace abical {
namespace {

constexpr double kExact = 1e-12;  // inverting the model: round-off of a few operations

// A fitted result on the eight scheme (real covariance, real correlations).
CalibrationResult FittedResult(const Calibration& truth) {
  SimulationOptions so;
  so.samples_per_position = 100;
  so.sigma = 2e-5;
  so.seed = 99;
  const Dataset d = SimulateDataset(truth, EightPositionScheme(), so);
  Config c;
  auto r = FitWithConfig(d, c);
  EXPECT_TRUE(r.ok()) << r.status().message();
  return *r;
}

TEST(Apply, InclinationAndToolfaceFollowTheDocumentedFrame) {
  // Tool pointing straight down (zb along gravity): f = (0, 0, -1).
  EXPECT_NEAR(InclinationDeg({0, 0, -1}), 0.0, kExact);
  EXPECT_TRUE(std::isnan(ToolfaceDeg({0, 0, -1})));
  // Horizontal tool, xb up: I = 90, toolface 0 (xb on the high side).
  EXPECT_NEAR(InclinationDeg({1, 0, 0}), 90.0, kExact);
  EXPECT_NEAR(ToolfaceDeg({1, 0, 0}), 0.0, kExact);
  // yb on the high side: 90 deg about +zb from xb.
  EXPECT_NEAR(ToolfaceDeg({0, 1, 0}), 90.0, kExact);
  EXPECT_NEAR(ToolfaceDeg({0, -1, 0}), 270.0, kExact);
  // Tilted 30 deg from vertical.
  const double s = std::sin(30 * kDegToRad), c = std::cos(30 * kDegToRad);
  EXPECT_NEAR(InclinationDeg({s, 0, -c}), 30.0, kExact);
  // The table's home position (yb up): horizontal, toolface 90.
  const Eigen::Vector3d home = SpecificForceBody(Calibration(), 0.0, 0.0);
  EXPECT_NEAR(InclinationDeg(home), 90.0, kExact);
  EXPECT_NEAR(ToolfaceDeg(home), 90.0, kExact);
}

TEST(Apply, NoiselessReadingsGiveTheTrueSpecificForce) {
  Calibration truth = test::QuartzFlexTruth();
  truth.k2 = {3e-5, -2e-5, 1e-5};
  CalibrationResult r;
  r.calibration = truth;
  for (double tilt : {0.0, 35.0, 120.0, 250.0}) {
    for (double rot : {0.0, 80.0, 200.0}) {
      const Eigen::Vector3d f = SpecificForceBody(truth, tilt, rot);
      const AppliedReading a =
          ApplyCalibration(r, PredictOutput(truth, tilt, rot), Eigen::Matrix3d::Zero());
      EXPECT_LT((a.f_g - f).norm(), kExact) << tilt << " " << rot;
      EXPECT_NEAR(a.inclination_deg, InclinationDeg(f), 1e-9);
      EXPECT_EQ(a.f_sigma, Eigen::Vector3d::Zero());  // no covariance, no noise
    }
  }
}

// Draws calibrations from N(p, C) and readings from N(v, row_sigma^2 I),
// applies the same formulas to each draw, and compares the scatter with the
// propagated sigma.
void CheckAgainstMonteCarlo(const CalibrationResult& r, const Eigen::Vector3d& v, double row_sigma,
                            uint64_t seed) {
  const int p = static_cast<int>(r.estimated.size());
  const Eigen::MatrixXd l = r.cov_estimated.llt().matrixL();
  const Eigen::Matrix3d v_cov = Eigen::Matrix3d::Identity() * row_sigma * row_sigma;
  const AppliedReading a = ApplyCalibration(r, v, v_cov);
  constexpr int kDraws = 4000;
  NormalRng rng(seed);
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(5), sum2 = Eigen::VectorXd::Zero(5);
  for (int k = 0; k < kDraws; ++k) {
    Eigen::VectorXd z(p);
    for (int i = 0; i < p; ++i) z[i] = rng.Normal();
    const Eigen::VectorXd dp = l * z;
    Calibration c = r.calibration;
    for (int i = 0; i < p; ++i) c.Set(r.estimated[i], c.Get(r.estimated[i]) + dp[i]);
    Eigen::Vector3d vn = v;
    for (int i = 0; i < 3; ++i) vn[i] += row_sigma * rng.Normal();
    const Eigen::Vector3d f = CorrectReading(c, vn);
    Eigen::VectorXd y(5);
    y << f, InclinationDeg(f), ToolfaceDeg(f);
    // Centre on the unperturbed values: the variance sums stay well conditioned.
    y.head<3>() -= a.f_g;
    y[3] -= a.inclination_deg;
    y[4] -= a.toolface_deg;
    sum += y;
    sum2 += y.cwiseAbs2();
  }
  const Eigen::VectorXd mean = sum / kDraws;
  const Eigen::VectorXd sd =
      ((sum2 / kDraws - mean.cwiseAbs2()) * kDraws / (kDraws - 1.0)).cwiseSqrt();
  // 4 standard errors of a sample sigma from kDraws draws (1/sqrt(2 (N-1)) ~ 1.1%).
  const double tol = 4.0 / std::sqrt(2.0 * (kDraws - 1));
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(sd[i] / a.f_sigma[i], 1.0, tol) << "axis " << i;
  EXPECT_NEAR(sd[3] / a.inclination_sigma_deg, 1.0, tol);
  EXPECT_NEAR(sd[4] / a.toolface_sigma_deg, 1.0, tol);
}

TEST(Apply, PropagatedSigmaMatchesMonteCarloOfTheCovariance) {
  const Calibration truth = test::QuartzFlexTruth();
  const CalibrationResult r = FittedResult(truth);
  // Readings at 60 deg inclination and at 20 deg (toolface well defined).
  for (const auto& [tilt, rot] : {std::pair{30.0, 40.0}, std::pair{70.0, 200.0}}) {
    const Eigen::Vector3d v = PredictOutput(truth, tilt, rot);
    SCOPED_TRACE("tilt " + std::to_string(tilt));
    CheckAgainstMonteCarlo(r, v, 0.0, 12345);   // the calibration's share alone
    CheckAgainstMonteCarlo(r, v, 3e-5, 54321);  // plus a single row's noise
  }
}

TEST(Apply, CalibrationShareIsTheCovarianceMapped) {
  const CalibrationResult r = FittedResult(test::QuartzFlexTruth());
  const Eigen::Vector3d v = PredictOutput(r.calibration, 30.0, 40.0);
  const AppliedReading cal_only = ApplyCalibration(r, v, Eigen::Matrix3d::Zero());
  const AppliedReading with_noise = ApplyCalibration(r, v, Eigen::Matrix3d::Identity() * 1e-10);
  EXPECT_GT(cal_only.f_sigma.minCoeff(), 0.0);
  EXPECT_LT((cal_only.f_cov - cal_only.f_cov_calibration).norm(), 1e-30);
  EXPECT_LT((with_noise.f_cov_calibration - cal_only.f_cov).norm(), 1e-30);
  EXPECT_GT(with_noise.f_sigma[0], cal_only.f_sigma[0]);
}

TEST(ApplyCli, WritesOneRowPerInputRowAndRefusesBadInput) {
  const Calibration truth = test::QuartzFlexTruth();
  test::TempDir dir;
  CalibrationResult r = FittedResult(truth);
  test::WriteText(dir.File("r.yaml"), ResultToYaml(r));
  std::string csv = "position,tilt_deg,rotary_deg,vx,vy,vz\n";
  for (double t : {10.0, 100.0}) {
    const Eigen::Vector3d v = PredictOutput(truth, t, 30.0);
    csv += "p" + std::to_string(static_cast<int>(t)) + "," + std::to_string(t) + ",30," +
           std::to_string(v[0]) + "," + std::to_string(v[1]) + "," + std::to_string(v[2]) + "\n";
  }
  test::WriteText(dir.File("d.csv"), csv);
  auto run = test::RunCli("apply '" + dir.File("r.yaml") + "' '" + dir.File("d.csv") + "' -o '" +
                          dir.File("o.csv") + "'");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const std::string out = test::ReadText(dir.File("o.csv"));
  EXPECT_EQ(out.rfind("position,tilt_deg,rotary_deg,fx_g,fy_g,fz_g,fx_sigma_g", 0), 0u) << out;
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 3);
  EXPECT_NE(out.find("\np10,10,30,"), std::string::npos) << out;

  test::WriteText(dir.File("bad.csv"), "vx,vy\n1,2\n");
  run = test::RunCli("apply '" + dir.File("r.yaml") + "' '" + dir.File("bad.csv") + "' -o '" +
                     dir.File("o2.csv") + "'");
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.err.find("vz"), std::string::npos) << run.err;
  EXPECT_FALSE(test::FileExists(dir.File("o2.csv")));
}

}  // namespace
}  // namespace abical
