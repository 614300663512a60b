// The joint thermal fit. Together with fit.cc and jacobian.cc, the only
// translation unit that instantiates Ceres' automatic differentiation.
#include "abical/thermal.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <numeric>

#include <ceres/ceres.h>
#include <Eigen/Dense>

#include "abical/io_util.h"
#include "abical/linear_fit.h"
#include "abical/model.h"
#include "abical/noise.h"
#include "abical/observability.h"
#include "abical/stats.h"
#include "ceres_util.h"

namespace abical {
namespace {

// Derivative stride of the dynamic AutoDiff (blocks of 3 and 6 values).
constexpr int kStride = 6;

// The unknowns of the joint problem, as Ceres parameter blocks: the five
// model.h blocks, then one coefficient block per group of order n > 0, of
// size n * BlockSize(g), laid out as ThermalTermsFor (power, then index).
struct ThermalBlocks {
  Calibration base;
  ThermalOrders orders;
  std::array<std::vector<double>, kNumThermalGroups> coeffs;

  explicit ThermalBlocks(const ThermalOrders& o) : orders(o) {
    for (int g = 0; g < kNumThermalGroups; ++g) {
      const Block b = static_cast<Block>(g);
      coeffs[g].assign(o.Of(b) * BlockSize(b), 0.0);
    }
  }
  // In the cost function's order.
  std::vector<double*> Pointers() {
    std::vector<double*> p;
    for (int b = 0; b < kNumBlocks; ++b) p.push_back(base.BlockData(static_cast<Block>(b)));
    for (auto& c : coeffs)
      if (!c.empty()) p.push_back(c.data());
    return p;
  }
  std::vector<int> Sizes() const {
    std::vector<int> s;
    for (int b = 0; b < kNumBlocks; ++b) s.push_back(BlockSize(static_cast<Block>(b)));
    for (const auto& c : coeffs)
      if (!c.empty()) s.push_back(static_cast<int>(c.size()));
    return s;
  }
  // Block number and index of a coefficient.
  std::pair<int, int> Locate(const ThermalTerm& t) const {
    const int g = static_cast<int>(BlockOf(t.param_id));
    int block = kNumBlocks;
    for (int h = 0; h < g; ++h) block += coeffs[h].empty() ? 0 : 1;
    return {block, (t.power - 1) * BlockSize(BlockOf(t.param_id)) + IndexInBlock(t.param_id)};
  }
  ThermalCalibration Thermal(double t_ref_c) const {
    ThermalCalibration t;
    t.t_ref_c = t_ref_c;
    t.orders = orders;
    t.terms = ThermalTermsFor(orders);
    for (ThermalTerm& term : t.terms) {
      const int g = static_cast<int>(BlockOf(term.param_id));
      term.value = coeffs[g][(term.power - 1) * BlockSize(BlockOf(term.param_id)) +
                             IndexInBlock(term.param_id)];
    }
    return t;
  }
};

// r_k = L_k^-1 (PredictOutput(p(T_k), table; theta_k, psi_k) - vbar_k),
// p(T_k) = p_0 + sum_j p_tj (T_k - T_ref)^j for each group (ThermalPolynomial).
struct ThermalPositionCost {
  ThermalPositionCost(double tilt_rad, double rotary_rad, double dt_c,
                      const ThermalOrders& orders, const Eigen::Vector3d& mean,
                      const Eigen::Matrix3d& sqrt_info)
      : tilt_rad(tilt_rad), rotary_rad(rotary_rad), dt_c(dt_c), orders(orders), mean(mean),
        sqrt_info(sqrt_info) {}

  template <typename T>
  bool operator()(T const* const* p, T* residual) const {
    std::array<T, 3> bias, scale, k2;
    std::array<T, 6> mis;
    T* at[kNumThermalGroups] = {bias.data(), scale.data(), mis.data(), k2.data()};
    const T dt(dt_c);
    int next = kNumBlocks;
    for (int g = 0; g < kNumThermalGroups; ++g) {
      const Block b = static_cast<Block>(g);
      const int n = orders.Of(b);
      ThermalPolynomial(p[g], n > 0 ? p[next++] : p[g], BlockSize(b), n, dt, at[g]);
    }
    const Vec3<T> v = PredictOutput(bias.data(), scale.data(), mis.data(), k2.data(),
                                    p[static_cast<int>(Block::kTable)], T(tilt_rad),
                                    T(rotary_rad));
    Eigen::Map<Vec3<T>> r(residual);
    r = sqrt_info.cast<T>() * (v - mean.cast<T>());
    return true;
  }

