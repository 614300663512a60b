// The full nonlinear calibration (docs/model.md's exact model) with Ceres.
//
// Residual of position k (3 rows), whitened by the observation noise:
//   r_k = L_k^-1 (v_model(theta_k, psi_k; params) - vbar_k),  Sigma_k = L_k L_k^T
// Parameter blocks by meaning: bias(3), scale(3), mis(6), k2(3), table(3);
// what is not estimated is held by Ceres (constant block or SubsetManifold).
// Starts from the linear least-squares solution.
#ifndef ABICAL_ESTIMATION_FIT_H_
#define ABICAL_ESTIMATION_FIT_H_

#include <map>
#include <string>
#include <vector>

#include "abical/ingest.h"
#include "abical/options.h"
#include "abical/result.h"
#include "abical/status.h"
#include "model/observability.h"

namespace abical {

struct Config;  // config.h

struct FullFitOptions {
  NoiseOptions noise;              // floor and angle-setting noise
  std::vector<ParamId> turntable;  // turntable errors to estimate (ids)
  bool nonlinearity = false;       // estimate k2
  bool drift = false;              // estimate bias_x_dt.. (the positions need their times)
  bool hold_unobservable = false;  // hold what cannot be estimated instead of refusing
  std::map<ParamId, double> held;  // values of the parameters not estimated (default 0)
  RobustOptions robust;            // loss and outlier threshold
  int max_iterations = 200;        // Levenberg-Marquardt iterations
  std::string output_unit = "g";
  double nominal_scale = 1.0;
  int num_threads = 1;  // ignored: the solve runs on one thread so that results
                        // are byte-identical whatever the count (see fit.cc)
  // false: the estimates, their covariance (Ceres') and chi2 only, without
  // the predicted covariance and the studentised residuals: what a Monte
  // Carlo trial reads (montecarlo.cc). The estimates and cov_estimated are
  // the same numbers either way. Without a robust loss only (a robust fit
  // needs the whitened Jacobian for its sandwich anyway).
  bool diagnostics = true;
};

// calibrate.h's FitWithConfig with FullFitOptions::diagnostics chosen: false
// (the Monte Carlo's trials) leaves out what only people read, in the full
// fit; the other fits ignore it.
Expected<CalibrationResult> FitWithConfig(const Dataset& data, const Config& config,
                                          bool diagnostics);

// Which of the requested parameters the positions can separate.
struct ObservabilityCheck {
  std::vector<ParamId> free;          // estimable requested parameters, canonical order
  std::vector<ParamId> unobservable;  // requested but not separable
  std::vector<std::string> messages;  // one per unobservable parameter, for people
  RankAnalysis analysis;              // of the Jacobian over `free`
};

// The whitened Jacobian's rank (SVD, kRankRelativeTolerance of
// observability.h) at `at` with its misalignments and turntable errors set
// to zero: what the positions can separate is a property of the design, not
// of the sensor's small imperfections, which would otherwise make exactly
// confounded parameters look separable through a 1e-4 lever. The optional
// parameters are added one by one to the 12, so that each refusal names the
// parameter it is about and the ones it is confounded with.
ObservabilityCheck CheckObservability(const std::vector<Position>& positions,
                                      const std::vector<Eigen::Matrix3d>& noise_cov,
                                      const Calibration& at, const std::vector<ParamId>& requested);

// What every estimator does with the check: refuses (kUnobservable, every
// message) when a parameter cannot be estimated and `hold_unobservable` is off
// or one of the 12 is among them; else holds each at its value in `at`, listed
// under out->held with a warning. Parameters given values in `configured_held`
// that are not estimated are listed as held too (sorted).
Status HoldOrRefuse(const ObservabilityCheck& check, bool hold_unobservable,
                    const std::map<ParamId, double>& configured_held, const Calibration& at,
                    const std::string& source, CalibrationResult* out);

Expected<CalibrationResult> FitFull(const Dataset& data, const FullFitOptions& options);

}  // namespace abical

#endif  // ABICAL_ESTIMATION_FIT_H_
