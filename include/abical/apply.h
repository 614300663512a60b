/// \file
/// Using a calibration: readings back to specific force, inclination and
/// gravity toolface, each with its 1 sigma.
///
/// Frame (docs/model.md's body frame): zb is the tool axis (the rotary axis of the
/// calibration table, about which the tool turns), xb and yb span its cross
/// section. With f = CorrectReading(v) the specific force in g and g = -f the
/// gravity direction (g_z = +1 with the tool pointing straight down):
/// \verbatim
///   inclination  I = atan2(sqrt(g_x^2 + g_y^2), g_z)        in [0, 180] deg
///   toolface     T = atan2(f_y, f_x) = atan2(-g_y, -g_x)     in [0, 360) deg
/// \endverbatim
/// T is the angle about +zb from xb to the high side (the upward direction in
/// the cross section): 0 when xb points to the high side; undefined (NaN) for
/// a vertical tool.
///
/// Uncertainty, first order: v = TriadOutput(p, f) holds exactly for the
/// corrected f, so by the implicit function theorem
/// \verbatim
///   df = A^-1 dv - A^-1 B dp,   A = dv/df, B = dv/dp (automatic differentiation)
///   C_f = A^-1 (Sigma_v + B C_p B^T) A^-T
/// \endverbatim
/// and sigma(I), sigma(T) follow through the gradients of the formulas above.
#ifndef ABICAL_APPLY_H_
#define ABICAL_APPLY_H_

#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "abical/ingest.h"
#include "abical/result.h"
#include "abical/status.h"

namespace abical {

/// One reading corrected by a calibration: specific force, inclination and
/// toolface, each with its 1 sigma (first order, from the reading's noise and
/// the calibration's covariance).
struct AppliedReading {
  Eigen::Vector3d f_g = Eigen::Vector3d::Zero();                ///< corrected specific force, g
  Eigen::Matrix3d f_cov = Eigen::Matrix3d::Zero();              ///< its covariance, g^2
  Eigen::Vector3d f_sigma = Eigen::Vector3d::Zero();            ///< sqrt(diag f_cov)
  Eigen::Matrix3d f_cov_calibration = Eigen::Matrix3d::Zero();  ///< the calibration's share
  /// Inclination I, deg, in [0, 180] ...
  double inclination_deg = 0.0, inclination_sigma_deg = 0.0;  ///< ... and its 1 sigma, deg
  /// Toolface T, deg, in [0, 360); NaN when vertical ...
  double toolface_deg = 0.0,
         toolface_sigma_deg = 0.0;  ///< ... and its 1 sigma, deg (NaN when vertical)
};

/// Corrects reading `v` with calibration `r`: `v` in output units; `v_cov` the reading's noise
/// covariance (output units^2).
AppliedReading ApplyCalibration(const CalibrationResult& r, const Eigen::Vector3d& v,
                                const Eigen::Matrix3d& v_cov);

/// Inclination (deg, in [0, 180]) of a specific force f (g), by the formula above.
double InclinationDeg(const Eigen::Vector3d& f_g);
/// Toolface (deg, in [0, 360)) of a specific force f (g), by the formula
/// above; NaN for a vertical tool (f_x = f_y = 0).
double ToolfaceDeg(const Eigen::Vector3d& f_g);

/// How ApplyCalibrationCsv reads its input.
struct ApplyOptions {
  /// Per-axis noise of one input row, output units; a negative entry means
  /// "the calibration's per-sample sigma" (fit.noise_sigma of the result).
  /// Default -1 on every axis (the calibration's).
  Eigen::Vector3d row_sigma = Eigen::Vector3d::Constant(-1.0);
  /// The user's names for the input's columns (--columns; ingest.h's
  /// CsvColumns). Default: the standard names.
  CsvColumns columns;
};

/// Reads a CSV with columns vx, vy, vz (required) and position, tilt_deg,
/// rotary_deg (optional, copied through), and returns the output CSV text:
/// \verbatim
///   [position,][tilt_deg,][rotary_deg,]fx_g,fy_g,fz_g,fx_sigma_g,fy_sigma_g,fz_sigma_g,
///   inclination_deg,inclination_sigma_deg,toolface_deg,toolface_sigma_deg
///   [,time_s][,temp_c][,every other input column as written, in input order]
/// \endverbatim
/// (an other column named like an output column is carried as input_NAME).
Expected<std::string> ApplyCalibrationCsv(const CalibrationResult& r, const std::string& csv_path,
                                          const ApplyOptions& options);

/// The per-axis noise of one row that apply uses: options.row_sigma, its
/// negative entries replaced by the result's fit.noise_sigma; refused when an
/// entry is not finite (NaN, inf). ApplyCalibrationCsv and the Python module
/// both resolve it here.
Expected<Eigen::Vector3d> ResolveRowSigma(const CalibrationResult& r,
                                          const Eigen::Vector3d& row_sigma);
/// The same text streamed: each row is written to `sink` (in pieces of about
/// 1 MiB) as it is read, so memory does not grow with the file. On an error
/// part of the text may already have gone to `sink`.
Status ApplyCalibrationCsvTo(const CalibrationResult& r, const std::string& csv_path,
                             const ApplyOptions& options,
                             const std::function<void(std::string_view)>& sink);

}  // namespace abical

#endif  // ABICAL_APPLY_H_