  static ceres::CostFunction* Create(double tilt_rad, double rotary_rad, double dt_c,
                                     const ThermalBlocks& blocks, const Eigen::Vector3d& mean,
                                     const Eigen::Matrix3d& sqrt_info) {
    auto* f = new ceres::DynamicAutoDiffCostFunction<ThermalPositionCost, kStride>(
        new ThermalPositionCost(tilt_rad, rotary_rad, dt_c, blocks.orders, mean, sqrt_info));
    for (int size : blocks.Sizes()) f->AddParameterBlock(size);
    f->SetNumResiduals(3);
    return f;
  }

  const double tilt_rad;
  const double rotary_rad;
  const double dt_c;
  const ThermalOrders orders;
  const Eigen::Vector3d mean;
  const Eigen::Matrix3d sqrt_info;
};

// One column of the joint Jacobian / covariance: a parameter in a block.
struct Column {
  int block = 0;
  int index = 0;
  std::string name;
};

// The noise model's covariances are positive definite by construction.
Eigen::Matrix3d SqrtInformationOf(const Eigen::Matrix3d& cov) {
  Eigen::Matrix3d w = Eigen::Matrix3d::Zero();
  SqrtInformation(cov, &w);
  return w;
}

// The positions' data as the cost function needs it.
struct Observation {
  double tilt_rad, rotary_rad, dt_c;
  Eigen::Vector3d mean;
};

// The whitened joint Jacobian over `cols` (3 rows per position), from the
// cost function itself.
Eigen::MatrixXd JointJacobian(const std::vector<Observation>& obs,
                              const std::vector<Eigen::Matrix3d>& cov, ThermalBlocks& blocks,
                              const std::vector<Column>& cols) {
  std::vector<double*> ptrs = blocks.Pointers();
  const std::vector<int> sizes = blocks.Sizes();
  Eigen::MatrixXd j(3 * obs.size(), cols.size());
  std::vector<std::vector<double>> jac(sizes.size());
  std::vector<double*> jac_ptrs;
  for (size_t b = 0; b < sizes.size(); ++b) {
    jac[b].resize(3 * sizes[b]);
    jac_ptrs.push_back(jac[b].data());
  }
  for (size_t k = 0; k < obs.size(); ++k) {
    std::unique_ptr<ceres::CostFunction> f(
        ThermalPositionCost::Create(obs[k].tilt_rad, obs[k].rotary_rad, obs[k].dt_c, blocks,
                                    obs[k].mean, SqrtInformationOf(cov[k])));
    double r[3];
    f->Evaluate(ptrs.data(), r, jac_ptrs.data());
    for (size_t c = 0; c < cols.size(); ++c) {
      const int size = sizes[cols[c].block];
      for (int row = 0; row < 3; ++row)
        j(3 * k + row, c) = jac[cols[c].block][row * size + cols[c].index];
    }
  }
  return j;
}

std::string DescribeNull(const NullDirection& d, const std::vector<Column>& cols) {
  std::string s;
  for (const auto& [c, w] : d.components) {
    if (std::abs(w) < 0.05) continue;
    char buf[32];
    std::snprintf(buf, sizeof buf, " %+.2f", w);
    s += (s.empty() ? "" : ", ") + cols[c].name + buf;
  }
  return s;
}

}  // namespace

ThermalFitOptions ThermalFitOptionsFromConfig(const Config& c) {
  ThermalFitOptions o;
  o.base.noise = c.noise;
  o.base.turntable = c.model.turntable;
  o.base.nonlinearity = c.model.nonlinearity;
  o.base.hold_unobservable = c.model.hold_unobservable;
  o.base.held = c.model.held;
  o.base.robust = c.robust;
  o.base.output_unit = c.sensor.output_unit;
  o.base.nominal_scale = c.sensor.nominal_scale;
  o.thermal = c.thermal;
  return o;
}

Expected<std::vector<ThermalPlateau>> FindPlateaus(const Dataset& data, double tolerance_c,
                                                   std::vector<int>* plateau_of) {
  const int n = static_cast<int>(data.positions.size());
  for (const PositionData& p : data.positions) {
    if (!std::isfinite(p.temp_mean_c)) {
      return InvalidInput(data.source + ":" + std::to_string(p.first_line) + ": position '" +
                          p.label +
                          "' has no temp_c: a thermal fit needs the temperature of every "
                          "position (a temp_c column)");
    }
  }
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return data.positions[a].temp_mean_c < data.positions[b].temp_mean_c;
  });
  std::vector<ThermalPlateau> plateaus;
  std::vector<int> of(n, 0);
  double last = -INFINITY;
  for (int k : order) {
    const PositionData& p = data.positions[k];
    if (plateaus.empty() || p.temp_mean_c - last > tolerance_c) plateaus.push_back({});
    ThermalPlateau& pl = plateaus.back();
    pl.temp_c += p.temp_mean_c;
    ++pl.positions;
    pl.max_drift_c = std::max(pl.max_drift_c, p.temp_max_c - p.temp_min_c);
    of[k] = static_cast<int>(plateaus.size()) - 1;
    last = p.temp_mean_c;
  }
  for (ThermalPlateau& pl : plateaus) pl.temp_c /= pl.positions;
  if (plateau_of) *plateau_of = of;
  return plateaus;
}

