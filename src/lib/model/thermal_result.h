// A thermal result looked at one temperature (thermal_model.cc; internal).
#ifndef ABICAL_MODEL_THERMAL_RESULT_H_
#define ABICAL_MODEL_THERMAL_RESULT_H_

#include "abical/result.h"

namespace abical {

// The isothermal result at `temp_c`: parameters p(T) and their covariance
// C(T) = A C_joint A^T over `estimated` (A = dp(T)/d(p_0, p_tk)). An
// isothermal result comes back unchanged. What apply, summaries and reports
// use to look at a thermal result at one temperature.
CalibrationResult AtTemperature(const CalibrationResult& r, double temp_c);

}  // namespace abical

#endif  // ABICAL_MODEL_THERMAL_RESULT_H_
