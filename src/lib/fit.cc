// The full nonlinear fit. This translation unit and jacobian.cc are the only
// ones that instantiate Ceres' automatic differentiation.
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

namespace abical {
namespace {

// r_k = L_k^-1 (v(theta_k, psi_k; bias, scale, mis, k2, table) - vbar_k)
struct PositionCost {
  PositionCost(double tilt_rad, double rotary_rad, const Eigen::Vector3d& mean,
               const Eigen::Matrix3d& sqrt_info)
      : tilt_rad(tilt_rad), rotary_rad(rotary_rad), mean(mean), sqrt_info(sqrt_info) {}

  template <typename T>
  bool operator()(const T* bias, const T* scale, const T* mis, const T* k2, const T* table,
                  T* residual) const {
    const Vec3<T> v = PredictOutput(bias, scale, mis, k2, table, T(tilt_rad), T(rotary_rad));
    const Vec3<T> d = v - mean.cast<T>();
    Eigen::Map<Vec3<T>> r(residual);
    r = sqrt_info.cast<T>() * d;
    return true;
  }

  static ceres::CostFunction* Create(double tilt_rad, double rotary_rad,
                                     const Eigen::Vector3d& mean,
                                     const Eigen::Matrix3d& sqrt_info) {
    return new ceres::AutoDiffCostFunction<PositionCost, 3, 3, 3, 6, 3, 3>(
        new PositionCost(tilt_rad, rotary_rad, mean, sqrt_info));
  }

