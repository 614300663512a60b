// The one estimator tail (conclude.h): covariances, result, residuals, statistics, warnings.
#include "estimation/conclude.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "estimation/diagnostics.h"

namespace abical::estimation {
namespace {

// Ceres' covariance and the information at the solution, in the estimator's order.
Status CovarianceAndInformation(Tail& t, Eigen::MatrixXd* estimated, Information* info) {
  auto information = [&]() -> Status {
    if (t.evaluate) t.evaluate(&t);
    auto i =
        InformationAt(t.jw, t.rows_per_observation, t.whitened_sq, t.problem->options(), t.source);
    if (!i.ok()) return i.status();
    *info = std::move(*i);
    return Status::Ok();
  };
  if (!t.covariance_first) {
    if (Status s = information(); !s.ok()) return s;
  }
  auto c = t.problem->Covariance();
  if (!c.ok()) return c.status();
  *estimated = std::move(*c);
  if (t.covariance_first) return information();
  return Status::Ok();
}

// The covariances with every statistical decision: the robust sandwich for a robust loss, the
// correlated noise's sandwich without one, the misfit's chi2 / dof.
Status Covariances(Tail& t, Information* info, JointCovariance* joint, CalibrationResult* out) {
  if (Status s = CovarianceAndInformation(t, &joint->estimated, info); !s.ok()) return s;
  joint->predicted = info->predicted;
  const SolveOptions& loss = t.problem->options();
  const bool robust = IsRobust(loss.loss);
  if (robust) {
    // The M-estimator's sandwich (problem.h) instead of Ceres' loss-corrected Hessian alone.
    auto sandwich = SandwichCovariance(t.jw, t.rows_per_observation, t.whitened_sq, loss, t.source);
    if (!sandwich.ok()) return sandwich.status();
    joint->estimated = *sandwich;
  }
  if (t.correlated) {
    // A robust loss keeps its own sandwich, the observations taken as independent.
    if (robust) {
      out->fit.noise_correlation = "diagonal";
      out->warnings.push_back(t.source + ": with robust.loss " + loss.loss +
                              " the sigma treat the position means as independent: the noise "
                              "model's correlation across positions is not in them");
    } else {
      auto c = CorrelatedSandwich(t.jw, t.correlated(), t.source);
      if (!c.ok()) return c.status();
      joint->estimated = *c;
      joint->predicted = *c;
      out->fit.noise_correlation = "full";
    }
  }
  if (out->fit.misfit_scale != 1.0) {
    joint->estimated *= out->fit.misfit_scale;
    joint->predicted *= out->fit.misfit_scale;
  }
  return Status::Ok();
}

// The result's solution fields: model, calibration, estimated ids, K and K^-1, solver.
void FillSolution(const Tail& t, CalibrationResult* out) {
  out->model = t.model;
  out->calibration = *t.calibration;
  out->estimated = t.estimated;
  out->K = KFromCalibration(*t.calibration);
  out->K_inv = out->K.inverse();
  out->solver = t.problem->Info();
}

// The result's solution fields and its covariances over the layout's result columns.
void FillResult(const Tail& t, const JointCovariance& joint, CalibrationResult* out) {
  FillSolution(t, out);
  if (t.result_columns < 0) {
    out->cov_estimated = joint.estimated;
    out->cov_predicted = joint.predicted;
    return;
  }
  const int p0 = t.result_columns;
  out->cov_estimated = joint.estimated.topLeftCorner(p0, p0);
  out->cov_predicted = joint.predicted.topLeftCorner(p0, p0);
  // Reported against predicted over every column, the joint ones too.
  for (int a = 0; a < joint.estimated.rows(); ++a) {
    const double se = std::sqrt(joint.estimated(a, a)), sp = std::sqrt(joint.predicted(a, a));
    if (sp > 0.0) out->sigma_rel_diff = std::max(out->sigma_rel_diff, std::abs(se / sp - 1.0));
  }
}

// Without diagnostics: Ceres' covariance, misfit-scaled, and chi2.
Expected<JointCovariance> EstimatesOnly(const Tail& t, CalibrationResult* out) {
  auto estimated = t.problem->Covariance();
  if (!estimated.ok()) return estimated.status();
  JointCovariance joint;
  joint.estimated = *estimated * out->fit.misfit_scale;
  FillSolution(t, out);
  out->cov_estimated = joint.estimated;
  Eigen::Vector3d ss = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& r : t.resid) ss += r.cwiseProduct(r);
  SetFitStatistics(static_cast<int>(t.whitened_sq.size()), t.samples, t.dof, ss,
                   t.whitened_sq.sum(), t.sigma_source, t.noise_sigma, &out->fit);
  return joint;
}

}  // namespace

Expected<JointCovariance> Conclude(Tail t, CalibrationResult* out) {
  if (!t.diagnostics) return EstimatesOnly(t, out);
  Information info;
  JointCovariance joint;
  if (Status s = Covariances(t, &info, &joint, out); !s.ok()) return s;
  FillResult(t, joint, out);

  // Residuals, studentised by their own covariance.
  Eigen::Vector3d ss;
  const double chi2 = t.positions
                          ? StudentisePositions(*t.positions, t.resid, *t.cov, t.w, t.jw, info,
                                                t.outlier_threshold, &out->residuals, &ss)
                          : t.residuals(t, info, out, &ss);
  SetFitStatistics(static_cast<int>(t.whitened_sq.size()), t.samples, t.dof, ss, chi2,
                   t.sigma_source, t.noise_sigma, &out->fit);

  for (const std::string& w : t.before) out->warnings.push_back(w);
  if (t.noise_warnings) {
    for (const std::string& w : *t.noise_warnings) out->warnings.push_back(w);
    out->fit.correlation_ratio = t.correlation_ratio;
  }
  if (t.misfit) {
    if (std::string mw = MisfitWarning(*t.misfit, out->fit); !mw.empty())
      out->warnings.push_back(mw);
  }
  for (const std::string& w : t.after) out->warnings.push_back(w);
  if (t.finish) FinishFitDiagnostics(t.item, t.chi2_hint, out);
  return joint;
}

}  // namespace abical::estimation
