/// \file
/// A calibration result: what every estimator returns. Its YAML file (the
/// contract every later part reads: calibrate writes it; report, compare,
/// apply and montecarlo read it) and its readers and writers are below, with
/// the JSON form and the exports to other tools.
#ifndef ABICAL_RESULT_H_
#define ABICAL_RESULT_H_

#include <Eigen/Core>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "abical/model.h"
#include "abical/options.h"
#include "abical/status.h"

namespace abical {

/// What the nonlinear solver (Ceres) did in a fit.
struct SolverInfo {
  bool used = false;        ///< false for the linear fit
  std::string termination;  ///< Ceres' termination type
  std::string message;      ///< Ceres' message
  int iterations = 0;       ///< the solver's iterations
  double initial_cost =
      0.0;                  ///< the cost (half the sum of squared whitened residuals) at the start
  double final_cost = 0.0;  ///< the cost at the solution
};

/// The fit's statistics and what its noise model was.
struct FitInfo {
  int positions = 0;                                      ///< positions (still intervals) fitted
  long samples = 0;                                       ///< samples over all positions
  int dof = 0;                                            ///< 3 x positions - estimated parameters
  Eigen::Vector3d rms = Eigen::Vector3d::Zero();          ///< residual RMS per axis, output units
  Eigen::Vector3d noise_sigma = Eigen::Vector3d::Zero();  ///< per-sample sigma per axis used
  double chi2 = 0.0;                                      ///< sum of squared whitened residuals
  double p_value = 1.0;                                   ///< P(chi2_dof > chi2)
  std::string sigma_source;  ///< "scatter" (from the samples), "given" (sx, sy, sz of each mean) or
                             ///< "residuals"
  /// With a noise model (sigma_source noise_model): "full" when the
  /// covariance carries the model's correlation of the position means across
  /// positions (flicker, random walk; docs/estimators.md), "diagonal" when the
  /// estimator treats them as independent; empty (not written) otherwise.
  std::string noise_correlation;
  /// noise.misfit (docs/formats.md, fit.misfit): what was done about chi2.
  std::string misfit = "none";  ///< estimate | scale | none | auto (angle_sigma_arcsec: auto)
  bool misfit_applied = false;  ///< estimate/auto: the component is in the noise model
  /// The estimated component (REML), a sigma added in variance to the given
  /// noise: "angle_sigma_arcsec" (an angle-setting error per position, the
  /// turntable fits) or "norm_sigma_g" (an error of each interval's |f|, g,
  /// the gravity-norm fit); its value and its 1 sigma.
  std::string misfit_component;
  double misfit_value = 0.0;        ///< the component's value (arcsec or g)
  double misfit_value_sigma = 0.0;  ///< its 1 sigma
  double misfit_scale = 1.0;        ///< scale: the covariance was multiplied by chi2 / dof
  double chi2_given = 0.0;          ///< chi2 with the noise model as given, before the misfit step
  Eigen::Vector3d correlation_ratio = Eigen::Vector3d::Zero();  ///< noise.h; 0: unknown
};

/// The fit's residual at one position.
struct PositionResidual {
  std::string label;  ///< the position's label
  /// The commanded tilt, deg ...
  double tilt_deg = 0.0,
         rotary_deg = 0.0;  ///< ... and rotary angle, deg; 0 (not written) for gravity_norm
  /// gravity_norm only (no commanded angles): the fitted direction of the
  /// specific force in the body frame, the fitted calibration applied to the
  /// interval mean, normalised (CorrectReading(mean) / |.|). Written as
  /// `gravity_direction: [x, y, z]` instead of tilt_deg / rotary_deg.
  std::optional<Eigen::Vector3d> gravity_direction;
  long count = 0;                                        ///< samples averaged at the position
  Eigen::Vector3d residual = Eigen::Vector3d::Zero();    ///< observed - model, output units
  Eigen::Vector3d normalized = Eigen::Vector3d::Zero();  ///< per axis, studentised, in sigma
  /// sqrt(r' R^-1 r) with R the residual's own covariance (the observation
  /// covariance less the fit's share): ~ sqrt(chi2 with 3 dof) for a good position.
  double norm = 0.0;
  bool outlier = false;  ///< norm above robust.outlier_threshold
};

/// One input file of a run, as the provenance records it.
struct InputFile {
  std::string role;    ///< config, data, scheme
  std::string path;    ///< as given on the command line
  long long size = 0;  ///< bytes
  std::string sha256;  ///< 64 hex digits
};

/// Where a result came from (docs/formats.md, provenance): written by the
/// command line (calibrate), absent (present = false) in a result made in code.
struct Provenance {
  bool present = false;  ///< the result has a provenance block
  /// The abical version that made the result ...
  std::string abical_version, git_hash;  ///< ... and the git commit it was built from
  std::string run_utc;                   ///< ISO 8601, from SOURCE_DATE_EPOCH when set
  std::string command_line;       ///< as typed (arguments joined by spaces, quoted when needed)
  std::vector<InputFile> inputs;  ///< every input file, hashed
  std::string config_sha256;      ///< of the config file (also among inputs)
  UnitInfo unit;                  ///< the config's unit: section
};

/// One row of the uncertainty budget (GUM; qa.h ComputeBudget): standard
/// uncertainties in file units, combined in quadrature, U = k u.
struct BudgetEntry {
  ParamId id = ParamId::kBiasX;  ///< the parameter
  double type_a = 0.0;           ///< from the fit's covariance
  double table = 0.0;        ///< type B: undeclared-observed turntable errors, through the alias
  double gravity = 0.0;      ///< type B: local gravity (scales)
  double temperature = 0.0;  ///< type B: temperature, through the thermal coefficients
  double combined = 0.0;     ///< u_c
  double expanded = 0.0;     ///< U = k u_c
};

/// The uncertainty budget of a result (qa.h ComputeBudget): the lab's
/// declarations (QaPolicy) and a row per estimated parameter.
struct UncertaintyBudget {
  double coverage_factor = 2.0;                 ///< k of U = k u_c (qa.coverage_factor)
  double table_angle_uncertainty_arcsec = 0.0;  ///< what the lab declared (inputs of the B parts)
  double table_step_uncertainty_ppm = 0.0;      ///< declared: qa.table_step_uncertainty_ppm
  double gravity_uncertainty_ppm = 0.0;         ///< declared: qa.gravity_uncertainty_ppm
  double temperature_uncertainty_c = 0.0;       ///< declared: qa.temperature_uncertainty_c
  std::vector<ParamId> table_errors;  ///< the unobserved turntable errors that carry `table`
  std::vector<BudgetEntry> entries;   ///< one per estimated parameter; empty: no budget
};

/// A calibration and everything a fit knows about it: what is written to
/// the result file (ResultToYaml) and read back (ParseResultYaml).
struct CalibrationResult {
  std::string model = "linear";    ///< linear | full | thermal | gravity_norm
  Calibration calibration;         ///< all parameters (estimated and held)
  std::vector<ParamId> estimated;  ///< ids of the estimated parameters, canonical order
  std::vector<ParamId> held;       ///< ids of parameters held fixed that the user asked about
  Eigen::MatrixXd cov_estimated;   ///< over `estimated`
  Eigen::MatrixXd cov_predicted;   ///< over `estimated`, from the information matrix
  double sigma_rel_diff = 0.0;     ///< max over parameters of |sigma_est / sigma_pred - 1|
  /// The linear part of the model, v = K f + bias (output units per g;
  /// docs/model.md). Default identity.
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d K_inv = Eigen::Matrix3d::Identity();  ///< K^-1, g per output unit
  FitInfo fit;                                          ///< the fit's statistics
  SolverInfo solver;                                    ///< the solver's run (used = false: linear)
  std::vector<PositionResidual> residuals;              ///< one per position, in input order
  std::vector<std::string> warnings;                    ///< for people: what to look at
  /// Held because the positions cannot observe them (model.hold_unobservable),
  /// not at a value the config gave: the QA verdict fails on them.
  std::vector<ParamId> held_unobservable;
  std::string output_unit = "g";   ///< the config's sensor.output_unit
  double nominal_scale = 1.0;      ///< the config's sensor.nominal_scale, output units per g
  std::string gravity_unit = "g";  ///< the config's gravity.unit (scales per that g)
  Provenance provenance;           ///< where it came from (present = false: made in code)
  UncertaintyBudget budget;        ///< the GUM budget (empty entries: none)
  /// model thermal: the coefficients p_tk and the joint covariance; empty
  /// otherwise. `calibration` then holds the parameters at thermal.t_ref_c.
  ThermalCalibration thermal;
  /// model.drift bias: the reference time of bias_x_dt, bias_y_dt, bias_z_dt
  /// (the mean of the positions' mean times, in the time_s column's seconds):
  /// the bias at time t is bias + bias_dt (t - drift_t_ref_s). NaN otherwise.
  double drift_t_ref_s = NAN;

