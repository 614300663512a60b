// The joint thermal fit. Together with fit.cc and jacobian.cc, the only
// translation unit that instantiates Ceres' automatic differentiation.
#include "estimation/thermal.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <numeric>

#include <ceres/ceres.h>
#include <Eigen/Dense>

#include "abical/model.h"
#include "estimation/conclude.h"
#include "estimation/linear_fit.h"
#include "estimation/misfit.h"
#include "estimation/problem.h"
#include "estimation/setup.h"
#include "estimation/thermal_checks.h"
#include "model/observability.h"
#include "noise/observation_noise.h"
#include "util/io_util.h"
#include "util/stats.h"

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
    for (int b = 0; b < kNumStaticBlocks; ++b) p.push_back(base.BlockData(static_cast<Block>(b)));
    for (auto& c : coeffs)
      if (!c.empty()) p.push_back(c.data());
    return p;
  }
  std::vector<int> Sizes() const {
    std::vector<int> s;
    for (int b = 0; b < kNumStaticBlocks; ++b) s.push_back(BlockSize(static_cast<Block>(b)));
    for (const auto& c : coeffs)
      if (!c.empty()) s.push_back(static_cast<int>(c.size()));
    return s;
  }
  // Block number and index of a coefficient.
  std::pair<int, int> Locate(const ThermalTerm& t) const {
    const int g = static_cast<int>(BlockOf(t.param_id));
    int block = kNumStaticBlocks;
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
  ThermalPositionCost(double tilt_rad, double rotary_rad, double dt_c, const ThermalOrders& orders,
                      const Eigen::Vector3d& mean, const Eigen::Matrix3d& sqrt_info)
      : tilt_rad(tilt_rad),
        rotary_rad(rotary_rad),
        dt_c(dt_c),
        orders(orders),
        mean(mean),
        sqrt_info(sqrt_info) {}

  template <typename T>
  bool operator()(T const* const* p, T* residual) const {
    std::array<T, 3> bias, scale, k2;
    std::array<T, 6> mis;
    T* at[kNumThermalGroups] = {bias.data(), scale.data(), mis.data(), k2.data()};
    const T dt(dt_c);
    int next = kNumStaticBlocks;
    for (int g = 0; g < kNumThermalGroups; ++g) {
      const Block b = static_cast<Block>(g);
      const int n = orders.Of(b);
      ThermalPolynomial(p[g], n > 0 ? p[next++] : p[g], BlockSize(b), n, dt, at[g]);
    }
    const Vec3<T> v = PredictOutput(bias.data(), scale.data(), mis.data(), k2.data(),
                                    p[static_cast<int>(Block::kTable)], T(tilt_rad), T(rotary_rad));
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
                              const std::vector<ThermalColumn>& cols) {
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

// The joint Jacobian's rank over `cols` at the start: refuses what the
// positions and temperatures cannot separate.
Status CheckJointRank(const Dataset& data, const std::vector<Observation>& obs,
                      const std::vector<Eigen::Matrix3d>& cov, ThermalBlocks& blocks,
                      const std::vector<ThermalColumn>& cols) {
  std::vector<int> ids(cols.size());
  std::iota(ids.begin(), ids.end(), 0);  // column numbers, named by DescribeNull
  const RankAnalysis ra = AnalyzeRank(JointJacobian(obs, cov, blocks, cols), ids);
  if (ra.FullRank()) return Status::Ok();
  std::vector<std::string> m;
  for (const NullDirection& d : ra.null_directions)
    m.push_back(data.source + ": these positions and temperatures cannot separate " +
                DescribeNull(d, cols));
  return Unobservable(JoinLines(m));
}

// What the thermal fit estimates and from where, before the solve.
struct ThermalSetup {
  std::vector<ThermalPlateau> plateaus;
  double t_ref = 0.0;
  ThermalBlocks blocks{ThermalOrders{}};
  std::vector<Observation> obs;
  std::vector<Eigen::Matrix3d> cov;
  Eigen::Vector3d sample_sigma = Eigen::Vector3d::Zero();
  bool from_residuals = false;
  const char* sigma_source = "scatter";
  ObservabilityCheck check;
  std::vector<ThermalColumn> cols;
  int dof = 0;
  CalibrationResult out;  // held parameters and their warnings so far
};

Status SetUpThermal(const Dataset& data, const ThermalFitOptions& options, ThermalSetup* s) {
  const FullFitOptions& fo = options.base;
  const ThermalOptions& to = options.thermal;
  const ThermalOrders& orders = to.orders;
  if (Status st = CheckOrders(data, fo, orders); !st.ok()) return st;

  // Observability in temperature: order n needs n + 1 distinct plateaus.
  auto plateaus = FindPlateaus(data, to.plateau_tolerance_c);
  if (!plateaus.ok()) return plateaus.status();
  const int num_plateaus = static_cast<int>(plateaus->size());
  if (Status st = RefuseFewPlateaus(data, orders, *plateaus, to.plateau_tolerance_c); !st.ok())
    return st;
  s->plateaus = *plateaus;
  double& t_ref = s->t_ref;
  t_ref = to.t_ref_c;
  if (!std::isfinite(t_ref)) {
    t_ref = 0.0;
    for (const ThermalPlateau& p : *plateaus) t_ref += p.temp_c / num_plateaus;
  }

  // The start: the isothermal linear solution, coefficients zero.
  // Named (as `requested` below): it lives as long as before, so that the
  // heap, and with it Ceres' order of the parameter blocks, is the same.
  const LinearFitOptions lo = estimation::LinearStartOptions(fo);
  auto linear = FitLinear(data, lo);
  if (!linear.ok()) return linear.status();
  s->blocks = ThermalBlocks(orders);
  ThermalBlocks& blocks = s->blocks;
  blocks.base = linear->calibration;
  for (const auto& [id, v] : fo.held) blocks.base.Set(id, v);

  const int n = static_cast<int>(data.positions.size());
  std::vector<Position> positions;
  std::vector<Observation>& obs = s->obs;
  for (const PositionData& p : data.positions) {
    positions.push_back({p.tilt_deg, p.rotary_deg});
    obs.push_back(
        {p.tilt_deg * kDegToRad, p.rotary_deg * kDegToRad, p.temp_mean_c - t_ref, p.mean});
  }
  auto noise = ComputeObservationNoise(data, blocks.base, fo.noise);
  if (!noise.ok()) return noise.status();
  s->cov = noise->cov;
  s->sample_sigma = noise->sample_sigma;
  s->from_residuals = noise->from_residuals;
  s->sigma_source = noise->SigmaSource();
  const std::vector<Eigen::Matrix3d>& cov = s->cov;
  const bool from_residuals = s->from_residuals;

  // Which order-0 parameters the positions separate (as the isothermal fit).
  const std::vector<ParamId> requested = estimation::RequestedParams(fo);
  s->check = CheckObservability(positions, cov, blocks.base, requested);
  const ObservabilityCheck& check = s->check;
  if (Status st =
          HoldOrRefuse(check, fo.hold_unobservable, fo.held, blocks.base, data.source, &s->out);
      !st.ok()) {
    return st;
  }
  if (Status st = RefuseHeldThermalK2(check, orders, data.source); !st.ok()) return st;
  const std::vector<ParamId>& free = check.free;

  // The joint columns: free order-0 parameters, then every coefficient.
  std::vector<ThermalColumn>& cols = s->cols;
  for (ParamId id : free)
    cols.push_back({static_cast<int>(BlockOf(id)), IndexInBlock(id), ParamName(id)});
  const std::vector<ThermalTerm> terms = ThermalTermsFor(orders);
  for (const ThermalTerm& t : terms) {
    auto [b, i] = blocks.Locate(t);
    cols.push_back({b, i, ThermalTermName(t.param_id, t.power)});
  }
  const int p = static_cast<int>(cols.size());
  s->dof = 3 * n - p;
  const int dof = s->dof;
  if (dof < 0 || (from_residuals && dof == 0)) {
    return InvalidInput(data.source + ": " + std::to_string(p) + " parameters from " +
                        std::to_string(3 * n) + " measurements" +
                        (dof == 0 ? ": no degrees of freedom left for the uncertainty" : ""));
  }
  if (Status st = CheckJointRank(data, obs, cov, blocks, cols); !st.ok()) return st;
  return Status::Ok();
}

// noise.misfit for the thermal fit (estimation/misfit.h): it estimates no
// variance component, so when chi2 rejects the given noise model (at
// noise.misfit_p) both `estimate` and `scale` multiply the covariance by
// chi2 / dof (never sigma that chi2 rejects); `none` only warns. Single-row
// positions take their sigma from the residuals: nothing to do.
const estimation::MisfitKind& ThermalMisfitKind() {
  static const estimation::MisfitKind kind = [] {
    estimation::MisfitKind k;
    k.no_component = "the thermal fit estimates no misfit component";
    return k;
  }();
  return kind;
}

void ThermalMisfit(const FullFitOptions& fo, bool from_residuals, int dof, double chi2,
                   FitInfo* fit) {
  estimation::MisfitInput in;
  in.noise = &fo.noise;
  in.skip = from_residuals || dof <= 0;
  in.dof = dof;
  in.chi2_given = [chi2] { return chi2; };
  // Without a component nothing is solved again: ResolveMisfit cannot fail.
  (void)estimation::ResolveMisfit(ThermalMisfitKind(), in, nullptr, nullptr, "", fit);
}

// The observation covariance depends on the solution: with single-row
// positions through the residuals, with angle noise through the parameters
// at each position's temperature. Evaluated there, and solved once more.
template <typename ResidualOf>
Status RefineThermalNoise(const Dataset& data, const FullFitOptions& fo, const ThermalSetup& s,
                          const ResidualOf& residual_of, estimation::Problem* problem,
                          std::vector<Eigen::Matrix3d>* cov) {
  const int n = static_cast<int>(data.positions.size());
  if (s.from_residuals) {
    // Single-row positions: per-axis sigma from the residuals, then again.
    Eigen::Vector3d ss = Eigen::Vector3d::Zero();
    for (int k = 0; k < n; ++k) ss += residual_of(k).cwiseAbs2();
    const Eigen::Vector3d var = ss / (static_cast<double>(s.dof) / 3.0);
    for (int k = 0; k < n; ++k) (*cov)[k] = var.asDiagonal();
    return problem->Refine();
  }
  if (fo.noise.angle_sigma_arcsec > 0.0) {
    // The angle part of Sigma_k depends on the parameters at T_k.
    const ThermalCalibration th = s.blocks.Thermal(s.t_ref);
    for (int k = 0; k < n; ++k) {
      Dataset one;
      one.source = data.source;
      one.positions = {data.positions[k]};
      auto again =
          ComputeObservationNoise(one, th.At(s.blocks.base, s.obs[k].dt_c + s.t_ref), fo.noise);
      if (!again.ok()) return again.status();
      (*cov)[k] = again->cov[0];
    }
    return problem->Refine();
  }
  return Status::Ok();
}

Expected<CalibrationResult> SolveThermal(const Dataset& data, const ThermalFitOptions& options,
                                         ThermalSetup* s) {
  const FullFitOptions& fo = options.base;
  const ThermalOptions& to = options.thermal;
  ThermalBlocks& blocks = s->blocks;
  const std::vector<Observation>& obs = s->obs;
  std::vector<Eigen::Matrix3d>& cov = s->cov;
  const std::vector<ParamId>& free = s->check.free;
  const std::vector<ThermalColumn>& cols = s->cols;
  const double t_ref = s->t_ref;
  const bool from_residuals = s->from_residuals;
  const int n = static_cast<int>(data.positions.size());
  const int dof = s->dof;
  CalibrationResult out = s->out;

  // The layout: the five model.h blocks (what is not estimated held), then
  // one free block per group of order > 0; columns as `cols`.
  estimation::Layout layout;
  estimation::AddCalibrationBlocks(&blocks.base, kNumStaticBlocks, free, &layout);
  {
    const std::vector<double*> ptrs = blocks.Pointers();
    const std::vector<int> sizes = blocks.Sizes();
    for (size_t b = kNumStaticBlocks; b < ptrs.size(); ++b)
      layout.blocks.push_back({ptrs[b], sizes[b], {}});
    for (size_t c = free.size(); c < cols.size(); ++c)
      layout.free.push_back({cols[c].block, cols[c].index});
  }
  estimation::Problem problem(data.source, "thermal fit", layout, n,
                              [&](int k) {
                                return ThermalPositionCost::Create(
                                    obs[k].tilt_rad, obs[k].rotary_rad, obs[k].dt_c, blocks,
                                    obs[k].mean, SqrtInformationOf(cov[k]));
                              },
                              {fo.robust.loss, fo.robust.loss_scale, fo.max_iterations});
  auto residual_of = [&](int k) -> Eigen::Vector3d {
    const PositionData& d = data.positions[k];
    const Calibration at = blocks.Thermal(t_ref).At(blocks.base, d.temp_mean_c);
    return d.mean - PredictOutput(at, d.tilt_deg, d.rotary_deg);
  };

  if (Status st = problem.SolveFromStart(); !st.ok()) return st;
  if (Status st = RefineThermalNoise(data, fo, *s, residual_of, &problem, &cov); !st.ok())
    return st;

  // The tail (estimation/conclude.h): joint covariances over every column,
  // the order-0 ones into the result, the joint ones into out.thermal.
  estimation::Tail t;
  t.problem = &problem;
  t.source = data.source;
  t.covariance_first = true;
  t.evaluate = [&](estimation::Tail* at) {
    at->jw = JointJacobian(obs, cov, blocks, cols);
    at->resid.resize(n);
    at->w.resize(n);
    at->whitened_sq.resize(n);
    for (int k = 0; k < n; ++k) {
      at->resid[k] = residual_of(k);
      at->w[k] = SqrtInformationOf(cov[k]);
      at->whitened_sq[k] = (at->w[k] * at->resid[k]).squaredNorm();
    }
    ThermalMisfit(fo, from_residuals, dof, at->whitened_sq.sum(), &out.fit);
  };
  out.output_unit = fo.output_unit;
  out.nominal_scale = fo.nominal_scale;
  t.model = "thermal";
  t.calibration = &blocks.base;
  t.estimated = free;
  t.result_columns = static_cast<int>(free.size());
  t.positions = &data.positions;
  t.cov = &cov;
  t.outlier_threshold = fo.robust.outlier_threshold;
  t.samples = data.total_samples;
  t.dof = dof;
  t.sigma_source = s->sigma_source;
  t.noise_sigma = from_residuals ? Eigen::Vector3d(cov[0].diagonal().cwiseSqrt()) : s->sample_sigma;
  t.before = DatasetWarnings(data);
  t.misfit = &ThermalMisfitKind();
  t.after = DriftWarnings(data, to);
  t.chi2_hint = "the thermal orders or the noise model do not fit the data";
  auto joint = estimation::Conclude(std::move(t), &out);
  if (!joint.ok()) return joint.status();
  out.thermal = blocks.Thermal(t_ref);
  out.thermal.cov_estimated = joint->estimated;
  out.thermal.cov_predicted = joint->predicted;
  out.thermal.plateaus = s->plateaus;
  return out;
}
}  // namespace

Expected<CalibrationResult> FitThermal(const Dataset& data, const ThermalFitOptions& options) {
  if (options.base.drift) {
    return InvalidInput(data.source +
                        ": the thermal fit fits no linear bias drift (model.drift: bias)");
  }
  ThermalSetup setup;
  if (Status s = SetUpThermal(data, options, &setup); !s.ok()) return s;
  return SolveThermal(data, options, &setup);
}

}  // namespace abical
