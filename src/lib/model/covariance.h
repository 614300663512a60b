// Uncertainty of quantities derived from the estimated parameters, by first
// order propagation through the Jacobian of the mapping (automatic
// differentiation of model.h, never a hand-written derivative):
//   C_y = J C_p J^T,  J = dy/dp over the estimated parameters.
// Held parameters carry no uncertainty.
#ifndef ABICAL_MODEL_COVARIANCE_H_
#define ABICAL_MODEL_COVARIANCE_H_

#include <vector>

#include <Eigen/Core>

#include "abical/model.h"

namespace abical {

// rho_ij = C_ij / sqrt(C_ii C_jj); 0 off the diagonal (and 1 on it) where a
// variance is 0.
Eigen::MatrixXd CorrelationFromCovariance(const Eigen::MatrixXd& cov);

// K = diag(scale) U and K^-1, with their covariance. Elements are ordered
// row-major: (K00, K01, K02, K10, ...).
struct KUncertainty {
  Eigen::Matrix3d K_sigma = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d K_inv_sigma = Eigen::Matrix3d::Zero();
  Eigen::Matrix<double, 9, 9> K_cov = Eigen::Matrix<double, 9, 9>::Zero();
  Eigen::Matrix<double, 9, 9> K_inv_cov = Eigen::Matrix<double, 9, 9>::Zero();
};

// `cov` is over `estimated` (model.h ids, the order of the result file).
KUncertainty PropagateToK(const Calibration& c, const std::vector<ParamId>& estimated,
                          const Eigen::MatrixXd& cov);

// dK/dp (row-major K elements) over `estimated`; zero columns for the
// parameters K does not depend on (bias, k2, table).
Eigen::Matrix<double, 9, Eigen::Dynamic> KJacobian(const Calibration& c,
                                                   const std::vector<ParamId>& estimated);

}  // namespace abical

#endif  // ABICAL_MODEL_COVARIANCE_H_
