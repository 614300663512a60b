#include "abical/jacobian.h"

#include <ceres/jet.h>

namespace abical {

ModelJacobian EvaluateModelJacobian(const Calibration& c, double tilt_deg,
                                    double rotary_deg) {
  constexpr int kN = kNumParams + 2;
  using J = ceres::Jet<double, kN>;
  J block[kNumBlocks][6];
  for (int id = 0; id < kNumParams; ++id) {
    J& p = block[static_cast<int>(BlockOf(id))][IndexInBlock(id)];
    p = J(c.Get(id), id);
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

Eigen::Matrix<double, 12, 12> LinearUnknownsJacobian(const Calibration& c) {
  using J = ceres::Jet<double, 12>;
  J scale[3], mis[6];
  for (int i = 0; i < 3; ++i) scale[i] = J(c.scale[i], pid::kScaleX + i);
  for (int i = 0; i < 6; ++i) mis[i] = J(c.mis[i], pid::kMisXY + i);
  const Mat3<J> k = KMatrix<J>(scale, mis);
  Eigen::Matrix<double, 12, 12> d = Eigen::Matrix<double, 12, 12>::Zero();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) d.row(4 * i + j) = k(i, j).v.transpose();
    d(4 * i + 3, pid::kBiasX + i) = 1.0;
  }
  return d;
}

}  // namespace abical
