// Thermal calibration: one joint Ceres fit over all temperature plateaus.
//
// Position k at mean temperature T_k (the CSV's temp_c, averaged over its
// dwell) is predicted by model.h's PredictOutput with every triad parameter
// evaluated at T_k (thermal_model.h):
//   r_k = L_k^-1 (v_model(theta_k, psi_k; p(T_k), table) - vbar_k)
// The unknowns are the order-0 parameters (docs/model.md names, at T_ref), the
// turntable errors (constant) and the coefficients p_tk. Covariance by
// ceres::Covariance, predicted covariance from the information matrix, as
// for the isothermal fit (fit.h).
//
// Observability: a group of order n needs n + 1 distinct temperature
// plateaus; fewer are refused with a message naming the group, as is any
// other rank deficiency of the joint Jacobian.
#ifndef ABICAL_ESTIMATION_THERMAL_H_
#define ABICAL_ESTIMATION_THERMAL_H_

#include <functional>
#include <string_view>
#include <vector>

#include "abical/ingest.h"
#include "abical/model.h"
#include "abical/options.h"
#include "abical/result.h"
#include "abical/status.h"
#include "estimation/fit.h"
#include "ingest/plateaus.h"
#include "model/thermal_result.h"

namespace abical {

struct ThermalFitOptions {
  FullFitOptions base;     // what the isothermal fit takes (noise, turntable, k2, ...)
  ThermalOptions thermal;  // orders, T_ref, plateau tolerance, drift limit (options.h)
};

// result.model = "thermal"; result.calibration holds p_0 (at T_ref) and the
// turntable errors; result.thermal the coefficients and the joint covariance.
Expected<CalibrationResult> FitThermal(const Dataset& data, const ThermalFitOptions& options);

}  // namespace abical

#endif  // ABICAL_ESTIMATION_THERMAL_H_
