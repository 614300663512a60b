// Field calibration without known orientations (model `gravity_norm`): the
// unit is tumbled by hand into still orientations, and only the magnitude of
// gravity is known, not its direction.
//
// Per still interval k (mean output vbar_k), with the triad model of
// docs/model.md inverted (k2 = 0):
//   f_k = K^-1 (vbar_k - bias),  K = diag(scale) U(mis)          [g]
//   r_k = (|f_k| - g_local) / sigma_k,
//   sigma_k^2 = n_k^T K^-1 Sigma_k K^-T n_k,  n_k = f_k / |f_k|,
// Sigma_k the covariance of the interval mean (scatter / samples, noise.h).
//
// Gauge: |f| is unchanged when the body frame rotates, so K is known only up
// to K R^T. The body frame is the instrument's own: u_x defines x
// (mis_xy = mis_xz = 0) and u_y lies in the x-y plane (mis_yz = 0); then K
// is lower triangular, and every invertible K has exactly one such form (its
// LQ factor). Estimated: bias (3), scale (3), mis_yx, mis_zx, mis_zy (9); held
// at 0 and listed as held: mis_xy, mis_xz, mis_yz.
//
// Local gravity is an input: a common factor c on every scale and on
// g_local leaves every r_k unchanged, so the two cannot be told apart.
//
// Start: the closed-form ellipsoid fit (linear least squares of a quadric in
// the readings, K from the Cholesky factor of its shape matrix), then Ceres
// with an optional robust loss; covariance from Ceres and predicted from the
// information matrix, as for the turntable fit.
#ifndef ABICAL_ESTIMATION_GRAVITY_FIT_H_
#define ABICAL_ESTIMATION_GRAVITY_FIT_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "abical/ingest.h"
#include "abical/model.h"
#include "abical/options.h"
#include "abical/result.h"
#include "abical/status.h"
#include "ingest/tumble_log.h"

namespace abical {

// Standard gravity: the g of scale factors when local gravity is given in m/s^2.
constexpr double kStandardGravityMs2 = 9.80665;

// The 9 parameters a tumble determines, and the 3 the gauge holds at 0.
const std::vector<ParamId>& GravityNormEstimated();
const std::vector<ParamId>& GravityNormHeld();

// Singular values of the column-normalised whitened Jacobian below this
// fraction of the largest are taken as zero for a tumble. Measured over 20
// random draws each: 12 orientations over the whole sphere give a
// normalised condition number of 3 to 90 (30: 2 to 5); within a 60 deg cone
// 120 to 1200, a 45 deg cone 550 to 4500, a 30 deg cone 3000 to 18000.
// Beyond 1000 the weakest combination (bias and scale of the axis the cone
// is about) is known 1000 times worse than the best: no calibration.
constexpr double kGravityRankTolerance = 1e-3;
// Fewer still intervals than parameters leave nothing to check the fit with.
constexpr int kGravityMinIntervals = 9;

struct GravityFitOptions {
  GravityOptions gravity;    // local gravity (input, never estimated)
  NoiseOptions noise;        // sigma_floor used; angle noise has no meaning here
  RobustOptions robust;      // loss and outlier threshold
  int max_iterations = 100;  // Levenberg-Marquardt iterations
  std::string output_unit = "g";
  double nominal_scale = 1.0;
};

// |f_b| of a still interval in the g of the scale factors: `local` for unit g,
// local / 9.80665 for m/s2.
double GravityNormG(const GravityOptions& g);
// The g of the scale factors in m/s^2 (0 when it is "the local g" given as 1 g
// and so unknown in m/s^2: then figures stay in g).
double GravityUnitMs2(const GravityOptions& g);

// The closed-form start: the quadric through the readings, then K (lower
// triangular) and bias. Fails with a clear message when the readings do not
// determine an ellipsoid (fewer than 9, all on one plane or conic, not
// positive definite).
Expected<Calibration> EllipsoidFit(const std::vector<Eigen::Vector3d>& readings,
                                   double gravity_norm_g, const std::string& source);

// The whitened Jacobian `jw`'s rank over GravityNormEstimated() at `cal`:
// refuses directions the orientations cannot separate (ellipsoid.cc).
Status CheckNormRank(const Dataset& data, const Eigen::MatrixXd& jw, const Calibration& cal);

// What the gauge of the gravity-norm fit means, for people (gravity_norm.cc).
std::string GaugeWarning(const GravityFitOptions& options);
// The readings' units as units.h resolves them: with gravity.unit m/s2 and
// the sensor's units left at their defaults, the readings are in m/s2.
void SetReadingUnits(const GravityFitOptions& options, CalibrationResult* out);

// The field calibration of the still intervals in `data` (tilt and rotary
// ignored). Result: model "gravity_norm", estimated = GravityNormEstimated(),
// held = GravityNormHeld() and a warning that says so. Residuals, per
// interval: `residual` = observed minus the model's output for |f| = g along
// the interval's own direction (output units), `normalized` that per axis in
// sigma of the mean, `norm` the studentised |r_k|.
Expected<CalibrationResult> FitGravityNorm(const Dataset& data, const GravityFitOptions& options);

// |CorrectReading(v)| - g for samples: RMS and largest absolute value, in g
// and (when the g is known in m/s^2) in m/s^2.
struct NormCheck {
  long samples = 0;
  double rms_g = 0.0, max_abs_g = 0.0;
  double rms_ms2 = 0.0, max_abs_ms2 = 0.0;
};
NormCheck CheckGravityNorm(const Calibration& c, const std::vector<Eigen::Vector3d>& samples,
                           const GravityOptions& gravity);

}  // namespace abical

#endif  // ABICAL_ESTIMATION_GRAVITY_FIT_H_
