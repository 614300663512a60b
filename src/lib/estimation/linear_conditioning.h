// The linear fit's rank message and conditioning warning (linear_conditioning.cc; internal).
#ifndef ABICAL_ESTIMATION_LINEAR_CONDITIONING_H_
#define ABICAL_ESTIMATION_LINEAR_CONDITIONING_H_

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "abical/ingest.h"
#include "abical/result.h"
#include "estimation/linear_fit.h"

namespace abical {

// What the 4 columns (f_x, f_y, f_z, 1) of the design `h` cannot separate,
// one "\n  cannot separate ..." line per null direction.
std::string DescribeDeficiency(const Eigen::MatrixXd& h);

// The conditioning warning of the linear fit `out` (ConditioningWarning of
// the whitened Jacobian over the 12 parameters), "" when the per-axis Gram
// blocks (info[i] = Hw' Hw, dxdp_axis[i] = dx_i/dp_i) show it clearly
// well-conditioned, or when it is.
std::string LinearConditioningWarning(const Dataset& data,
                                      const std::array<Eigen::Matrix4d, 3>& info,
                                      const std::array<Eigen::Matrix4d, 3>& dxdp_axis,
                                      const std::vector<Eigen::Matrix3d>& cov,
                                      const CalibrationResult& out);

}  // namespace abical

#endif  // ABICAL_ESTIMATION_LINEAR_CONDITIONING_H_
