// Set-up shared by the turntable estimators (setup.cc; internal).
#ifndef ABICAL_ESTIMATION_SETUP_H_
#define ABICAL_ESTIMATION_SETUP_H_

#include <vector>

#include <Eigen/Core>

#include "abical/ingest.h"
#include "abical/model.h"
#include "abical/status.h"
#include "estimation/fit.h"
#include "estimation/linear_fit.h"

namespace abical {
namespace estimation {

// The options of the linear fit that starts a full or thermal fit.
LinearFitOptions LinearStartOptions(const FullFitOptions& options);

// The parameters a full or thermal fit asks the observability check for: the
// 12 linear ones, k2 with nonlinearity, the turntable errors asked for.
std::vector<ParamId> RequestedParams(const FullFitOptions& options);

// options.drift: each position's mean time (the middle of its first and last
// sample) about their mean t_ref, into positions[k].dt_s. Refused, naming the
// file, when a position has no time (no time_s column).
Status AssignPositionTimes(const Dataset& data, std::vector<Position>* positions, double* t_ref_s);

// The square-root informations of the observation covariances; refused,
// naming the position, when one is not positive definite.
Status Whiten(const Dataset& data, const std::vector<Eigen::Matrix3d>& cov,
              std::vector<Eigen::Matrix3d>* w);

}  // namespace estimation
}  // namespace abical

#endif  // ABICAL_ESTIMATION_SETUP_H_