  const double tilt_rad;
  const double rotary_rad;
  const Eigen::Vector3d mean;
  const Eigen::Matrix3d sqrt_info;
};

// L^-1 for Sigma = L L^T.
Eigen::Matrix3d SqrtInformation(const Eigen::Matrix3d& cov) {
  Eigen::LLT<Eigen::Matrix3d> llt(cov);
  return llt.matrixL().solve(Eigen::Matrix3d::Identity());
}

// The whitened Jacobian over `ids` (rows: 3 per position).
Eigen::MatrixXd WhitenedJacobian(const std::vector<Position>& positions,
                                 const std::vector<Eigen::Matrix3d>& noise_cov,
                                 const Calibration& at, const std::vector<int>& ids) {
  Eigen::MatrixXd j(3 * positions.size(), ids.size());
  for (size_t k = 0; k < positions.size(); ++k) {
    const ModelJacobian mj =
        EvaluateModelJacobian(at, positions[k].tilt_deg, positions[k].rotary_deg);
    const Eigen::Matrix3d w = SqrtInformation(noise_cov[k]);
    for (size_t c = 0; c < ids.size(); ++c) {
      j.block<3, 1>(3 * k, c) = w * mj.params.col(ids[c]);
    }
  }
  return j;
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

std::string Refusal(int id, const NullDirection& d) {
  std::vector<int> others;
  bool all_scales = true;
  double top = 0.0;
  for (const auto& [pid_, w] : d.components) top = std::max(top, std::abs(w));
  for (const auto& [p, w] : d.components) {
    if (p == id || std::abs(w) < 0.05 * top) continue;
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

ceres::LossFunction* MakeLoss(const RobustOptions& r) {
  if (r.loss == "huber") return new ceres::HuberLoss(r.loss_scale);
  if (r.loss == "cauchy") return new ceres::CauchyLoss(r.loss_scale);
  return nullptr;
}

std::string TerminationName(ceres::TerminationType t) {
  return ceres::TerminationTypeToString(t);
}

}  // namespace

ObservabilityCheck CheckObservability(const std::vector<Position>& positions,
                                      const std::vector<Eigen::Matrix3d>& noise_cov,
                                      const Calibration& at, const std::vector<int>& requested) {
  ObservabilityCheck out;
  std::vector<int> core, optional;
  for (int id : requested) (id < kNumTriadLinear ? core : optional).push_back(id);
  std::sort(core.begin(), core.end());
  out.free = core;
  RankAnalysis base =
      AnalyzeRank(WhitenedJacobian(positions, noise_cov, at, core), core);
  if (!base.FullRank()) {
    for (const NullDirection& d : base.null_directions) {
      out.messages.push_back("these positions cannot separate " + DescribeDirection(d));
    }
    out.analysis = base;
    for (int id : core) out.unobservable.push_back(id);
    out.free.clear();
    return out;
  }
  for (int id : optional) {
    std::vector<int> trial = out.free;
    trial.push_back(id);
    RankAnalysis ra = AnalyzeRank(WhitenedJacobian(positions, noise_cov, at, trial), trial);
    if (ra.FullRank()) {
      out.free = trial;
    } else {
      out.unobservable.push_back(id);
      out.messages.push_back(Refusal(id, ra.null_directions.front()));
    }
  }
  std::sort(out.free.begin(), out.free.end());
  out.analysis = AnalyzeRank(WhitenedJacobian(positions, noise_cov, at, out.free), out.free);
  return out;
}

Expected<CalibrationResult> FitFull(const Dataset& data, const FullFitOptions& options) {
  LinearFitOptions lo;
  lo.noise = options.noise;
  lo.outlier_threshold = options.robust.outlier_threshold;
  lo.output_unit = options.output_unit;
  lo.nominal_scale = options.nominal_scale;
  auto linear = FitLinear(data, lo);
  if (!linear.ok()) return linear.status();

  // The start: the linear solution, with held values for what it lacks.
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
  if (from_residuals) {
    // Per-axis sigma from the linear fit's residuals (RSS / (n - 4)).
    for (int k = 0; k < n; ++k) {
      Eigen::Vector3d s = linear->fit.noise_sigma;
      cov[k] = s.cwiseProduct(s).asDiagonal();
    }
  }

  ObservabilityCheck obs = CheckObservability(positions, cov, cal, requested);
  CalibrationResult out;
  if (!obs.unobservable.empty()) {
    if (!options.hold_unobservable || obs.unobservable[0] < kNumTriadLinear) {
      return Unobservable(data.source + ": " + JoinLines(obs.messages));
    }
    for (size_t i = 0; i < obs.unobservable.size(); ++i) {
      const int id = obs.unobservable[i];
      out.held.push_back(id);
      out.warnings.push_back(obs.messages[i] + " -> held at " + FormatDouble(cal.Get(id)));
    }
  }
  const std::vector<int>& free = obs.free;
  const int dof = 3 * n - static_cast<int>(free.size());
  if (dof < 0) {
    return InvalidInput(data.source + ": " + std::to_string(free.size()) +
                        " parameters from " + std::to_string(3 * n) + " measurements");
  }
  if (from_residuals && dof == 0) {
    return InvalidInput(data.source + ": single-row positions with no degrees of freedom left: "
                        "the uncertainty cannot be estimated");
  }
  // Parameters the user gave values for but does not estimate are listed as held.
  for (const auto& [id, v] : options.held) {
    if (std::find(free.begin(), free.end(), id) == free.end() &&
        std::find(out.held.begin(), out.held.end(), id) == out.held.end()) {
      out.held.push_back(id);
    }
  }
  std::sort(out.held.begin(), out.held.end());

  auto solve = [&](const std::vector<Eigen::Matrix3d>& obs_cov, Calibration* c,
                   ceres::Solver::Summary* summary, std::unique_ptr<ceres::Problem>* keep) {
    ceres::Problem::Options po;
    auto problem = std::make_unique<ceres::Problem>(po);
    for (int k = 0; k < n; ++k) {
      const PositionData& p = data.positions[k];
      problem->AddResidualBlock(
          PositionCost::Create(p.tilt_deg * kDegToRad, p.rotary_deg * kDegToRad, p.mean,
                               SqrtInformation(obs_cov[k])),
          MakeLoss(options.robust), c->bias.data(), c->scale.data(), c->mis.data(),
          c->k2.data(), c->table.data());
    }
    for (int b = 0; b < kNumBlocks; ++b) {
      const Block block = static_cast<Block>(b);
      std::vector<int> held_idx;
      for (int i = 0; i < BlockSize(block); ++i) {
        const int id = ParamId(block, i);
        if (std::find(free.begin(), free.end(), id) == free.end()) held_idx.push_back(i);
      }
      double* ptr = c->BlockData(block);
      if (static_cast<int>(held_idx.size()) == BlockSize(block)) {
        problem->SetParameterBlockConstant(ptr);
      } else if (!held_idx.empty()) {
        problem->SetManifold(ptr, new ceres::SubsetManifold(BlockSize(block), held_idx));
      }
    }
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_QR;
    so.max_num_iterations = options.max_iterations;
    so.function_tolerance = 1e-16;
    so.gradient_tolerance = 1e-16;
    so.parameter_tolerance = 1e-15;
    so.num_threads = options.num_threads;
    so.logging_type = ceres::SILENT;
    so.minimizer_progress_to_stdout = false;
    ceres::Solve(so, problem.get(), summary);
    *keep = std::move(problem);
  };

  ceres::Solver::Summary summary;
  std::unique_ptr<ceres::Problem> problem;
  solve(cov, &cal, &summary, &problem);
  if (!summary.IsSolutionUsable() || summary.termination_type == ceres::NO_CONVERGENCE) {
    return Status(StatusCode::kNotConverged,
                  data.source + ": the nonlinear fit did not converge (" +
                      TerminationName(summary.termination_type) + "): " + summary.message);
  }

  // With angle noise the observation covariance depends on the parameters:
  // evaluate it again at the solution, and solve once more if it moved.
  if (options.noise.angle_sigma_arcsec > 0.0 && !from_residuals) {
    auto again = ComputeObservationNoise(data, cal, options.noise);
    if (!again.ok()) return again.status();
    cov = again->cov;
    solve(cov, &cal, &summary, &problem);
    if (!summary.IsSolutionUsable() || summary.termination_type == ceres::NO_CONVERGENCE) {
      return Status(StatusCode::kNotConverged,
                    data.source + ": the nonlinear fit did not converge (" +
                        TerminationName(summary.termination_type) + "): " + summary.message);
    }
  }

  // Covariance from Ceres, over the free parameters.
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.num_threads = 1;
  ceres::Covariance covariance(co);
  std::vector<const double*> blocks;
  for (int b = 0; b < kNumBlocks; ++b) {
    const Block block = static_cast<Block>(b);
    if (!problem->IsParameterBlockConstant(cal.BlockData(block))) blocks.push_back(cal.BlockData(block));
  }
  std::vector<std::pair<const double*, const double*>> pairs;
  for (size_t i = 0; i < blocks.size(); ++i)
    for (size_t j = i; j < blocks.size(); ++j) pairs.push_back({blocks[i], blocks[j]});
  if (!covariance.Compute(pairs, problem.get())) {
    return Status(StatusCode::kNotConverged,
                  data.source + ": Ceres could not compute the covariance (rank-deficient at the "
                                "solution)");
  }
  const int p = static_cast<int>(free.size());
  out.cov_estimated.resize(p, p);
  for (int a = 0; a < p; ++a) {
    for (int b = 0; b < p; ++b) {
      const Block ba = BlockOf(free[a]), bb = BlockOf(free[b]);
      const int na = BlockSize(ba), nb = BlockSize(bb);
      std::vector<double> m(na * nb);
      covariance.GetCovarianceBlock(cal.BlockData(ba), cal.BlockData(bb), m.data());
      out.cov_estimated(a, b) = m[IndexInBlock(free[a]) * nb + IndexInBlock(free[b])];
    }
  }
  out.cov_estimated = 0.5 * (out.cov_estimated + out.cov_estimated.transpose());

  // Prediction from the design and the noise model alone.
  {
    auto pred_noise = from_residuals ? noise : ComputeObservationNoise(data, cal, options.noise);
    std::vector<Eigen::Matrix3d> pc = from_residuals ? cov : pred_noise->cov;
    const Eigen::MatrixXd j = WhitenedJacobian(positions, pc, cal, free);
    out.cov_predicted = (j.transpose() * j).inverse();
  }
  for (int a = 0; a < p; ++a) {
    const double se = std::sqrt(out.cov_estimated(a, a)), sp = std::sqrt(out.cov_predicted(a, a));
    if (sp > 0.0) out.sigma_rel_diff = std::max(out.sigma_rel_diff, std::abs(se / sp - 1.0));
  }

  out.model = "full";
  out.output_unit = options.output_unit;
  out.nominal_scale = options.nominal_scale;
  out.calibration = cal;
  out.estimated = free;
  out.K = KFromCalibration(cal);
  out.K_inv = out.K.inverse();
  out.solver.used = true;
  out.solver.termination = TerminationName(summary.termination_type);
  out.solver.message = summary.message;
  out.solver.iterations = static_cast<int>(summary.iterations.size()) - 1;
  out.solver.initial_cost = summary.initial_cost;
  out.solver.final_cost = summary.final_cost;

  // Residuals, studentised by their own covariance Sigma_k - J_k C J_k^T.
  const Eigen::MatrixXd jw = WhitenedJacobian(positions, cov, cal, free);
  double chi2 = 0.0;
  Eigen::Vector3d ss = Eigen::Vector3d::Zero();
  for (int k = 0; k < n; ++k) {
    const PositionData& d = data.positions[k];
    const Eigen::Vector3d r = d.mean - PredictOutput(cal, d.tilt_deg, d.rotary_deg);
    const Eigen::Matrix3d w = SqrtInformation(cov[k]);
    chi2 += (w * r).squaredNorm();
    ss += r.cwiseProduct(r);
    // Whitened hat matrix block: H_kk = J_k (J^T J)^-1 J_k^T.
    const Eigen::MatrixXd jk = jw.middleRows(3 * k, 3);
    const Eigen::Matrix3d hkk = jk * out.cov_predicted * jk.transpose();
    const Eigen::Matrix3d l = w.inverse();
    const Eigen::Matrix3d rc = cov[k] - l * hkk * l.transpose();
    PositionResidual pr;
    pr.label = d.label;
    pr.tilt_deg = d.tilt_deg;
    pr.rotary_deg = d.rotary_deg;
    pr.count = d.count;
    pr.residual = r;
    for (int i = 0; i < 3; ++i) pr.normalized[i] = rc(i, i) > 1e-30 * cov[k](i, i) ? r[i] / std::sqrt(rc(i, i)) : 0.0;
    pr.norm = pr.normalized.norm();
    pr.outlier = pr.norm > options.robust.outlier_threshold;
    out.residuals.push_back(pr);
  }
  out.fit.positions = n;
  out.fit.samples = data.total_samples;
  out.fit.dof = dof;
  out.fit.rms = (ss / n).cwiseSqrt();
  out.fit.noise_sigma = linear->fit.noise_sigma;
  out.fit.chi2 = chi2;
  out.fit.p_value = dof > 0 ? Chi2SurvivalFunction(chi2, dof) : 1.0;
  out.fit.sigma_source = from_residuals ? "residuals" : "scatter";

  for (const auto& w : DatasetWarnings(data)) out.warnings.push_back(w);
  if (!from_residuals && dof > 0 && out.fit.p_value < 1e-3) {
    out.warnings.push_back("chi2 = " + FormatDouble(chi2) + " for " + std::to_string(dof) +
                           " dof (p = " + FormatDouble(out.fit.p_value) +
                           "): the residuals exceed the noise model; the model or the noise "
                           "model does not fit the data");
  }
  if (out.sigma_rel_diff > 0.05) {
    out.warnings.push_back("reported and predicted sigmas differ by up to " +
                           FormatDouble(std::round(out.sigma_rel_diff * 1000) / 10) +
                           "%: the noise model or the data is wrong");
  }
  for (const auto& r : out.residuals) {
    if (r.outlier) {
      out.warnings.push_back("position '" + r.label + "' is an outlier: studentised residual " +
                             FormatDouble(std::round(r.norm * 100) / 100) + " sigma");
    }
  }
  return out;
}

}  // namespace abical
