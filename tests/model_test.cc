#include "abical/model.h"

#include <gtest/gtest.h>

#include <cmath>

#include <Eigen/Dense>

#include "model/jacobian.h"
#include "test_support.h"
#include "util/stats.h"

namespace abical {
namespace {

constexpr double kExact = 1e-14;  // double-precision round-off of a few operations

TEST(Model, HomePositionSeesOneGAlongY) {
  const Calibration ideal;
  const Eigen::Vector3d f = SpecificForceBody(ideal, 0.0, 0.0);
  EXPECT_NEAR(f[0], 0.0, kExact);
  EXPECT_NEAR(f[1], 1.0, kExact);
  EXPECT_NEAR(f[2], 0.0, kExact);
}

TEST(Model, TiltAndRotaryFollowMODEL) {
  const Calibration ideal;
  // Rx(90)^T (0,1,0) = (0, 0, -1): body z points down.
  Eigen::Vector3d f = SpecificForceBody(ideal, 90.0, 0.0);
  EXPECT_NEAR(f[2], -1.0, kExact);
  // Rz(90)^T (0,1,0) = (1, 0, 0).
  f = SpecificForceBody(ideal, 0.0, 90.0);
  EXPECT_NEAR(f[0], 1.0, kExact);
  EXPECT_NEAR(f[1], 0.0, kExact);
}

TEST(Model, SpecificForceIsAUnitVectorWithTableErrors) {
  Calibration c;
  c.table = {1e-4, -2e-4, 3e-4};
  for (double t : {0.0, 35.0, 123.0, 270.0})
    for (double r : {0.0, 45.0, 200.0}) EXPECT_NEAR(SpecificForceBody(c, t, r).norm(), 1.0, kExact);
}

TEST(Model, InputAxesMatchTheFormulas) {
  const double m[6] = {0.01, -0.02, 0.03, 0.015, -0.025, 0.005};
  const Eigen::Matrix3d u = InputAxes(m);
  EXPECT_NEAR(u(0, 0), std::cos(0.01) * std::cos(-0.02), kExact);
  EXPECT_NEAR(u(1, 0), std::sin(0.03) * std::cos(0.015), kExact);
  EXPECT_NEAR(u(2, 1), std::sin(0.005), kExact);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(u.row(i).norm(), 1.0, kExact);
}

TEST(Model, KRoundTripIsExact) {
  NormalRng rng(7);
  for (int trial = 0; trial < 100; ++trial) {
    Calibration c;
    for (int i = 0; i < 3; ++i) {
      c.scale[i] = 0.5 + rng.Uniform() * 3.0;
      c.bias[i] = rng.Normal() * 0.01;
    }
    // Angles up to a few degrees: no small-angle approximation anywhere.
    for (double& m : c.mis) m = rng.Normal() * 0.05;
    Calibration back;
    ASSERT_TRUE(CalibrationFromK(KFromCalibration(c), Eigen::Vector3d(c.bias.data()), &back));
    for (ParamId id : TriadLinearParams()) {
      EXPECT_NEAR(back.Get(id), c.Get(id), 1e-13 * std::max(1.0, std::abs(c.Get(id))))
          << ParamName(id);
    }
  }
}

TEST(Model, ZeroRowOfKIsRefused) {
  Eigen::Matrix3d k = Eigen::Matrix3d::Identity();
  k.row(1).setZero();
  Calibration c;
  EXPECT_FALSE(CalibrationFromK(k, Eigen::Vector3d::Zero(), &c));
}

TEST(Model, CorrectReadingInvertsTheModelExactlyWithK2) {
  Calibration c = test::QuartzFlexTruth();
  c.k2 = {3e-4, -2e-4, 5e-4};
  for (double t : {0.0, 35.26, 150.0})
    for (double r : {0.0, 90.0, 222.0}) {
      const Eigen::Vector3d f = SpecificForceBody(c, t, r);
      const Eigen::Vector3d a = CorrectReading(c, PredictOutput(c, t, r));
      EXPECT_LT((a - f).norm(), 1e-13);
    }
}

TEST(Model, NamesRoundTrip) {
  for (ParamId id : AllParams()) {
    auto back = ParamIdFromName(ParamName(id));
    ASSERT_TRUE(back.has_value());
    EXPECT_EQ(*back, id);
    EXPECT_EQ(ParamOf(BlockOf(id), IndexInBlock(id)), id);
  }
  EXPECT_FALSE(ParamIdFromName("bias_w").has_value());
}

TEST(Jacobian, MatchesCentralDifferences) {
  Calibration c = test::QuartzFlexTruth();
  c.k2 = {1e-3, 2e-3, -1e-3};
  c.table = {1e-4, 2e-4, -3e-4, 1e-5, -2e-5, 2e-5, -1.5e-5, 3e-5, 1e-5};
  const double t = 47.0, r = 123.0;
  const ModelJacobian j = EvaluateModelJacobian(c, t, r);
  EXPECT_LT((j.value - PredictOutput(c, t, r)).norm(), kExact);
  const double h = 1e-6;
  for (ParamId id : AllParams()) {
    Calibration a = c, b = c;
    a.Set(id, c.Get(id) + h);
    b.Set(id, c.Get(id) - h);
    const Eigen::Vector3d num = (PredictOutput(a, t, r) - PredictOutput(b, t, r)) / (2 * h);
    EXPECT_LT((num - j.params.col(Index(id))).norm(), 1e-8) << ParamName(id);
  }
  const double hd = h / kDegToRad;
  const Eigen::Vector3d dt = (PredictOutput(c, t + hd, r) - PredictOutput(c, t - hd, r)) / (2 * h);
  EXPECT_LT((dt - j.angles.col(0)).norm(), 1e-8);
  const Eigen::Vector3d dr = (PredictOutput(c, t, r + hd) - PredictOutput(c, t, r - hd)) / (2 * h);
  EXPECT_LT((dr - j.angles.col(1)).norm(), 1e-8);
}

// The angle-dependent table errors enter as docs/model.md writes them: the
// table reaches theta_t, psi_t, and the model at the commanded angles with
// them equals the ideal table's model at (theta_t, psi_t). Commanded angles
// are not wrapped: 270 deg is 3 pi / 2, so rotary_scale acts on 270 deg.
TEST(Model, AngleDependentTableErrorsMoveTheAnglesTheTableReaches) {
  Calibration c = test::QuartzFlexTruth();
  c.table = {1e-4, 0.0, 0.0, 1e-5, -2e-5, 2e-5, -1.5e-5, 3e-5, 1e-5};
  for (double t : {0.0, 35.0, 215.0, 315.0}) {
    for (double r : {0.0, 90.0, 270.0}) {
      const double tr = t * kDegToRad, rr = r * kDegToRad;
      const double tt = tr + 1e-4 + 1e-5 * tr + 2e-5 * std::cos(tr) - 1.5e-5 * std::sin(tr);
      const double rt = rr - 2e-5 * rr + 3e-5 * std::cos(rr) + 1e-5 * std::sin(rr);
      EXPECT_NEAR(TrueTiltAngle(tr, c.table.data()), tt, 1e-15);
      EXPECT_NEAR(TrueRotaryAngle(rr, c.table.data()), rt, 1e-15);
      Calibration ideal = c;
      ideal.table.fill(0.0);
      EXPECT_LT(
          (PredictOutput(c, t, r) - PredictOutput(ideal, tt / kDegToRad, rt / kDegToRad)).norm(),
          1e-13);
    }
  }
}

}  // namespace
}  // namespace abical
