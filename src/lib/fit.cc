// The full nonlinear fit. Its cost function has analytic derivatives
// (jacobian.cc); the turntable model is no longer differentiated
// automatically anywhere in the library (the tests do, to check jacobian.cc).
#include "abical/fit.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include <ceres/ceres.h>
#include <Eigen/Dense>

#include "abical/io_util.h"
#include "abical/jacobian.h"
#include "abical/linear_fit.h"
#include "abical/model.h"
#include "abical/noise.h"
#include "abical/stats.h"
#include "ceres_util.h"

namespace abical {
namespace {

// r_k = W_k (v(theta_k, psi_k; bias, scale, mis, k2, table) - vbar_k),
// W_k = L_k^-1 with Sigma_k = L_k L_k^T (lower triangular). Analytic
// derivatives (jacobian.cc, checked against automatic differentiation of the
// model's templates in tests/analytic_jacobian_test.cc).
class PositionCost final : public ceres::SizedCostFunction<3, 3, 3, 6, 3, 3> {
 public:
  PositionCost(double tilt_rad, double rotary_rad, const Eigen::Vector3d& mean,
               const Eigen::Matrix3d& sqrt_info)
      : tilt_rad_(tilt_rad), rotary_rad_(rotary_rad), mean_(mean), sqrt_info_(sqrt_info) {}

  bool Evaluate(double const* const* x, double* residual, double** jacobians) const override {
    ModelJacobian mj;
    EvaluateModelJacobian(x[0], x[1], x[2], x[3], x[4], tilt_rad_, rotary_rad_, &mj);
    const double d[3] = {mj.value[0] - mean_[0], mj.value[1] - mean_[1], mj.value[2] - mean_[2]};
    const Eigen::Matrix3d& w = sqrt_info_;
    residual[0] = w(0, 0) * d[0];
    residual[1] = w(1, 0) * d[0] + w(1, 1) * d[1];
    residual[2] = w(2, 0) * d[0] + w(2, 1) * d[1] + w(2, 2) * d[2];
    if (jacobians == nullptr) return true;
    // W lower triangular: row i of W J is sum_{j <= i} W_ij J_j.
    static constexpr int kOffset[kNumBlocks] = {0, 3, 6, 12, 15};
    for (int b = 0; b < kNumBlocks; ++b) {
      double* out = jacobians[b];
      if (out == nullptr) continue;
      const int size = BlockSize(static_cast<Block>(b));
      for (int c = 0; c < size; ++c) {
        const int col = kOffset[b] + c;
        const double j0 = mj.params(0, col), j1 = mj.params(1, col), j2 = mj.params(2, col);
        out[c] = w(0, 0) * j0;
        out[size + c] = w(1, 0) * j0 + w(1, 1) * j1;
        out[2 * size + c] = w(2, 0) * j0 + w(2, 1) * j1 + w(2, 2) * j2;
      }
    }
    return true;
  }

  static ceres::CostFunction* Create(double tilt_rad, double rotary_rad,
                                     const Eigen::Vector3d& mean,
                                     const Eigen::Matrix3d& sqrt_info) {
    return new PositionCost(tilt_rad, rotary_rad, mean, sqrt_info);
  }

