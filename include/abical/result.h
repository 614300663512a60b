// A calibration result: what every estimator returns. Its YAML file (the
// contract every later part reads: calibrate writes it; report, compare,
// apply and montecarlo read it) is result_io.h.
#ifndef ABICAL_RESULT_H_
#define ABICAL_RESULT_H_

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "abical/model.h"
#include "abical/options.h"
#include "abical/status.h"
#include "abical/thermal_model.h"

namespace abical {

struct SolverInfo {
  bool used = false;        // false for the linear fit
  std::string termination;  // Ceres' termination type
  std::string message;      // Ceres' message
  int iterations = 0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
};

struct FitInfo {
  int positions = 0;
  long samples = 0;
  int dof = 0;                                            // 3 x positions - estimated parameters
  Eigen::Vector3d rms = Eigen::Vector3d::Zero();          // residual RMS per axis, output units
  Eigen::Vector3d noise_sigma = Eigen::Vector3d::Zero();  // per-sample sigma per axis used
  double chi2 = 0.0;                                      // sum of squared whitened residuals
  double p_value = 1.0;                                   // P(chi2_dof > chi2)
  std::string sigma_source;  // "scatter" (from the samples), "given" (sx, sy, sz of each mean) or
                             // "residuals"
  // With a noise model (sigma_source noise_model): "full" when the
  // covariance carries the model's correlation of the position means across
  // positions (flicker, random walk; docs/estimators.md), "diagonal" when the
  // estimator treats them as independent; empty (not written) otherwise.
  std::string noise_correlation;
  // noise.misfit (docs/formats.md, fit.misfit): what was done about chi2.
  std::string misfit = "none";  // estimate | scale | none | auto (angle_sigma_arcsec: auto)
  bool misfit_applied = false;  // estimate/auto: the component is in the noise model
  // The estimated component (REML), a sigma added in variance to the given
  // noise: "angle_sigma_arcsec" (an angle-setting error per position, the
  // turntable fits) or "norm_sigma_g" (an error of each interval's |f|, g,
  // the gravity-norm fit); its value and its 1 sigma.
  std::string misfit_component;
  double misfit_value = 0.0;
  double misfit_value_sigma = 0.0;
  double misfit_scale = 1.0;  // scale: the covariance was multiplied by chi2 / dof
  double chi2_given = 0.0;    // chi2 with the noise model as given, before the misfit step
  Eigen::Vector3d correlation_ratio = Eigen::Vector3d::Zero();  // noise.h; 0: unknown
};

struct PositionResidual {
  std::string label;
  double tilt_deg = 0.0, rotary_deg = 0.0;  // commanded; 0 (not written) for gravity_norm
  // gravity_norm only (no commanded angles): the fitted direction of the
  // specific force in the body frame, the fitted calibration applied to the
  // interval mean, normalised (CorrectReading(mean) / |.|). Written as
  // `gravity_direction: [x, y, z]` instead of tilt_deg / rotary_deg.
  std::optional<Eigen::Vector3d> gravity_direction;
  long count = 0;
  Eigen::Vector3d residual = Eigen::Vector3d::Zero();    // observed - model, output units
  Eigen::Vector3d normalized = Eigen::Vector3d::Zero();  // per axis, studentised, in sigma
  // sqrt(r' R^-1 r) with R the residual's own covariance (the observation
  // covariance less the fit's share): ~ sqrt(chi2 with 3 dof) for a good position.
  double norm = 0.0;
  bool outlier = false;
};

// Where a result came from (docs/formats.md, provenance): written by the
// command line (calibrate), absent (present = false) in a result made in code.
struct InputFile {
  std::string role;  // config, data, scheme
  std::string path;
  long long size = 0;  // bytes
  std::string sha256;  // 64 hex digits
};

struct Provenance {
  bool present = false;
  std::string abical_version, git_hash;
  std::string run_utc;       // ISO 8601, from SOURCE_DATE_EPOCH when set
  std::string command_line;  // as typed (arguments joined by spaces, quoted when needed)
  std::vector<InputFile> inputs;
  std::string config_sha256;  // of the config file (also among inputs)
  UnitInfo unit;              // the config's unit: section
};

// One row of the uncertainty budget (GUM; qa.h ComputeBudget): standard
// uncertainties in file units, combined in quadrature, U = k u.
struct BudgetEntry {
  ParamId id = ParamId::kBiasX;
  double type_a = 0.0;       // from the fit's covariance
  double table = 0.0;        // type B: undeclared-observed turntable errors, through the alias
  double gravity = 0.0;      // type B: local gravity (scales)
  double temperature = 0.0;  // type B: temperature, through the thermal coefficients
  double combined = 0.0;     // u_c
  double expanded = 0.0;     // U = k u_c
};

struct UncertaintyBudget {
  double coverage_factor = 2.0;
  double table_angle_uncertainty_arcsec = 0.0;  // what the lab declared (inputs of the B parts)
  double table_step_uncertainty_ppm = 0.0;
  double gravity_uncertainty_ppm = 0.0;
  double temperature_uncertainty_c = 0.0;
  std::vector<ParamId> table_errors;  // the unobserved turntable errors that carry `table`
  std::vector<BudgetEntry> entries;   // one per estimated parameter; empty: no budget
};

struct CalibrationResult {
  std::string model = "linear";    // linear | full | thermal | gravity_norm
  Calibration calibration;         // all parameters (estimated and held)
  std::vector<ParamId> estimated;  // ids of the estimated parameters, canonical order
  std::vector<ParamId> held;       // ids of parameters held fixed that the user asked about
  Eigen::MatrixXd cov_estimated;   // over `estimated`
  Eigen::MatrixXd cov_predicted;   // over `estimated`, from the information matrix
  double sigma_rel_diff = 0.0;     // max over parameters of |sigma_est / sigma_pred - 1|
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d K_inv = Eigen::Matrix3d::Identity();
  FitInfo fit;
  SolverInfo solver;
  std::vector<PositionResidual> residuals;
  std::vector<std::string> warnings;
  // Held because the positions cannot observe them (model.hold_unobservable),
  // not at a value the config gave: the QA verdict fails on them.
  std::vector<ParamId> held_unobservable;
  std::string output_unit = "g";
  double nominal_scale = 1.0;
  std::string gravity_unit = "g";  // the config's gravity.unit (scales per that g)
  Provenance provenance;
  UncertaintyBudget budget;
  // model thermal: the coefficients p_tk and the joint covariance; empty
  // otherwise. `calibration` then holds the parameters at thermal.t_ref_c.
  ThermalCalibration thermal;
  // model.drift bias: the reference time of bias_x_dt, bias_y_dt, bias_z_dt
  // (the mean of the positions' mean times, in the time_s column's seconds):
  // the bias at time t is bias + bias_dt (t - drift_t_ref_s). NaN otherwise.
  double drift_t_ref_s = NAN;

  // 1 sigma of a parameter (0 when held or absent).
  double Sigma(ParamId id) const;
  // Index of `id` in `estimated`, or -1.
  int IndexOf(ParamId id) const;
};

}  // namespace abical

#endif  // ABICAL_RESULT_H_
