// Derivatives of the one forward model (model.h), by automatic
// differentiation; used by the noise model, the design analysis and the
// covariance mapping, so that no derivative is written twice by hand.
#ifndef ABICAL_JACOBIAN_H_
#define ABICAL_JACOBIAN_H_

#include <Eigen/Core>

#include "abical/model.h"

namespace abical {

struct ModelJacobian {
  Eigen::Vector3d value;                         // v at the position
  Eigen::Matrix<double, 3, kNumParams> params;   // dv / d(parameter), canonical order
  Eigen::Matrix<double, 3, 2> angles;            // dv / d(tilt_rad, rotary_rad)
};

ModelJacobian EvaluateModelJacobian(const Calibration& c, double tilt_deg,
                                    double rotary_deg);

// The linear model's unknowns x, per axis i: (K_i0, K_i1, K_i2, V0_i), axes
// x, y, z in turn. Returns dx / dp for p = the 12 exact parameters (bias,
// scale, mis in canonical order).
Eigen::Matrix<double, 12, 12> LinearUnknownsJacobian(const Calibration& c);

}  // namespace abical

#endif  // ABICAL_JACOBIAN_H_
