// A calibration result, and its YAML file (the contract every later part
// reads: calibrate writes it; report, compare, apply and montecarlo read it).
#ifndef ABICAL_RESULT_H_
#define ABICAL_RESULT_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "abical/model.h"
#include "abical/status.h"
#include "abical/thermal_model.h"

namespace abical {

struct SolverInfo {
  bool used = false;           // false for the linear fit
  std::string termination;     // Ceres' termination type
  std::string message;         // Ceres' message
  int iterations = 0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
};

struct FitInfo {
  int positions = 0;
  long samples = 0;
  int dof = 0;                   // 3 x positions - estimated parameters
  Eigen::Vector3d rms = Eigen::Vector3d::Zero();          // residual RMS per axis, output units
  Eigen::Vector3d noise_sigma = Eigen::Vector3d::Zero();  // per-sample sigma per axis used
  double chi2 = 0.0;             // sum of squared whitened residuals
  double p_value = 1.0;          // P(chi2_dof > chi2)
  std::string sigma_source;      // "scatter" (from the samples) or "residuals"
  // noise.misfit (docs/formats.md, fit.misfit): what was done about chi2.
  std::string misfit = "none";   // estimate | scale | none | auto (angle_sigma_arcsec: auto)
  bool misfit_applied = false;   // estimate/auto: the component is in the noise model
  // The estimated component (REML), a sigma added in variance to the given
  // noise: "angle_sigma_arcsec" (an angle-setting error per position, the
  // turntable fits) or "norm_sigma_g" (an error of each interval's |f|, g,
  // the gravity-norm fit); its value and its 1 sigma.
  std::string misfit_component;
  double misfit_value = 0.0;
  double misfit_value_sigma = 0.0;
  double misfit_scale = 1.0;     // scale: the covariance was multiplied by chi2 / dof
  double chi2_given = 0.0;       // chi2 with the noise model as given, before the misfit step
  Eigen::Vector3d correlation_ratio = Eigen::Vector3d::Zero();  // noise.h; 0: unknown
};

struct PositionResidual {
  std::string label;
  double tilt_deg = 0.0, rotary_deg = 0.0;
  long count = 0;
  Eigen::Vector3d residual = Eigen::Vector3d::Zero();    // observed - model, output units
  Eigen::Vector3d normalized = Eigen::Vector3d::Zero();  // per axis, studentised, in sigma
  // sqrt(r' R^-1 r) with R the residual's own covariance (the observation
  // covariance less the fit's share): ~ sqrt(chi2 with 3 dof) for a good position.
  double norm = 0.0;
  bool outlier = false;
};

struct CalibrationResult {
  std::string model = "linear";      // linear | full | thermal | gravity_norm
  Calibration calibration;           // all parameters (estimated and held)
  std::vector<int> estimated;        // ids of the estimated parameters, canonical order
  std::vector<int> held;             // ids of parameters held fixed that the user asked about
  Eigen::MatrixXd cov_estimated;     // over `estimated`
  Eigen::MatrixXd cov_predicted;     // over `estimated`, from the information matrix
  double sigma_rel_diff = 0.0;       // max over parameters of |sigma_est / sigma_pred - 1|
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d K_inv = Eigen::Matrix3d::Identity();
  FitInfo fit;
  SolverInfo solver;
  std::vector<PositionResidual> residuals;
  std::vector<std::string> warnings;
  std::string output_unit = "g";
  double nominal_scale = 1.0;
  // model thermal: the coefficients p_tk and the joint covariance; empty
  // otherwise. `calibration` then holds the parameters at thermal.t_ref_c.
  ThermalCalibration thermal;

  // 1 sigma of a parameter (0 when held or absent).
  double Sigma(int id) const;
  // Index of `id` in `estimated`, or -1.
  int IndexOf(int id) const;
};

// The diagnostics every estimator ends with, written once: raises
// sigma_rel_diff to at least its value from cov_estimated / cov_predicted, and warns when chi2's
// p-value is below 0.001 (only where sigma came from the scatter), when the
// reported and predicted sigmas differ by more than 5%, and for each outlier.
// `item` names what a residual belongs to ("position", "still interval");
// `chi2_hint` says what may be wrong when chi2 is too large.
void FinishFitDiagnostics(const std::string& item, const std::string& chi2_hint,
                          CalibrationResult* r);

// Fail closed: every number a consumer (report, compare, apply) relies on is
// checked, so that none of them can judge from a result it cannot trust.
// Refuses (kInvalidInput, "SOURCE: KEY: problem") a nominal_scale that is not
// finite and non-zero, chi2 < 0 or not finite, a p-value outside [0, 1], a
// covariance (estimated, and predicted when present) that is not of the
// estimated parameters' size, not finite, not symmetric or not positive
// semi-definite, and an estimated parameter whose variance is not > 0.
Status ValidateResult(const CalibrationResult& r, const std::string& source);

std::string ResultToYaml(const CalibrationResult& r);
Expected<CalibrationResult> ParseResultYaml(const std::string& text, const std::string& source);
Expected<CalibrationResult> LoadResultFile(const std::string& path);

}  // namespace abical

#endif  // ABICAL_RESULT_H_