Expected<CalibrationResult> FitThermal(const Dataset& data, const ThermalFitOptions& options) {
  const FullFitOptions& fo = options.base;
  const ThermalOptions& to = options.thermal;
  const ThermalOrders& orders = to.orders;
  if (!orders.Any()) {
    return InvalidInput(data.source + ": a thermal fit needs at least one group of order >= 1 "
                                      "(thermal.bias/scale/mis/k2 or --thermal bias:1,...)");
  }
  if (orders.Max() > kMaxThermalOrder) {
    return InvalidInput("thermal orders must be 0.." + std::to_string(kMaxThermalOrder));
  }
  if (orders.k2 > 0 && !fo.nonlinearity) {
    return InvalidInput(data.source + ": thermal k2 terms need k2 estimated "
                                      "(model.nonlinearity / --nonlinearity)");
  }

  // Observability in temperature: order n needs n + 1 distinct plateaus.
  auto plateaus = FindPlateaus(data, to.plateau_tolerance_c);
  if (!plateaus.ok()) return plateaus.status();
  const int num_plateaus = static_cast<int>(plateaus->size());
  {
    std::string temps;
    for (const ThermalPlateau& p : *plateaus)
      temps += (temps.empty() ? "" : ", ") + FormatDouble(std::round(p.temp_c * 10) / 10);
    std::vector<std::string> refusals;
    for (auto [name, n] : {std::pair{"bias", orders.bias}, std::pair{"scale", orders.scale},
                           std::pair{"mis", orders.mis}, std::pair{"k2", orders.k2}}) {
      if (n + 1 > num_plateaus) {
        refusals.push_back(
            data.source + ": thermal " + name + " order " + std::to_string(n) + " needs " +
            std::to_string(n + 1) + " distinct temperature plateaus, the data has " +
            std::to_string(num_plateaus) + " (" + temps + " degC, plateaus closer than " +
            FormatDouble(to.plateau_tolerance_c) +
            " degC merged): lower the order (--thermal) or add plateaus");
      }
    }
    if (!refusals.empty()) return Unobservable(JoinLines(refusals));
  }
  double t_ref = to.t_ref_c;
  if (!std::isfinite(t_ref)) {
    t_ref = 0.0;
    for (const ThermalPlateau& p : *plateaus) t_ref += p.temp_c / num_plateaus;
  }

  // The start: the isothermal linear solution, coefficients zero.
  LinearFitOptions lo;
  lo.noise = fo.noise;
  lo.outlier_threshold = fo.robust.outlier_threshold;
  lo.output_unit = fo.output_unit;
  lo.nominal_scale = fo.nominal_scale;
  auto linear = FitLinear(data, lo);
  if (!linear.ok()) return linear.status();
  ThermalBlocks blocks(orders);
  blocks.base = linear->calibration;
  for (const auto& [id, v] : fo.held) blocks.base.Set(id, v);

  const int n = static_cast<int>(data.positions.size());
  std::vector<Position> positions;
  std::vector<Observation> obs;
  for (const PositionData& p : data.positions) {
    positions.push_back({p.tilt_deg, p.rotary_deg});
    obs.push_back({p.tilt_deg * kDegToRad, p.rotary_deg * kDegToRad, p.temp_mean_c - t_ref,
                   p.mean});
  }
  auto noise = ComputeObservationNoise(data, blocks.base, fo.noise);
  if (!noise.ok()) return noise.status();
  std::vector<Eigen::Matrix3d> cov = noise->cov;
  const bool from_residuals = noise->from_residuals;

  // Which order-0 parameters the positions separate (as the isothermal fit).
  std::vector<int> requested;
  for (int id = 0; id < kNumTriadLinear; ++id) requested.push_back(id);
  if (fo.nonlinearity)
    for (int id : {pid::kK2X, pid::kK2Y, pid::kK2Z}) requested.push_back(id);
  for (int id : fo.turntable) requested.push_back(id);
  ObservabilityCheck check = CheckObservability(positions, cov, blocks.base, requested);
  CalibrationResult out;
  if (Status s = HoldOrRefuse(check, fo.hold_unobservable, fo.held, blocks.base, data.source, &out);
      !s.ok()) {
    return s;
  }
  for (size_t i = 0; i < check.unobservable.size(); ++i) {
    if (BlockOf(check.unobservable[i]) == Block::kK2 && orders.k2 > 0) {
      return Unobservable(data.source + ": " + check.messages[i] +
                          "; its thermal terms (thermal.k2) cannot be estimated either");
    }
  }
  const std::vector<int>& free = check.free;

  // The joint columns: free order-0 parameters, then every coefficient.
  std::vector<Column> cols;
  for (int id : free)
    cols.push_back({static_cast<int>(BlockOf(id)), IndexInBlock(id), ParamName(id)});
  const std::vector<ThermalTerm> terms = ThermalTermsFor(orders);
  for (const ThermalTerm& t : terms) {
    auto [b, i] = blocks.Locate(t);
    cols.push_back({b, i, ThermalTermName(t.param_id, t.power)});
  }
  const int p = static_cast<int>(cols.size());
  const int dof = 3 * n - p;
  if (dof < 0 || (from_residuals && dof == 0)) {
    return InvalidInput(data.source + ": " + std::to_string(p) + " parameters from " +
                        std::to_string(3 * n) + " measurements" +
                        (dof == 0 ? ": no degrees of freedom left for the uncertainty" : ""));
  }
  {
    std::vector<int> ids(p);
    std::iota(ids.begin(), ids.end(), 0);  // column numbers, named by DescribeNull
    const RankAnalysis ra = AnalyzeRank(JointJacobian(obs, cov, blocks, cols), ids);
    if (!ra.FullRank()) {
      std::vector<std::string> m;
      for (const NullDirection& d : ra.null_directions)
        m.push_back(data.source + ": these positions and temperatures cannot separate " +
                    DescribeNull(d, cols));
      return Unobservable(JoinLines(m));
    }
  }

  auto solve = [&](ceres::Solver::Summary* summary, std::unique_ptr<ceres::Problem>* keep) {
    auto problem = std::make_unique<ceres::Problem>();
    const std::vector<double*> ptrs = blocks.Pointers();
    for (int k = 0; k < n; ++k) {
      problem->AddResidualBlock(
          ThermalPositionCost::Create(obs[k].tilt_rad, obs[k].rotary_rad, obs[k].dt_c, blocks,
                                      obs[k].mean, SqrtInformationOf(cov[k])),
          ceres_util::MakeLoss(fo.robust.loss, fo.robust.loss_scale).release(), ptrs);
    }
    for (int b = 0; b < kNumBlocks; ++b) {
      ceres_util::HoldAllBut(problem.get(), static_cast<Block>(b), ptrs[b], free);
    }
    const ceres::Solver::Options so =
        ceres_util::TightOptions(ceres::DENSE_QR, fo.max_iterations);
    ceres::Solve(so, problem.get(), summary);
    *keep = std::move(problem);
    return summary->IsSolutionUsable() && summary->termination_type != ceres::NO_CONVERGENCE;
  };
  auto residual_of = [&](int k) -> Eigen::Vector3d {
    const PositionData& d = data.positions[k];
    const Calibration at = blocks.Thermal(t_ref).At(blocks.base, d.temp_mean_c);
    return d.mean - PredictOutput(at, d.tilt_deg, d.rotary_deg);
  };

  ceres::Solver::Summary summary;
  std::unique_ptr<ceres::Problem> problem;
  if (!solve(&summary, &problem)) return ceres_util::NotConverged(data.source, "thermal fit", summary);
  if (from_residuals) {
    // Single-row positions: per-axis sigma from the residuals, then again.
    Eigen::Vector3d ss = Eigen::Vector3d::Zero();
    for (int k = 0; k < n; ++k) ss += residual_of(k).cwiseAbs2();
    const Eigen::Vector3d var = ss / (static_cast<double>(dof) / 3.0);
    for (int k = 0; k < n; ++k) cov[k] = var.asDiagonal();
    if (!solve(&summary, &problem)) return ceres_util::NotConverged(data.source, "thermal fit", summary);
  } else if (fo.noise.angle_sigma_arcsec > 0.0) {
    // The angle part of Sigma_k depends on the parameters at T_k.
    const ThermalCalibration th = blocks.Thermal(t_ref);
    for (int k = 0; k < n; ++k) {
      Dataset one;
      one.source = data.source;
      one.positions = {data.positions[k]};
      auto again = ComputeObservationNoise(one, th.At(blocks.base, obs[k].dt_c + t_ref), fo.noise);
      if (!again.ok()) return again.status();
      cov[k] = again->cov[0];
    }
    if (!solve(&summary, &problem)) return ceres_util::NotConverged(data.source, "thermal fit", summary);
  }

  // Joint covariance from Ceres.
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.num_threads = 1;
  ceres::Covariance covariance(co);
  const std::vector<double*> ptrs = blocks.Pointers();
  const std::vector<int> sizes = blocks.Sizes();
  std::vector<const double*> varying;
  for (double* b : ptrs)
    if (!problem->IsParameterBlockConstant(b)) varying.push_back(b);
  std::vector<std::pair<const double*, const double*>> pairs;
  for (size_t i = 0; i < varying.size(); ++i)
    for (size_t j = i; j < varying.size(); ++j) pairs.push_back({varying[i], varying[j]});
  if (!covariance.Compute(pairs, problem.get())) {
    return Status(StatusCode::kNotConverged,
                  data.source + ": Ceres could not compute the thermal covariance "
                                "(rank-deficient at the solution)");
  }
  Eigen::MatrixXd joint(p, p);
  for (int a = 0; a < p; ++a) {
    for (int b = 0; b < p; ++b) {
      const int na = sizes[cols[a].block], nb = sizes[cols[b].block];
      std::vector<double> m(na * nb);
      covariance.GetCovarianceBlock(ptrs[cols[a].block], ptrs[cols[b].block], m.data());
      joint(a, b) = m[cols[a].index * nb + cols[b].index];
    }
  }
  joint = 0.5 * (joint + joint.transpose());
  const Eigen::MatrixXd jw = JointJacobian(obs, cov, blocks, cols);
  const Eigen::MatrixXd predicted = (jw.transpose() * jw).inverse();
  const int p0 = static_cast<int>(free.size());

  out.model = "thermal";
  out.output_unit = fo.output_unit;
  out.nominal_scale = fo.nominal_scale;
  out.calibration = blocks.base;
  out.estimated = free;
  out.cov_estimated = joint.topLeftCorner(p0, p0);
  out.cov_predicted = predicted.topLeftCorner(p0, p0);
  out.thermal = blocks.Thermal(t_ref);
  out.thermal.cov_estimated = joint;
  out.thermal.cov_predicted = predicted;
  out.thermal.plateaus = *plateaus;
  for (int a = 0; a < p; ++a) {
    const double se = std::sqrt(joint(a, a)), sp = std::sqrt(predicted(a, a));
    if (sp > 0.0) out.sigma_rel_diff = std::max(out.sigma_rel_diff, std::abs(se / sp - 1.0));
  }
  out.K = KFromCalibration(out.calibration);
  out.K_inv = out.K.inverse();
  out.solver = ceres_util::SolverInfoFrom(summary);

  // Residuals, studentised by their own covariance Sigma_k - J_k C J_k^T.
  double chi2 = 0.0;
  Eigen::Vector3d ss = Eigen::Vector3d::Zero();
  for (int k = 0; k < n; ++k) {
    const PositionData& d = data.positions[k];
    const Eigen::Vector3d r = residual_of(k);
    const Eigen::Matrix3d w = SqrtInformationOf(cov[k]);
    chi2 += (w * r).squaredNorm();
    ss += r.cwiseAbs2();
    const Eigen::MatrixXd jk = jw.middleRows(3 * k, 3);
    const Eigen::Matrix3d l = w.inverse();
    const Eigen::Matrix3d rc = cov[k] - l * (jk * predicted * jk.transpose()) * l.transpose();
    PositionResidual pr;
    pr.label = d.label;
    pr.tilt_deg = d.tilt_deg;
    pr.rotary_deg = d.rotary_deg;
    pr.count = d.count;
    pr.residual = r;
    for (int i = 0; i < 3; ++i)
      pr.normalized[i] = rc(i, i) > 1e-30 * cov[k](i, i) ? r[i] / std::sqrt(rc(i, i)) : 0.0;
    pr.norm = pr.normalized.norm();
    pr.outlier = pr.norm > fo.robust.outlier_threshold;
    out.residuals.push_back(pr);
  }
  out.fit.positions = n;
  out.fit.samples = data.total_samples;
  out.fit.dof = dof;
  out.fit.rms = (ss / n).cwiseSqrt();
  out.fit.noise_sigma = from_residuals ? Eigen::Vector3d(cov[0].diagonal().cwiseSqrt())
                                       : noise->sample_sigma;
  out.fit.chi2 = chi2;
  out.fit.p_value = dof > 0 ? Chi2SurvivalFunction(chi2, dof) : 1.0;
  out.fit.sigma_source = from_residuals ? "residuals" : "scatter";

  for (const auto& w : DatasetWarnings(data)) out.warnings.push_back(w);
  for (const PositionData& d : data.positions) {
    const double drift = d.temp_max_c - d.temp_min_c;
    if (drift > to.max_drift_c) {
      out.warnings.push_back(data.source + ":" + std::to_string(d.first_line) + "-" +
                             std::to_string(d.last_line) + ": position '" + d.label +
                             "': temperature drifted " + FormatDouble(std::round(drift * 100) / 100) +
                             " degC during its dwell (limit thermal.max_drift_c = " +
                             FormatDouble(to.max_drift_c) + "); its mean is used");
    }
  }
  FinishFitDiagnostics("position", "the thermal orders or the noise model do not fit the data", &out);
  return out;
}

CalibrationResult AtTemperature(const CalibrationResult& r, double temp_c) {
  if (r.thermal.Empty()) return r;
  CalibrationResult out = r;
  const ThermalCalibration& th = r.thermal;
  const double dt = temp_c - th.t_ref_c;
  out.calibration = th.At(r.calibration, temp_c);
  const int n0 = static_cast<int>(r.estimated.size());
  const int m = static_cast<int>(th.terms.size());
  // dp(T)/d(p_0, p_tk): identity on p_0, dT^k on the coefficients.
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n0, n0 + m);
  a.leftCols(n0).setIdentity();
  for (int j = 0; j < m; ++j) {
    const int i = r.IndexOf(th.terms[j].param_id);
    if (i >= 0) a(i, n0 + j) = std::pow(dt, th.terms[j].power);
  }
  if (th.cov_estimated.rows() == n0 + m) out.cov_estimated = a * th.cov_estimated * a.transpose();
  if (th.cov_predicted.rows() == n0 + m) out.cov_predicted = a * th.cov_predicted * a.transpose();
  out.K = KFromCalibration(out.calibration);
  out.K_inv = out.K.inverse();
  out.model = "full";
  out.thermal = ThermalCalibration();
  return out;
}

}  // namespace abical
