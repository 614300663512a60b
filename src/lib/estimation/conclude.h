// The one tail of every Ceres estimator (the full, thermal and gravity-norm fits): from the
// solved problem and its layout to the result: the covariances (information, Ceres', the robust
// sandwich or the correlated-noise sandwich, the misfit scaling), the result's solution fields,
// the studentised residuals, the fit statistics, the warnings and the final diagnostics.
#ifndef ABICAL_SRC_LIB_ESTIMATION_CONCLUDE_H_
#define ABICAL_SRC_LIB_ESTIMATION_CONCLUDE_H_

#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "abical/ingest.h"
#include "abical/model.h"
#include "abical/result.h"
#include "abical/status.h"
#include "estimation/misfit.h"
#include "estimation/problem.h"

namespace abical::estimation {

// What an estimator hands the core once its problem is solved (and its misfit resolved:
// out->fit.misfit_scale set). Pointers must outlive Conclude.
struct Tail {
  // The solution: the solved problem, and at its solution the whitened Jacobian over the
  // layout's free columns (`rows_per_observation` rows per observation) and |e_k|^2.
  const Problem* problem = nullptr;
  std::string source;
  Eigen::MatrixXd jw;
  int rows_per_observation = 3;
  Eigen::VectorXd whitened_sq;
  // Ceres' covariance computed (and its refusal reported) before the information matrix.
  bool covariance_first = false;
  // Called once before the information matrix (after Ceres' covariance when
  // covariance_first): may fill jw, whitened_sq and the residuals at the solution.
  std::function<void(Tail*)> evaluate;
  // false: Ceres' covariance (misfit-scaled) and chi2 only: no predicted covariance, no
  // studentised residuals, no warnings (FullFitOptions::diagnostics).
  bool diagnostics = true;
  // The whitened covariance of the observations across one another (a noise model's
  // correlation, W Sigma W', one row per row of jw), or empty: independent. With a robust
  // loss it is not used (warned), nor evaluated.
  std::function<Eigen::MatrixXd()> correlated;

  // The layout's mapping into the result: the first `result_columns` columns (all: -1) are
  // `estimated`, at `calibration`; the others (the thermal coefficients) stay in the joint
  // covariances Conclude returns.
  std::string model;
  const Calibration* calibration = nullptr;
  std::vector<ParamId> estimated;
  int result_columns = -1;

  // The residuals. Turntable positions (3 values each): `positions`, `resid` (observed -
  // model), their covariances and square-root informations; or `residuals(tail, info, out, &ss)`,
  // which appends the estimator's own to out->residuals and returns chi2.
  const std::vector<PositionData>* positions = nullptr;
  std::vector<Eigen::Vector3d> resid;
  const std::vector<Eigen::Matrix3d>* cov = nullptr;
  std::vector<Eigen::Matrix3d> w;
  double outlier_threshold = 4.0;
  std::function<double(const Tail&, const Information&, CalibrationResult*, Eigen::Vector3d*)>
      residuals;

  // The statistics (SetFitStatistics).
  long samples = 0;
  int dof = 0;
  const char* sigma_source = "scatter";
  Eigen::Vector3d noise_sigma = Eigen::Vector3d::Zero();

  // The warnings, in this order: `before`, the noise model's (when `noise_warnings`; its
  // correlation ratio into the fit too), the misfit's, `after`; then FinishFitDiagnostics with
  // `item` and `chi2_hint` unless `finish` is false (the estimator calls it later).
  std::vector<std::string> before;
  const std::vector<std::string>* noise_warnings = nullptr;
  Eigen::Vector3d correlation_ratio = Eigen::Vector3d::Zero();
  const MisfitKind* misfit = nullptr;
  std::vector<std::string> after;
  std::string item = "position";
  std::string chi2_hint = "the model or the noise model does not fit the data";
  bool finish = true;
};

// The covariances over every free column (misfit-scaled); `predicted` empty without
// diagnostics.
struct JointCovariance {
  Eigen::MatrixXd estimated, predicted;
};

// The tail: fills `out` (model, calibration, estimated, K, K_inv, solver, cov_estimated,
// cov_predicted, residuals, fit statistics, warnings) and returns the joint covariances.
// The robust sandwich (SandwichCovariance) replaces Ceres' covariance exactly when the loss is
// robust (IsRobust); a correlated noise model's sandwich (CorrelatedSandwich) replaces both
// covariances without one. Errors: kUnobservable from the covariances.
Expected<JointCovariance> Conclude(Tail t, CalibrationResult* out);

}  // namespace abical::estimation

#endif  // ABICAL_SRC_LIB_ESTIMATION_CONCLUDE_H_