 private:
  const double tilt_rad_;
  const double rotary_rad_;
  const Eigen::Vector3d mean_;
  const Eigen::Matrix3d sqrt_info_;
};

std::vector<Eigen::Matrix3d> SqrtInformations(const std::vector<Eigen::Matrix3d>& cov) {
  std::vector<Eigen::Matrix3d> w(cov.size());
  for (size_t k = 0; k < cov.size(); ++k) {
    if (!SqrtInformation(cov[k], &w[k])) w[k].setZero();
  }
  return w;
}

Eigen::MatrixXd Columns(const Eigen::MatrixXd& j, const std::vector<int>& ids) {
  Eigen::MatrixXd out(j.rows(), ids.size());
  for (size_t c = 0; c < ids.size(); ++c) out.col(c) = j.col(ids[c]);
  return out;
}

RankAnalysis RankOf(const Eigen::MatrixXd& j, const std::vector<int>& ids) {
  return AnalyzeRank(Columns(j, ids), ids);
}

std::string Hint(int id) {
  switch (id) {
    case pid::kTiltZero:
      return "add positions at tilt 90/270";
    case pid::kRotaryNonorth:
      return "add positions at more tilt angles, each at several rotary angles";
    case pid::kTiltAxisLevel:
      return "add positions at several rotary angles on each tilt";
    default:
      return "add positions that load this axis at more than two levels";
  }
}

// Components of a null direction below this fraction of its largest are not
// named: near-identity misalignments make the scale directions lean on the
// angles by ~1e-4, which would only clutter the message.
constexpr double kNamedComponentFraction = 0.05;

std::string Refusal(int id, const NullDirection& d) {
  std::vector<int> others;
  bool all_scales = true;
  double top = 0.0;
  for (const auto& [p, w] : d.components) top = std::max(top, std::abs(w));
  for (const auto& [p, w] : d.components) {
    if (p == id || std::abs(w) < kNamedComponentFraction * top) continue;
    others.push_back(p);
    all_scales &= BlockOf(p) == Block::kScale;
  }
  std::sort(others.begin(), others.end());
  std::string list;
  for (int p : others) list += (list.empty() ? "" : ", ") + std::string(ParamName(p));
  std::string what = others.empty() ? "it has no effect on the readings"
                     : all_scales   ? "it only rescales " + list
                                    : "it is confounded with " + list;
  return std::string(ParamName(id)) + " cannot be estimated from these positions: " + what +
         "; " + Hint(id) + " or hold it (--hold-unobservable)";
}

// Inverse of a symmetric positive definite matrix; false when it is not.
bool InverseSpd(const Eigen::MatrixXd& m, Eigen::MatrixXd* inv) {
  Eigen::LLT<Eigen::MatrixXd> llt(m);
  if (llt.info() != Eigen::Success) return false;
  *inv = llt.solve(Eigen::MatrixXd::Identity(m.rows(), m.cols()));
  *inv = 0.5 * (*inv + inv->transpose());
  return true;
}

// Eigenvalues of a residual covariance below this fraction of its largest
// are directions the fit has absorbed completely (leverage 1): they carry no
// residual and are left out of the Mahalanobis norm.
constexpr double kResidualNullFraction = 1e-12;

}  // namespace

ObservabilityCheck CheckObservability(const std::vector<Position>& positions,
                                      const std::vector<Eigen::Matrix3d>& noise_cov,
                                      const Calibration& at, const std::vector<int>& requested) {
  ObservabilityCheck out;
  // At the nominal geometry: misalignments of tens of arcseconds would make
  // an exactly confounded pair (k2_z and bias_z on the eight scheme) look
  // separable through a 1e-4 lever, with a sigma 1e4 times the signal.
  Calibration nominal = at;
  nominal.mis.fill(0.0);
  nominal.table.fill(0.0);
  const Eigen::MatrixXd j = WhitenedModelJacobian(positions, SqrtInformations(noise_cov), nominal);
  std::vector<int> core, optional;
  for (int id : requested) {
    std::vector<int>& list = id < kNumTriadLinear ? core : optional;
    if (std::find(list.begin(), list.end(), id) == list.end()) list.push_back(id);
  }
  std::sort(core.begin(), core.end());

  // The common case first: everything requested is separable.
  std::vector<int> all = core;
  all.insert(all.end(), optional.begin(), optional.end());
  std::sort(all.begin(), all.end());
  RankAnalysis ra_all = RankOf(j, all);
  if (ra_all.FullRank()) {
    out.free = all;
    out.analysis = ra_all;
    return out;
  }

  // Otherwise add the optional parameters one at a time to the 12, so that
  // each refusal names its parameter and what it is confounded with.
  RankAnalysis base = RankOf(j, core);
  if (!base.FullRank()) {
    for (const NullDirection& d : base.null_directions) {
      out.messages.push_back("these positions cannot separate " + DescribeDirection(d));
    }
    out.analysis = base;
    out.unobservable = core;
    return out;
  }
  out.free = core;
  for (int id : optional) {
    std::vector<int> trial = out.free;
    trial.push_back(id);
    RankAnalysis ra = RankOf(j, trial);
    if (ra.FullRank()) {
      out.free = trial;
    } else {
      out.unobservable.push_back(id);
      out.messages.push_back(Refusal(id, ra.null_directions.front()));
    }
  }
  std::sort(out.free.begin(), out.free.end());
  out.analysis = RankOf(j, out.free);
  return out;
}

Status HoldOrRefuse(const ObservabilityCheck& check, bool hold_unobservable,
                    const std::map<int, double>& configured_held, const Calibration& at,
                    const std::string& source, CalibrationResult* out) {
  if (!check.unobservable.empty()) {
    if (!hold_unobservable || check.unobservable[0] < kNumTriadLinear) {
      return Unobservable(source + ": " + JoinLines(check.messages));
    }
    for (size_t i = 0; i < check.unobservable.size(); ++i) {
      const int id = check.unobservable[i];
      out->held.push_back(id);
      out->warnings.push_back(check.messages[i] + " -> held at " + FormatDouble(at.Get(id)));
    }
  }
  const std::vector<int>& free = check.free;
  for (const auto& [id, v] : configured_held) {
    if (std::find(free.begin(), free.end(), id) == free.end() &&
        std::find(out->held.begin(), out->held.end(), id) == out->held.end()) {
      out->held.push_back(id);
    }
  }
  std::sort(out->held.begin(), out->held.end());
  return Status::Ok();
}

namespace {

// Output-unit scaling of the full fit. Ceres' solver, its covariance (a
// relative rank tolerance over the unscaled Jacobian) and the fit's tolerances
// see bias, scale and k2 in output units next to angles in rad: at 1e9
// counts/g (or 1e-12 units/g) the Jacobian's columns differ by 1e9 and more,
// and the covariance is refused as rank-deficient. The full fit therefore runs
// on readings divided by `unit`, a power of two near the linear start's mean
// |scale|: dividing by it is exact in binary floating point, so the mapping
// back is exact too, and a sensor near 1 unit/g (unit 1) is not touched.
// Bias, scale and k2 (v = bias + scale p + k2 p^2, p in g) are in output units
// and scale by `unit`; angles and turntable errors do not; whitened residuals,
// chi2 and the solver's costs are dimensionless.
double NormalisingUnit(const Calibration& linear_start) {
  const double mean_abs_scale = (std::abs(linear_start.scale[0]) + std::abs(linear_start.scale[1]) +
                                 std::abs(linear_start.scale[2])) / 3.0;
  if (!(mean_abs_scale > 0.0) || !std::isfinite(mean_abs_scale)) return 1.0;
  return std::ldexp(1.0, static_cast<int>(std::lround(std::log2(mean_abs_scale))));
}

bool InOutputUnits(int id) {
  const Block b = BlockOf(id);
  return b == Block::kBias || b == Block::kScale || b == Block::kK2;
}

// Multiplies everything in output units by `f` (a power of two: exact).
void ScaleCalibration(double f, Calibration* c) {
  for (int id = 0; id < kNumParams; ++id)
    if (InOutputUnits(id)) c->Set(id, c->Get(id) * f);
}

void ScaleCovariance(double f, const std::vector<int>& ids, Eigen::MatrixXd* cov) {
  if (cov->rows() != static_cast<int>(ids.size())) return;
  Eigen::VectorXd d(ids.size());
  for (size_t i = 0; i < ids.size(); ++i) d[i] = InOutputUnits(ids[i]) ? f : 1.0;
  *cov = d.asDiagonal() * *cov * d.asDiagonal();
}

void ScaleResult(double f, CalibrationResult* r) {
  ScaleCalibration(f, &r->calibration);
  ScaleCovariance(f, r->estimated, &r->cov_estimated);
  ScaleCovariance(f, r->estimated, &r->cov_predicted);
  r->K = KFromCalibration(r->calibration);
  r->K_inv = r->K.inverse();
  r->fit.rms *= f;
  r->fit.noise_sigma *= f;
  for (PositionResidual& p : r->residuals) p.residual *= f;
}

Dataset ScaledDataset(const Dataset& data, double f) {
  Dataset out = data;
  for (PositionData& p : out.positions) {
    p.mean *= f;
    p.stddev *= f;
  }
  return out;
}

FullFitOptions ScaledOptions(const FullFitOptions& options, double f) {
  FullFitOptions out = options;
  out.noise.sigma_floor *= f;
  for (auto& [id, v] : out.held)
    if (InOutputUnits(id)) v *= f;
  return out;
}

// The full fit of `data` in units of `unit` output units (data, options and
// the linear start already divided by it; `unit` only for messages), without
// the conditioning warning and the final diagnostics, which FitFull adds in
// output units.
Expected<CalibrationResult> FitFullNormalised(const Dataset& data, const FullFitOptions& options,
                                              const CalibrationResult& linear_start, double unit,
                                              RankAnalysis* analysis) {
  const CalibrationResult* linear = &linear_start;
  // The start: the linear solution, with the configured values for what it lacks.
  Calibration cal = linear->calibration;
  for (const auto& [id, v] : options.held) cal.Set(id, v);
  std::vector<int> requested;
  for (int id = 0; id < kNumTriadLinear; ++id) requested.push_back(id);
  if (options.nonlinearity)
    for (int id : {pid::kK2X, pid::kK2Y, pid::kK2Z}) requested.push_back(id);
  for (int id : options.turntable) requested.push_back(id);

  const int n = static_cast<int>(data.positions.size());
  std::vector<Position> positions;
  for (const auto& p : data.positions) positions.push_back({p.tilt_deg, p.rotary_deg});
  auto noise = ComputeObservationNoise(data, cal, options.noise);
  if (!noise.ok()) return noise.status();
  std::vector<Eigen::Matrix3d> cov = noise->cov;
  const bool from_residuals = noise->from_residuals;
  // Single-row positions: the sigma of each axis comes from the residuals,
  // first the linear fit's (RSS / (n - 4)), then the full fit's own.
  Eigen::Vector3d residual_sigma = linear->fit.noise_sigma;
  auto residual_cov = [&]() {
    const Eigen::Vector3d var = residual_sigma.cwiseProduct(residual_sigma);
    for (int k = 0; k < n; ++k) cov[k] = var.asDiagonal();
  };
  if (from_residuals) residual_cov();

  ObservabilityCheck obs = CheckObservability(positions, cov, cal, requested);
  CalibrationResult out;
  Calibration cal_in_output_units = cal;  // for the "held at" messages
  ScaleCalibration(unit, &cal_in_output_units);
  if (Status s = HoldOrRefuse(obs, options.hold_unobservable, options.held, cal_in_output_units,
                              data.source, &out);
      !s.ok()) {
    return s;
  }
  const std::vector<int>& free = obs.free;
  const int p = static_cast<int>(free.size());
  const int dof = 3 * n - p;
  if (dof < 0) {
    return InvalidInput(data.source + ": " + std::to_string(p) + " parameters from " +
                        std::to_string(3 * n) + " measurements");
  }
  if (from_residuals && dof == 0) {
    return InvalidInput(data.source + ": single-row positions with no degrees of freedom left: "
                        "the uncertainty cannot be estimated");
  }
  // One Ceres solve from `cal` with the observation covariance `cov`.
  int iterations = 0;
  double initial_cost = -1.0;
  // The last solve's problem: ceres::Covariance evaluates it at the solution.
  std::unique_ptr<ceres::Problem> last_problem;
  auto solve = [&](const std::string& loss, ceres::Solver::Summary* summary) -> Status {
    std::vector<Eigen::Matrix3d> w(n);
    for (int k = 0; k < n; ++k) {
      if (!SqrtInformation(cov[k], &w[k])) {
        return InvalidInput(data.source + ":" + std::to_string(data.positions[k].first_line) +
                            ": position '" + data.positions[k].label +
                            "' has an observation covariance that is not positive definite");
      }
    }
    last_problem = std::make_unique<ceres::Problem>();
    ceres::Problem& problem = *last_problem;
    for (int k = 0; k < n; ++k) {
      const PositionData& d = data.positions[k];
      problem.AddResidualBlock(
          PositionCost::Create(d.tilt_deg * kDegToRad, d.rotary_deg * kDegToRad, d.mean, w[k]),
          ceres_util::MakeLoss(loss, options.robust.loss_scale).release(), cal.bias.data(),
          cal.scale.data(), cal.mis.data(), cal.k2.data(), cal.table.data());
    }
    // What is not estimated is held by Ceres, never by the residual.
    for (int b = 0; b < kNumBlocks; ++b) {
      const Block block = static_cast<Block>(b);
      ceres_util::HoldAllBut(&problem, block, cal.BlockData(block), free);
    }
    // Normal equations: 15 columns, Jacobi-scaled to a condition of ~10 on
    // any design the observability check lets through.
    const ceres::Solver::Options so =
        ceres_util::TightOptions(ceres::DENSE_NORMAL_CHOLESKY, options.max_iterations);
    ceres::Solve(so, &problem, summary);
    iterations += static_cast<int>(summary->iterations.size()) - 1;
    if (initial_cost < 0.0) initial_cost = summary->initial_cost;
    if (!summary->IsSolutionUsable() || summary->termination_type != ceres::CONVERGENCE) {
      return ceres_util::NotConverged(data.source, "nonlinear fit", *summary);
    }
    return Status::Ok();
  };

  ceres::Solver::Summary summary;
  // Cauchy's loss is not convex: from a start that an outlier has dragged
  // away, every residual can sit in its flat tail. Huber's loss (convex) with
  // the same scale brings the fit to the inliers first.
  if (options.robust.loss == "cauchy") {
    if (Status s = solve("huber", &summary); !s.ok()) return s;
  }
  if (Status s = solve(options.robust.loss, &summary); !s.ok()) return s;

  // The observation covariance depends on the solution: with angle noise
  // through the model's sensitivity to the angles, with single-row positions
  // through the residuals. Evaluate it there and solve once more.
  if (from_residuals) {
    Eigen::Vector3d rss = Eigen::Vector3d::Zero();
    for (int k = 0; k < n; ++k) {
      const PositionData& d = data.positions[k];
      const Eigen::Vector3d r = d.mean - PredictOutput(cal, d.tilt_deg, d.rotary_deg);
      rss += r.cwiseProduct(r);
    }
    // Each axis carries a third of the parameters' degrees of freedom.
    residual_sigma = (rss * 3.0 / static_cast<double>(dof)).cwiseSqrt();
    residual_cov();
    if (Status s = solve(options.robust.loss, &summary); !s.ok()) return s;
  } else if (options.noise.angle_sigma_arcsec > 0.0) {
    auto again = ComputeObservationNoise(data, cal, options.noise);
    if (!again.ok()) return again.status();
    cov = again->cov;
    if (Status s = solve(options.robust.loss, &summary); !s.ok()) return s;
  }
  // The linear start is on CalibrationFromK's branch (a reversed axis as a
  // negative scale, small angles) and the solve moves only locally; should it
  // still end beyond +-90 deg, move it back: same K, and the covariances
  // below are evaluated at the moved point, so they are on the branch too.
  CanonicalizeAxisSigns(&cal);

  // Covariance from the whitened Jacobian at the solution. A robust loss
  // enters through its weights rho'(|e_k|^2) (the normal equations of the
  // iteratively reweighted fit); `predicted` leaves them out.
  const std::vector<Eigen::Matrix3d> w = SqrtInformations(cov);
  const Eigen::MatrixXd jw = Columns(WhitenedModelJacobian(positions, w, cal), free);
  const std::unique_ptr<ceres::LossFunction> loss =
      ceres_util::MakeLoss(options.robust.loss, options.robust.loss_scale);
  std::vector<Eigen::Vector3d> resid(n), whitened(n);
  Eigen::VectorXd weight = Eigen::VectorXd::Ones(n);
  for (int k = 0; k < n; ++k) {
    const PositionData& d = data.positions[k];
    resid[k] = d.mean - PredictOutput(cal, d.tilt_deg, d.rotary_deg);
    whitened[k] = w[k] * resid[k];
    if (loss) {
      double rho[3];
      loss->Evaluate(whitened[k].squaredNorm(), rho);
      weight[k] = rho[1];
    }
  }
  Eigen::MatrixXd info = jw.transpose() * jw;
  Eigen::MatrixXd info_robust = info;
  if (loss) {
    const Eigen::VectorXd rows = weight.replicate(1, 3).transpose().reshaped();
    info_robust = jw.transpose() * rows.asDiagonal() * jw;
  }
  Eigen::MatrixXd cov_irls;
  // Without a loss the two matrices are the same: invert once.
  if (!InverseSpd(info, &out.cov_predicted) ||
      !(loss ? InverseSpd(info_robust, &cov_irls) : (cov_irls = out.cov_predicted, true))) {
    return Unobservable(data.source +
                        ": the information matrix is singular at the solution: the "
                        "parameters cannot all be estimated there");
  }
  // `estimated` is Ceres' own covariance of the free parameters at the
  // solution (robust loss included as Ceres corrects the Jacobian for it);
  // `predicted` above comes from the design and the noise model alone.
  if (Status s = ceres_util::CovarianceOfFree(last_problem.get(), free, &cal, &out.cov_estimated); !s.ok()) {
    return Status(s.code(), data.source + ": " + s.message());
  }

  out.model = "full";
  out.output_unit = options.output_unit;
  out.nominal_scale = options.nominal_scale;
  out.calibration = cal;
  out.estimated = free;
  out.K = KFromCalibration(cal);
  out.K_inv = out.K.inverse();
  out.solver = ceres_util::SolverInfoFrom(summary);
  out.solver.iterations = iterations;       // over every solve above
  out.solver.initial_cost = initial_cost;   // of the first solve, at the linear start

  // Residuals, studentised by their own covariance
  //   R_k = Sigma_k - rho'_k L_k J_k C J_k^T L_k^T   (whitened hat matrix block),
  // per axis and as the Mahalanobis norm sqrt(r' R_k^-1 r).
  double chi2 = 0.0;
  Eigen::Vector3d ss = Eigen::Vector3d::Zero();
  for (int k = 0; k < n; ++k) {
    const PositionData& d = data.positions[k];
    const Eigen::Vector3d& r = resid[k];
    chi2 += whitened[k].squaredNorm();
    ss += r.cwiseProduct(r);
    const Eigen::Matrix<double, 3, Eigen::Dynamic> jk = jw.middleRows(3 * k, 3);
    const Eigen::Matrix<double, 3, Eigen::Dynamic> jc = jk * cov_irls;
    const Eigen::Matrix3d hkk = weight[k] * (jc * jk.transpose());
    const Eigen::Matrix3d l = w[k].triangularView<Eigen::Lower>().solve(Eigen::Matrix3d::Identity());
    Eigen::Matrix3d rc = cov[k] - l * hkk * l.transpose();
    rc = 0.5 * (rc + rc.transpose());
    PositionResidual pr;
    pr.label = d.label;
    pr.tilt_deg = d.tilt_deg;
    pr.rotary_deg = d.rotary_deg;
    pr.count = d.count;
    pr.residual = r;
    for (int i = 0; i < 3; ++i) {
      pr.normalized[i] =
          rc(i, i) > kResidualNullFraction * cov[k](i, i) ? r[i] / std::sqrt(rc(i, i)) : 0.0;
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(rc);
    const double top = es.eigenvalues().maxCoeff();
    double m2 = 0.0;
    for (int i = 0; i < 3; ++i) {
      const double lambda = es.eigenvalues()[i];
      if (lambda > kResidualNullFraction * top) {
        const double c = es.eigenvectors().col(i).dot(r);
        m2 += c * c / lambda;
      }
    }
    pr.norm = std::sqrt(m2);
    pr.outlier = pr.norm > options.robust.outlier_threshold;
    out.residuals.push_back(pr);
  }
  out.fit.positions = n;
  out.fit.samples = data.total_samples;
  out.fit.dof = dof;
  out.fit.rms = (ss / n).cwiseSqrt();
  out.fit.noise_sigma = from_residuals ? residual_sigma : linear->fit.noise_sigma;
  out.fit.chi2 = chi2;
  out.fit.p_value = dof > 0 ? Chi2SurvivalFunction(chi2, dof) : 1.0;
  out.fit.sigma_source = from_residuals ? "residuals" : "scatter";

  for (const auto& warning : DatasetWarnings(data)) out.warnings.push_back(warning);
  *analysis = obs.analysis;
  return out;
}

}  // namespace

Expected<CalibrationResult> FitFull(const Dataset& data, const FullFitOptions& options) {
  LinearFitOptions lo;
  lo.noise = options.noise;
  lo.outlier_threshold = options.robust.outlier_threshold;
  lo.output_unit = options.output_unit;
  lo.nominal_scale = options.nominal_scale;
  lo.check_conditioning = false;  // the start only: conditioning is checked below
  auto linear = FitLinear(data, lo);
  if (!linear.ok()) return linear.status();

  const double unit = NormalisingUnit(linear->calibration);
  RankAnalysis analysis;
  Expected<CalibrationResult> out = [&]() -> Expected<CalibrationResult> {
    if (unit == 1.0) return FitFullNormalised(data, options, *linear, unit, &analysis);
    CalibrationResult start = *linear;
    ScaleResult(1.0 / unit, &start);
    auto r = FitFullNormalised(ScaledDataset(data, 1.0 / unit), ScaledOptions(options, 1.0 / unit),
                               start, unit, &analysis);
    if (r.ok()) ScaleResult(unit, &*r);
    return r;
  }();
  if (!out.ok()) return out;
  // In output units: the warning quotes sigmas. The rank analysis is of the
  // column-normalised Jacobian, the same in any unit.
  if (std::string w = ConditioningWarning(analysis, *out); !w.empty()) out->warnings.push_back(w);
  FinishFitDiagnostics("position", "the model or the noise model does not fit the data", &*out);
  return out;
}

}  // namespace abical
