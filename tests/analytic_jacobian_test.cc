// The analytic model Jacobian (jacobian.cc) against Ceres' automatic
// differentiation of the model's templates (model.h), at random points, every
// block (bias, scale, misalignments, k2, turntable errors) and both angles.
#include "model/jacobian.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include <ceres/jet.h>

#include "abical/model.h"

namespace abical {
namespace {

constexpr double kRelative = 1e-10;

ModelJacobian AutoDiffJacobian(const Calibration& c, double tilt_deg, double rotary_deg) {
  constexpr int kN = kNumParams + 2;
  using J = ceres::Jet<double, kN>;
  J block[kNumBlocks][kNumTable];
  for (ParamId id : AllParams()) {
    block[static_cast<int>(BlockOf(id))][IndexInBlock(id)] = J(c.Get(id), Index(id));
  }
  const J tilt(tilt_deg * kDegToRad, kNumParams);
  const J rotary(rotary_deg * kDegToRad, kNumParams + 1);
  const Vec3<J> v = PredictOutput<J>(
      block[static_cast<int>(Block::kBias)], block[static_cast<int>(Block::kScale)],
      block[static_cast<int>(Block::kMis)], block[static_cast<int>(Block::kK2)],
      block[static_cast<int>(Block::kTable)], tilt, rotary);
  ModelJacobian out;
  for (int i = 0; i < 3; ++i) {
    out.value[i] = v[i].a;
    out.params.row(i) = v[i].v.head<kNumParams>().transpose();
    out.angles.row(i) = v[i].v.tail<2>().transpose();
  }
  return out;
}

Calibration RandomCalibration(std::mt19937_64* rng, double angle_range) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Calibration c;
  for (int i = 0; i < 3; ++i) {
    c.bias[i] = 0.1 * u(*rng);
    c.scale[i] = (u(*rng) > -0.8 ? 1.0 : -1.0) * (0.5 + std::abs(u(*rng)));
    c.k2[i] = 0.05 * u(*rng);
    c.table[i] = angle_range * u(*rng);
  }
  for (double& m : c.mis) m = angle_range * u(*rng);
  // The six angle-dependent table errors (step sizes and harmonics), after
  // the others so that those keep their draws.
  for (int i = 3; i < kNumTable; ++i) c.table[i] = angle_range * u(*rng);
  return c;
}

// |a - b| <= tol * the largest entry of the row (the matrix' own scale).
void ExpectClose(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, const char* what) {
  for (int i = 0; i < a.rows(); ++i) {
    const double scale = std::max(1.0, b.row(i).cwiseAbs().maxCoeff());
    for (int j = 0; j < a.cols(); ++j) {
      EXPECT_LE(std::abs(a(i, j) - b(i, j)), kRelative * scale)
          << what << " row " << i << " col " << j << ": " << a(i, j) << " vs " << b(i, j);
    }
  }
}

TEST(AnalyticJacobian, MatchesAutoDiffAtRandomPoints) {
  std::mt19937_64 rng(20261215);
  std::uniform_real_distribution<double> angle(-400.0, 400.0);
  for (double range : {1e-3, 0.3, 1.5}) {
    for (int trial = 0; trial < 200; ++trial) {
      const Calibration c = RandomCalibration(&rng, range);
      const double t = angle(rng), r = angle(rng);
      const ModelJacobian a = EvaluateModelJacobian(c, t, r);
      const ModelJacobian b = AutoDiffJacobian(c, t, r);
      ExpectClose(a.value, b.value, "value");
      ExpectClose(a.params, b.params, "params");
      ExpectClose(a.angles, b.angles, "angles");
      // Every entry of the params block relative to its own magnitude too
      // where it is not tiny (k2 and table columns included).
      for (int i = 0; i < 3; ++i)
        for (ParamId id : AllParams())
          if (std::abs(b.params(i, Index(id))) > 1e-6)
            EXPECT_NEAR(a.params(i, Index(id)) / b.params(i, Index(id)), 1.0, 1e-9)
                << ParamName(id);
      if (::testing::Test::HasFailure()) return;
    }
  }
}

TEST(AnalyticJacobian, RawBlocksMatchCalibrationOverload) {
  std::mt19937_64 rng(7);
  const Calibration c = RandomCalibration(&rng, 0.01);
  ModelJacobian raw;
  EvaluateModelJacobian(c.bias.data(), c.scale.data(), c.mis.data(), c.k2.data(), c.table.data(),
                        33.0 * kDegToRad, 271.0 * kDegToRad, &raw);
  const ModelJacobian j = EvaluateModelJacobian(c, 33.0, 271.0);
  EXPECT_EQ(raw.value, j.value);
  EXPECT_EQ(raw.params, j.params);
  EXPECT_EQ(raw.angles, j.angles);
  EXPECT_LT((raw.value - PredictOutput(c, 33.0, 271.0)).norm(), 1e-14);
}

TEST(AnalyticJacobian, LinearUnknownsMatchesAutoDiff) {
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 100; ++trial) {
    const Calibration c = RandomCalibration(&rng, trial < 50 ? 1e-3 : 1.0);
    using J = ceres::Jet<double, 12>;
    J scale[3], mis[6];
    for (int i = 0; i < 3; ++i) scale[i] = J(c.scale[i], Index(pid::kScaleX) + i);
    for (int i = 0; i < 6; ++i) mis[i] = J(c.mis[i], Index(pid::kMisXY) + i);
    const Mat3<J> k = KMatrix<J>(scale, mis);
    Eigen::Matrix<double, 12, 12> ref = Eigen::Matrix<double, 12, 12>::Zero();
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) ref.row(4 * i + j) = k(i, j).v.transpose();
      ref(4 * i + 3, Index(pid::kBiasX) + i) = 1.0;
    }
    ExpectClose(LinearUnknownsJacobian(c), ref, "dx/dp");
  }
}

}  // namespace
}  // namespace abical
