#include "model/covariance.h"

#include <cmath>

#include <ceres/jet.h>
#include <Eigen/Dense>

namespace abical {

Eigen::MatrixXd CorrelationFromCovariance(const Eigen::MatrixXd& cov) {
  const Eigen::Index n = cov.rows();
  Eigen::MatrixXd rho = Eigen::MatrixXd::Identity(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) {
      if (i == j) continue;
      const double d = cov(i, i) * cov(j, j);
      rho(i, j) = d > 0.0 ? cov(i, j) / std::sqrt(d) : 0.0;
    }
  }
  return rho;
}

Eigen::Matrix<double, 9, Eigen::Dynamic> KJacobian(const Calibration& c,
                                                   const std::vector<ParamId>& estimated) {
  // K depends on the 3 scales and 6 misalignments only: differentiate wrt those.
  using J = ceres::Jet<double, 9>;
  J scale[3], mis[6];
  for (int i = 0; i < 3; ++i) scale[i] = J(c.scale[i], i);
  for (int i = 0; i < 6; ++i) mis[i] = J(c.mis[i], 3 + i);
  const Mat3<J> k = KMatrix<J>(scale, mis);
  Eigen::Matrix<double, 9, 9> d;  // columns: scale_x..z, mis_xy..zy
  for (int r = 0; r < 3; ++r)
    for (int col = 0; col < 3; ++col) d.row(3 * r + col) = k(r, col).v.transpose();
  Eigen::Matrix<double, 9, Eigen::Dynamic> out(9, estimated.size());
  out.setZero();
  for (size_t a = 0; a < estimated.size(); ++a) {
    const ParamId id = estimated[a];
    if (BlockOf(id) == Block::kScale) out.col(a) = d.col(IndexInBlock(id));
    if (BlockOf(id) == Block::kMis) out.col(a) = d.col(3 + IndexInBlock(id));
  }
  return out;
}

KUncertainty PropagateToK(const Calibration& c, const std::vector<ParamId>& estimated,
                          const Eigen::MatrixXd& cov) {
  KUncertainty u;
  if (cov.rows() != static_cast<Eigen::Index>(estimated.size()) || estimated.empty()) return u;
  const Eigen::Matrix<double, 9, Eigen::Dynamic> jk = KJacobian(c, estimated);
  // d(K^-1) = -K^-1 dK K^-1, so vec_r(d K^-1) = -(K^-1 (x) K^-T) vec_r(dK)
  // in row-major vectorisation.
  const Eigen::Matrix3d k_inv = KFromCalibration(c).inverse();
  Eigen::Matrix<double, 9, 9> m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) m(3 * i + j, 3 * a + b) = -k_inv(i, a) * k_inv(b, j);
  u.K_cov = jk * cov * jk.transpose();
  u.K_inv_cov = m * u.K_cov * m.transpose();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      u.K_sigma(i, j) = std::sqrt(std::max(0.0, u.K_cov(3 * i + j, 3 * i + j)));
      u.K_inv_sigma(i, j) = std::sqrt(std::max(0.0, u.K_inv_cov(3 * i + j, 3 * i + j)));
    }
  }
  return u;
}

}  // namespace abical
