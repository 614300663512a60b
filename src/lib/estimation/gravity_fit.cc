// The gravity-norm field calibration. The one translation unit that
// instantiates Ceres' automatic differentiation for it.
#include "estimation/gravity_fit.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include <ceres/ceres.h>
#include <Eigen/Dense>

#include "abical/model.h"
#include "estimation/conclude.h"
#include "estimation/misfit.h"
#include "estimation/problem.h"
#include "model/observability.h"
#include "noise/observation_noise.h"
#include "util/io_util.h"
#include "util/stats.h"

namespace abical {
namespace {

// r = (|K^-1 (vbar - bias)| - g) / sigma,  K = diag(scale) U(mis)  (model.h)
struct GravityNormCost {
  GravityNormCost(const Eigen::Vector3d& mean, double gravity_g, double sigma)
      : mean(mean), gravity_g(gravity_g), inv_sigma(1.0 / sigma) {}

  template <typename T>
  bool operator()(const T* bias, const T* scale, const T* mis, T* residual) const {
    const Mat3<T> k = KMatrix(scale, mis);
    Vec3<T> d;
    for (int i = 0; i < 3; ++i) d[i] = T(mean[i]) - bias[i];
    const Vec3<T> f = k.inverse() * d;
    residual[0] = (f.norm() - T(gravity_g)) * T(inv_sigma);
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector3d& mean, double gravity_g, double sigma) {
    return new ceres::AutoDiffCostFunction<GravityNormCost, 1, 3, 3, 6>(
        new GravityNormCost(mean, gravity_g, sigma));
  }

