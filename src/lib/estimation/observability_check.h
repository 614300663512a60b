// The turntable fits' observability check (declared in estimation/fit.h:
// CheckObservability, HoldOrRefuse) and the two helpers it shares with the
// full fit (internal: not installed).
#ifndef ABICAL_SRC_LIB_ESTIMATION_OBSERVABILITY_CHECK_H_
#define ABICAL_SRC_LIB_ESTIMATION_OBSERVABILITY_CHECK_H_

#include <vector>

#include <Eigen/Core>

#include "abical/model.h"

namespace abical::estimation {

// The square-root informations of `cov`, zero where one is not positive definite.
std::vector<Eigen::Matrix3d> SqrtInformations(const std::vector<Eigen::Matrix3d>& cov);

// The columns `ids` of a Jacobian over every model parameter (model.h's order).
Eigen::MatrixXd Columns(const Eigen::MatrixXd& j, const std::vector<ParamId>& ids);

}  // namespace abical::estimation

#endif  // ABICAL_SRC_LIB_ESTIMATION_OBSERVABILITY_CHECK_H_