  /// 1 sigma of a parameter (0 when held or absent).
  double Sigma(ParamId id) const;
  /// Index of `id` in `estimated`, or -1.
  int IndexOf(ParamId id) const;
};

}  // namespace abical

// =============================================================================
/// \file
/// \details The result file: CalibrationResult to and from YAML, and the
/// checks a reader applies before anything is judged from it. Used by the CLI,
/// report, compare, apply and montecarlo; no estimator includes it.
// =============================================================================
namespace abical {

/// Fail closed: every number a consumer (report, compare, apply) relies on is
/// checked, so that none of them can judge from a result it cannot trust.
/// Refuses (kInvalidInput, "SOURCE: KEY: problem") a nominal_scale that is not
/// finite and non-zero, chi2 < 0 or not finite, a p-value outside [0, 1], a
/// covariance (estimated, and predicted when present) that is not of the
/// estimated parameters' size, not finite, not symmetric or not positive
/// semi-definite, and an estimated parameter whose variance is not > 0.
Status ValidateResult(const CalibrationResult& r, const std::string& source);

/// The result file's YAML text (docs/formats.md), read back by ParseResultYaml.
std::string ResultToYaml(const CalibrationResult& r);
/// Parses a result file's YAML `text`, then ValidateResult; errors name
/// `source` and the key or line.
Expected<CalibrationResult> ParseResultYaml(const std::string& text, const std::string& source);
/// Reads the result file at `path` (ParseResultYaml); kIoError when it cannot
/// be read.
Expected<CalibrationResult> LoadResultFile(const std::string& path);

/// The provenance of a run: this abical's version and git hash, the
/// UTC time (SOURCE_DATE_EPOCH when set, so that two runs can be byte-identical),
/// `command_line`, each input (role, path) with its size and SHA-256, and the
/// unit: section. `config_path` (one of the inputs, or "") gives config_sha256.
Expected<Provenance> RecordProvenance(
    const std::string& command_line, const std::vector<std::pair<std::string, std::string>>& inputs,
    const std::string& config_path, const UnitInfo& unit);
/// The file's size and SHA-256 (streamed; kIoError when it cannot be read).
Expected<InputFile> HashFile(const std::string& path);
/// argv joined by spaces, each argument quoted ('...') when it holds anything
/// but [A-Za-z0-9_./=:,+-].
std::string JoinCommandLine(const std::vector<std::string>& argv);

}  // namespace abical