  const Eigen::Vector3d mean;
  const double gravity_g;
  const double inv_sigma;
};

// sigma_k of |f_k|: the interval mean's covariance carried through K^-1
// onto the gravity direction.
std::vector<double> NormSigmas(const Dataset& data, const std::vector<Eigen::Matrix3d>& cov,
                               const Calibration& c) {
  const Eigen::Matrix3d k_inv = KFromCalibration(c).inverse();
  std::vector<double> s;
  for (size_t k = 0; k < data.positions.size(); ++k) {
    const Eigen::Vector3d f = CorrectReading(c, data.positions[k].mean);
    const Eigen::Vector3d n = f.normalized();
    s.push_back(std::sqrt(n.dot(k_inv * cov[k] * k_inv.transpose() * n)));
  }
  return s;
}

// Whitened Jacobian (one row per interval) over GravityNormEstimated().
Eigen::MatrixXd NormJacobian(const Dataset& data, const std::vector<double>& sigma,
                             double gravity_g, const Calibration& c, Eigen::VectorXd* r) {
  const int n = static_cast<int>(data.positions.size());
  Eigen::MatrixXd j(n, 9);
  if (r) r->resize(n);
  const double* params[3] = {c.bias.data(), c.scale.data(), c.mis.data()};
  for (int k = 0; k < n; ++k) {
    std::unique_ptr<ceres::CostFunction> cost(
        GravityNormCost::Create(data.positions[k].mean, gravity_g, sigma[k]));
    double res = 0.0, jb[3], js[3], jm[6];
    double* jac[3] = {jb, js, jm};
    cost->Evaluate(params, &res, jac);
    j.row(k) << jb[0], jb[1], jb[2], js[0], js[1], js[2], jm[2], jm[4], jm[5];
    if (r) (*r)[k] = res;
  }
  return j;
}

// What the gravity-norm fit's misfit component is: an error of each
// interval's |f|, in g, the same for every interval (0.05 g per interval is
// not a noise of |f| but a wrong model or interval).
const estimation::MisfitKind& NormMisfitKind() {
  static const estimation::MisfitKind kind = [] {
    estimation::MisfitKind k;
    k.component = "norm_sigma_g";
    k.beyond = "beyond_0.05_g";
    k.max_value = 0.05 * 0.05;
    k.not_this = "an error of |f| of under 0.05 g per interval";
    k.estimated_as = "an error of each interval's |f| of %.3g +- %.2g g";
    return k;
  }();
  return kind;
}

// noise.misfit for the gravity-norm fit (estimation/misfit.h): the
// component adds to sigma_k in variance, by REML around this fit's solve.
Status NormMisfit(const Dataset& data, const GravityFitOptions& options, double g, int dof,
                  Calibration* cal, std::vector<double>* sigma, estimation::Problem* problem,
                  FitInfo* fit) {
  const std::vector<double> given = *sigma;
  const int n = static_cast<int>(data.positions.size());
  auto solve_at = [&](double v) -> Expected<estimation::VarianceModel> {
    for (int k = 0; k < n; ++k) (*sigma)[k] = std::sqrt(given[k] * given[k] + v);
    if (Status st = problem->Refine(); !st.ok()) return st;
    Eigen::VectorXd r;
    const Eigen::MatrixXd jw = NormJacobian(data, *sigma, g, *cal, &r);
    estimation::VarianceModel m;
    m.jacobian.resize(n, jw.cols());
    for (int k = 0; k < n; ++k) {
      m.base.push_back(Eigen::MatrixXd::Constant(1, 1, given[k] * given[k]));
      m.shape.push_back(Eigen::MatrixXd::Identity(1, 1));
      m.jacobian.row(k) = jw.row(k) * (*sigma)[k];
      m.residual.push_back(Eigen::VectorXd::Constant(1, r[k] * (*sigma)[k]));
    }
    return m;
  };
  const Calibration before = *cal;
  auto restore = [&]() -> Status {
    *cal = before;
    *sigma = given;
    problem->Rebuild();
    return Status::Ok();
  };
  estimation::MisfitInput in;
  in.noise = &options.noise;
  in.robust = estimation::IsRobust(options.robust.loss);
  in.skip = dof <= 0;
  in.dof = dof;
  in.chi2_given = [&] {
    Eigen::VectorXd r0;
    NormJacobian(data, *sigma, g, *cal, &r0);
    return r0.squaredNorm();
  };
  return estimation::ResolveMisfit(NormMisfitKind(), in, solve_at, restore, data.source, fit);
}

}  // namespace

// |f| is sign-blind: K and K Q (Q orthogonal, reflections included) fit
// alike, so the sign of an axis is part of the gauge, and the gauge's
// convention (the ellipsoid's Cholesky factor) has every scale positive. A
// reversed axis, a negative scale on a turntable, is reported positive here:
// said in the gauge warning. The solve moves only locally from the start;
// should it still end with a negative diagonal, move it back (K D, D =
// diag(+-1), the same |f|) and solve there so that the covariance is of
// the convention's parameters.
Status KeepConventionSigns(Calibration* cal, estimation::Problem* problem) {
  const Eigen::Matrix3d k = KFromCalibration(*cal);
  if (!(k.diagonal().array() < 0.0).any()) return Status::Ok();
  Eigen::Vector3d sign;
  for (int i = 0; i < 3; ++i) sign[i] = k(i, i) < 0.0 ? -1.0 : 1.0;
  Calibration moved = *cal;
  if (!CalibrationFromK(k * sign.asDiagonal(), Eigen::Vector3d(cal->bias.data()), &moved)) {
    return Status::Ok();
  }
  *cal = moved;
  return problem->Refine();
}

// Residuals: observed minus the model's output for a specific force of
// magnitude g along the interval's own direction (output units); `norm` is
// the studentised whitened scalar residual r_k (estimation::Studentise:
// |r_k| / sqrt(1 - h_kk) without a robust loss). Returns the per-axis sum of
// squared residuals.
Eigen::Vector3d NormResiduals(const Dataset& data, const Calibration& cal, double g,
                              const ObservationNoise& noise, const Eigen::VectorXd& r,
                              const Eigen::MatrixXd& jw, const estimation::Information& info,
                              double outlier_threshold, std::vector<PositionResidual>* out) {
  const bool from_residuals = noise.from_residuals;
  Eigen::Vector3d ss = Eigen::Vector3d::Zero();
  const Eigen::MatrixXd one = Eigen::MatrixXd::Identity(1, 1);
  for (size_t k = 0; k < data.positions.size(); ++k) {
    const PositionData& d = data.positions[k];
    const Eigen::Vector3d f = CorrectReading(cal, d.mean);
    const Eigen::Vector3d model = TriadOutput(cal.bias.data(), cal.scale.data(), cal.mis.data(),
                                              cal.k2.data(), Eigen::Vector3d(g * f.normalized()));
    PositionResidual pr;
    pr.label = d.label;
    pr.count = d.count;
    pr.residual = d.mean - model;
    pr.gravity_direction = f.normalized();
    for (int i = 0; i < 3; ++i) {
      const double s = std::sqrt(noise.cov[k](i, i));
      pr.normalized[i] = s > 0.0 && !from_residuals ? pr.residual[i] / s : 0.0;
    }
    pr.norm =
        estimation::Studentise(r.segment(k, 1), one, one, jw.row(k), info.weight[k], info.irls)
            .norm;
    pr.outlier = pr.norm > outlier_threshold;
    ss += pr.residual.cwiseProduct(pr.residual);
    out->push_back(pr);
  }
  return ss;
}

Expected<CalibrationResult> FitGravityNorm(const Dataset& data, const GravityFitOptions& options) {
  const int n = static_cast<int>(data.positions.size());
  const std::string& src = data.source;
  if (n < kGravityMinIntervals) {
    return Unobservable(src + ": " + std::to_string(n) + " still interval" + (n == 1 ? "" : "s") +
                        ", but the gravity-norm fit estimates 9 "
                        "parameters (3 bias, 3 scale, 3 misalignment) from one magnitude "
                        "each and needs at least " +
                        std::to_string(kGravityMinIntervals) +
                        " (12 or more, covering every axis up and down, to check the fit)");
  }
  const double g = GravityNormG(options.gravity);
  std::vector<Eigen::Vector3d> means;
  for (const auto& p : data.positions) means.push_back(p.mean);
  auto start = EllipsoidFit(means, g, src);
  if (!start.ok()) return start.status();
  Calibration cal = *start;

  NoiseOptions no = options.noise;
  no.angle_sigma_arcsec = 0.0;  // no table: no angle-setting noise
  auto noise = ComputeObservationNoise(data, cal, no);
  if (!noise.ok()) return noise.status();
  const bool from_residuals = noise->from_residuals;
  const std::vector<ParamId>& free = GravityNormEstimated();
  const int dof = n - static_cast<int>(free.size());
  if (from_residuals && dof == 0) {
    return InvalidInput(src +
                        ": single-sample intervals with no degrees of freedom left: the "
                        "uncertainty cannot be estimated");
  }

  std::vector<double> sigma = NormSigmas(data, noise->cov, cal);
  if (Status s = CheckNormRank(data, NormJacobian(data, sigma, g, cal, nullptr), cal); !s.ok())
    return s;

  // The layout: bias, scale, mis; mis_xy, mis_xz, mis_yz held (the gauge).
  estimation::Layout layout;
  estimation::AddCalibrationBlocks(&cal, 3, free, &layout);
  estimation::Problem problem(
      src, "gravity-norm fit", layout, n,
      [&](int k) { return GravityNormCost::Create(data.positions[k].mean, g, sigma[k]); },
      {options.robust.loss, options.robust.loss_scale, options.max_iterations});
  if (Status s = problem.SolveFromStart(); !s.ok()) return s;
  // sigma_k depends on K: evaluate it at the solution (and, with unknown
  // scatter, rescale the unit weights by the residuals), then solve again.
  sigma = NormSigmas(data, noise->cov, cal);
  if (from_residuals) {
    Eigen::VectorXd r;
    NormJacobian(data, sigma, g, cal, &r);
    const double s = std::sqrt(r.squaredNorm() / dof);
    for (double& v : sigma) v *= s > 0.0 ? s : 1.0;
  }
  if (Status s = problem.Refine(); !s.ok()) return s;
  if (Status s = KeepConventionSigns(&cal, &problem); !s.ok()) return s;

  CalibrationResult out;
  if (!from_residuals) {
    if (Status s = NormMisfit(data, options, g, dof, &cal, &sigma, &problem, &out.fit); !s.ok())
      return s;
  }
  // The tail (estimation/conclude.h).
  Eigen::VectorXd r;
  estimation::Tail t;
  t.problem = &problem;
  t.source = src;
  t.covariance_first = true;
  t.evaluate = [&](estimation::Tail* at) {
    at->jw = NormJacobian(data, sigma, g, cal, &r);
    at->whitened_sq = r.cwiseAbs2();
  };
  t.rows_per_observation = 1;
  SetReadingUnits(options, &out);
  out.held = GravityNormHeld();
  t.model = "gravity_norm";
  t.calibration = &cal;
  t.estimated = free;
  t.residuals = [&](const estimation::Tail& at, const estimation::Information& info,
                    CalibrationResult* o, Eigen::Vector3d* ss) {
    *ss = NormResiduals(data, cal, g, *noise, r, at.jw, info, options.robust.outlier_threshold,
                        &o->residuals);
    return r.squaredNorm();
  };
  t.samples = data.total_samples;
  t.dof = dof;
  t.sigma_source = noise->SigmaSource();
  t.noise_sigma = noise->sample_sigma;
  t.before = {GaugeWarning(options)};
  t.noise_warnings = &noise->warnings;
  t.correlation_ratio = noise->correlation_ratio;
  t.misfit = &NormMisfitKind();
  t.item = "still interval";
  auto joint = estimation::Conclude(std::move(t), &out);
  if (!joint.ok()) return joint.status();
  return out;
}

}  // namespace abical
