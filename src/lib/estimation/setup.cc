// Set-up shared by the turntable estimators: the linear start's options, the
// parameters asked for, position times for the drift, and the whitening.
#include "estimation/setup.h"

#include <cmath>
#include <string>
#include <vector>

#include "noise/observation_noise.h"

namespace abical {
namespace estimation {

LinearFitOptions LinearStartOptions(const FullFitOptions& options) {
  LinearFitOptions lo;
  lo.noise = options.noise;
  lo.outlier_threshold = options.robust.outlier_threshold;
  lo.output_unit = options.output_unit;
  lo.nominal_scale = options.nominal_scale;
  return lo;
}

std::vector<ParamId> RequestedParams(const FullFitOptions& options) {
  std::vector<ParamId> requested;
  for (ParamId id : TriadLinearParams()) requested.push_back(id);
  if (options.nonlinearity)
    for (ParamId id : {pid::kK2X, pid::kK2Y, pid::kK2Z}) requested.push_back(id);
  for (ParamId id : options.turntable) requested.push_back(id);
  return requested;
}

// options.drift: each position's mean time (the middle of its first and last
// sample) about their mean t_ref, into positions[k].dt_s. Refused, naming the
// file, when a position has no time (no time_s column).
Status AssignPositionTimes(const Dataset& data, std::vector<Position>* positions, double* t_ref_s) {
  double sum = 0.0;
  std::vector<double> mid;
  for (const PositionData& p : data.positions) {
    const double t = 0.5 * (p.time_first_s + p.time_last_s);
    if (!std::isfinite(t)) {
      return InvalidInput(data.source + ":" + std::to_string(p.first_line) + ": position '" +
                          p.label +
                          "' has no time: a linear bias drift (--drift bias, model.drift: bias) "
                          "needs the time of every position (a time_s column)");
    }
    mid.push_back(t);
    sum += t;
  }
  *t_ref_s = mid.empty() ? 0.0 : sum / static_cast<double>(mid.size());
  for (size_t k = 0; k < mid.size(); ++k) (*positions)[k].dt_s = mid[k] - *t_ref_s;
  return Status::Ok();
}

// The square-root informations of the observation covariances.
Status Whiten(const Dataset& data, const std::vector<Eigen::Matrix3d>& cov,
              std::vector<Eigen::Matrix3d>* w) {
  w->assign(cov.size(), Eigen::Matrix3d::Zero());
  for (size_t k = 0; k < cov.size(); ++k) {
    if (!SqrtInformation(cov[k], &(*w)[k])) {
      return InvalidInput(data.source + ":" + std::to_string(data.positions[k].first_line) +
                          ": position '" + data.positions[k].label +
                          "' has an observation covariance that is not positive definite");
    }
  }
  return Status::Ok();
}

}  // namespace estimation
}  // namespace abical