// =============================================================================
/// \file
/// \details Every abical file (result, design, Monte Carlo, split check) as JSON with
/// the same content as its YAML. The YAML writer is the one definition of a
/// file's keys; the JSON is derived from it, so that a key added to a YAML
/// writer is in the JSON too, with the same value.
// =============================================================================
namespace abical {

/// The YAML document `yaml_text` (as abical's writers produce it) as JSON,
/// indented by 2. Maps stay objects in the order of the file, sequences
/// arrays; a plain scalar that reads as a number is a number (the same double:
/// JSON holds it to the last digit), true/false are booleans, ~ and null are
/// null, .inf/.nan are null (JSON has neither), anything else (and every
/// quoted scalar) a string. "SOURCE:LINE:COLUMN: not valid YAML: ..." on a
/// document that does not parse.
Expected<std::string> YamlToJson(const std::string& yaml_text, const std::string& source);

}  // namespace abical

// =============================================================================
/// \file
/// \details A calibration in the formats the peers read, so that a user can move it into
/// the tool they already use. Both carry the linear part only (v = K f + bias):
/// a result with a nonlinearity k2 or thermal coefficients is refused.
///
/// imu_tk (CalibratedTriad::save, text): the misalignment T, the scale K and
/// the bias b, read back as a = T K (raw - b). For accelerometers T is unit
/// upper triangular. abical's K^-1 is not (docs/estimators.md, "imu_tk
/// interoperation"), so the export takes the QR factorisation
/// \verbatim
///   accel_per_g K^-1 = Q R,   R upper triangular with a positive diagonal,
/// \endverbatim
/// and writes K_imu = diag(R), T = R K_imu^-1: imu_tk's a is then abical's
/// specific force (times accel_per_g) expressed in imu_tk's gauge, the frame
/// whose z is the z input axis and whose y lies in the y-z plane (Q^T a_abical).
/// Norms, the angles between input axes, scales and biases are preserved.
///
/// imucal (CalibrationInfo.to_json, format 2.0.0, cal_type Ferraris): acc =
/// R_a^-1 K_a^-1 (raw - b_a), K_a diagonal, R_a with unit rows (the input
/// axes). From K: K_a = diag(|row i of K|) / accel_per_g, R_a = the rows of K
/// normalised; the frame is abical's body frame. The gyroscope entries, which
/// abical does not calibrate, are identity and zero, as the comment says.
// =============================================================================
namespace abical {

/// The imu_tk calibration text of `r` (see above). accel_per_g: the unit the
/// peer's output is in, per g (9.80665 for m/s^2, 1 for g).
Expected<std::string> ToImuTkCalib(const CalibrationResult& r, double accel_per_g);
/// The imucal JSON of `r` (see above); `accel_unit` names the unit of
/// accel_per_g in the file (e.g. "m/s^2").
Expected<std::string> ToImucalJson(const CalibrationResult& r, double accel_per_g,
                                   const std::string& accel_unit);

}  // namespace abical

#endif  // ABICAL_RESULT_H_
