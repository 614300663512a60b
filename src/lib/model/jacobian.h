// Derivatives of the one forward model (model.h), analytic (written once,
// here, and checked against Ceres' automatic differentiation of the model's
// templates in tests/analytic_jacobian_test.cc); used by the full fit's cost,
// the noise model, the design analysis and the covariance mapping.
#ifndef ABICAL_MODEL_JACOBIAN_H_
#define ABICAL_MODEL_JACOBIAN_H_

#include <cstdint>

#include <Eigen/Core>

#include "abical/model.h"

namespace abical {

struct ModelJacobian {
  Eigen::Vector3d value;                        // v at the position
  Eigen::Matrix<double, 3, kNumParams> params;  // dv / d(parameter), canonical order
  Eigen::Matrix<double, 3, 2> angles;           // dv / d(commanded tilt_rad, rotary_rad)
};

// Without a time: the drift columns are 0 and the value has no drift term.
ModelJacobian EvaluateModelJacobian(const Calibration& c, double tilt_deg, double rotary_deg);
// At a position with its time: + bias_i_dt * dt_s in the value, dt_s in the
// drift columns (dv_i / d bias_i_dt).
ModelJacobian EvaluateModelJacobian(const Calibration& c, const Position& p);
// Adds the drift of `drift` (bias_x_dt..bias_z_dt) at dt_s to `out`.
void AddDriftJacobian(const double* drift, double dt_s, ModelJacobian* out);
// The same over raw parameter blocks (the layout of Calibration's blocks) and
// angles in rad: what the full fit's cost function calls.
void EvaluateModelJacobian(const double* bias, const double* scale, const double* mis,
                           const double* k2, const double* table, double tilt_rad,
                           double rotary_rad, ModelJacobian* out);

// sin and cos of the nine angle parameters: the six misalignments (s[0..5],
// c[0..5]), then the three table constants (s[6..8], c[6..8]).
struct AngleTrig {
  double s[9];
  double c[9];
};
AngleTrig TrigOfAngles(const double* mis, const double* table);

// TrigOfAngles of the last values asked for, kept while they do not change
// (compared bit for bit, so it returns exactly what TrigOfAngles would). A
// solver evaluates every position at the same parameters: one memo per
// problem, shared by its cost functions, so that only the first position
// computes them. Not thread-safe: one per problem, and the estimation core
// evaluates on one thread.
class AngleTrigMemo {
 public:
  const AngleTrig& Of(const double* mis, const double* table);

 private:
  uint64_t key_[9] = {};
  AngleTrig trig_ = {};
  bool valid_ = false;
};

// The same with the trig of the angle parameters (TrigOfAngles of the mis and
// table blocks) and of the commanded rotary angle given: a cost function
// computes the rotary angle's once, when it is built (rotary_rad itself is
// needed too, for rotary_scale).
void EvaluateModelJacobian(const double* bias, const double* scale, const double* k2,
                           const double* table, const AngleTrig& trig, double tilt_rad,
                           double rotary_rad, double sin_rotary, double cos_rotary,
                           ModelJacobian* out);

// The linear model's unknowns x, per axis i: (K_i0, K_i1, K_i2, V0_i), axes
// x, y, z in turn. Returns dx / dp for p = the 12 exact parameters (bias,
// scale, mis in canonical order).
Eigen::Matrix<double, 12, 12> LinearUnknownsJacobian(const Calibration& c);

}  // namespace abical

#endif  // ABICAL_MODEL_JACOBIAN_H_
