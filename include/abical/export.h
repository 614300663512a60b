// A calibration in the formats the peers read, so that a user can move it into
// the tool they already use. Both carry the linear part only (v = K f + bias):
// a result with a nonlinearity k2 or thermal coefficients is refused.
//
// imu_tk (CalibratedTriad::save, text): the misalignment T, the scale K and
// the bias b, read back as a = T K (raw - b). For accelerometers T is unit
// upper triangular. abical's K^-1 is not (docs/estimators.md, "imu_tk
// interoperation"), so the export takes the QR factorisation
//   accel_per_g K^-1 = Q R,   R upper triangular with a positive diagonal,
// and writes K_imu = diag(R), T = R K_imu^-1: imu_tk's a is then abical's
// specific force (times accel_per_g) expressed in imu_tk's gauge, the frame
// whose z is the z input axis and whose y lies in the y-z plane (Q^T a_abical).
// Norms, the angles between input axes, scales and biases are preserved.
//
// imucal (CalibrationInfo.to_json, format 2.0.0, cal_type Ferraris): acc =
// R_a^-1 K_a^-1 (raw - b_a), K_a diagonal, R_a with unit rows (the input
// axes). From K: K_a = diag(|row i of K|) / accel_per_g, R_a = the rows of K
// normalised; the frame is abical's body frame. The gyroscope entries, which
// abical does not calibrate, are identity and zero, as the comment says.
#ifndef ABICAL_EXPORT_H_
#define ABICAL_EXPORT_H_

#include <string>

#include "abical/result.h"
#include "abical/status.h"

namespace abical {

// accel_per_g: the unit the peer's output is in, per g (9.80665 for m/s^2, 1 for g).
Expected<std::string> ToImuTkCalib(const CalibrationResult& r, double accel_per_g);
Expected<std::string> ToImucalJson(const CalibrationResult& r, double accel_per_g,
                                   const std::string& accel_unit);

}  // namespace abical

#endif  // ABICAL_EXPORT_H_
