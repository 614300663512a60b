// The full nonlinear fit. Its cost function has analytic derivatives
// (jacobian.cc); the turntable model is no longer differentiated
// automatically anywhere in the library (the tests do, to check jacobian.cc).
#include "estimation/fit.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include <ceres/ceres.h>
#include <Eigen/Dense>

#include "abical/model.h"
#include "abical/noise.h"
#include "estimation/conclude.h"
#include "estimation/diagnostics.h"
#include "estimation/linear_fit.h"
#include "estimation/misfit.h"
#include "estimation/observability_check.h"
#include "estimation/problem.h"
#include "estimation/setup.h"
#include "estimation/unit_scaling.h"
#include "model/jacobian.h"
#include "noise/observation_noise.h"
#include "util/io_util.h"
#include "util/stats.h"

namespace abical {
namespace {

// r_k = W_k (v(theta_k, psi_k; bias, scale, mis, k2, table) - vbar_k),
// W_k = L_k^-1 with Sigma_k = L_k L_k^T (lower triangular). Analytic
// derivatives (jacobian.cc, checked against automatic differentiation of the
// model's templates in tests/analytic_jacobian_test.cc).
// The sines and cosines of the angle parameters come from the problem's
// `memo` (computed once per parameter vector, not once per position), those of
// the commanded rotary angle once, here.
// The sixth block is the linear bias drift, at the position's dt_s (seconds
// from t_ref; 0 and the block held when no drift is fitted).
class PositionCost final : public ceres::SizedCostFunction<3, 3, 3, 6, 3, kNumTable, kNumDrift> {
 public:
  PositionCost(double tilt_rad, double rotary_rad, double dt_s, const Eigen::Vector3d& mean,
               const Eigen::Matrix3d& sqrt_info, AngleTrigMemo* memo)
      : tilt_rad_(tilt_rad),
        rotary_rad_(rotary_rad),
        dt_s_(dt_s),
        sin_rotary_(std::sin(rotary_rad)),
        cos_rotary_(std::cos(rotary_rad)),
        mean_(mean),
        sqrt_info_(sqrt_info),
        memo_(memo) {}

  bool Evaluate(double const* const* x, double* residual, double** jacobians) const override {
    ModelJacobian mj;
    EvaluateModelJacobian(x[0], x[1], x[3], x[4], memo_->Of(x[2], x[4]), tilt_rad_, rotary_rad_,
                          sin_rotary_, cos_rotary_, &mj);
    AddDriftJacobian(x[5], dt_s_, &mj);
    const double d[3] = {mj.value[0] - mean_[0], mj.value[1] - mean_[1], mj.value[2] - mean_[2]};
    const Eigen::Matrix3d& w = sqrt_info_;
    residual[0] = w(0, 0) * d[0];
    residual[1] = w(1, 0) * d[0] + w(1, 1) * d[1];
    residual[2] = w(2, 0) * d[0] + w(2, 1) * d[1] + w(2, 2) * d[2];
    if (jacobians == nullptr) return true;
    // W lower triangular: row i of W J is sum_{j <= i} W_ij J_j.
    static constexpr int kOffset[kNumBlocks] = {0, 3, 6, 12, 15, 24};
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

  static ceres::CostFunction* Create(double tilt_rad, double rotary_rad, double dt_s,
                                     const Eigen::Vector3d& mean, const Eigen::Matrix3d& sqrt_info,
                                     AngleTrigMemo* memo) {
    return new PositionCost(tilt_rad, rotary_rad, dt_s, mean, sqrt_info, memo);
  }

 private:
  const double tilt_rad_;
  const double rotary_rad_;
  const double dt_s_;
  const double sin_rotary_, cos_rotary_;
  const Eigen::Vector3d mean_;
  const Eigen::Matrix3d sqrt_info_;
  AngleTrigMemo* const memo_;
};

// The model at a position with its time (the drift at dt_s).
Eigen::Vector3d Predict(const Calibration& c, const Position& p) {
  return PredictOutput(c, p.tilt_deg, p.rotary_deg, p.dt_s);
}

// What the full fit estimates from `data` and how, before the solve: the
// start, the noise model and the observability check (HoldOrRefuse done).
struct FullSetup {
  Calibration cal;
  std::vector<Position> positions;
  std::vector<Eigen::Matrix3d> cov;
  bool from_residuals = false;
  const char* sigma_source = "scatter";
  Eigen::Vector3d residual_sigma = Eigen::Vector3d::Zero();
  ObservabilityCheck obs;
  int dof = 0;
  std::vector<std::string> noise_warnings;
  Eigen::Vector3d correlation_ratio = Eigen::Vector3d::Zero();
  double t_ref_s = NAN;    // the drift's reference time (options.drift), NaN otherwise
  ObservationNoise noise;  // as computed at the start: noise.model's correlation across positions
};

// Single-row positions: every position's covariance from the per-axis sigma
// of the residuals.
void ResidualCovariance(FullSetup* s) {
  const Eigen::Vector3d var = s->residual_sigma.cwiseProduct(s->residual_sigma);
  for (Eigen::Matrix3d& c : s->cov) c = var.asDiagonal();
}

Status SetUpFull(const Dataset& data, const FullFitOptions& options,
                 const CalibrationResult& linear, double unit, FullSetup* s,
                 CalibrationResult* out) {
  // The start: the linear solution, with the configured values for what it lacks.
  s->cal = linear.calibration;
  for (const auto& [id, v] : options.held) s->cal.Set(id, v);
  std::vector<ParamId> requested = estimation::RequestedParams(options);

  const int n = static_cast<int>(data.positions.size());
  for (const auto& p : data.positions) s->positions.push_back({p.tilt_deg, p.rotary_deg});
  if (options.drift) {
    if (Status st = estimation::AssignPositionTimes(data, &s->positions, &s->t_ref_s); !st.ok())
      return st;
    for (ParamId id : DriftParams()) requested.push_back(id);
  }
  auto noise = ComputeObservationNoise(data, s->cal, options.noise);
  if (!noise.ok()) return noise.status();
  s->cov = noise->cov;
  s->noise = *noise;
  s->from_residuals = noise->from_residuals;
  s->sigma_source = noise->SigmaSource();
  s->noise_warnings = noise->warnings;
  s->correlation_ratio = noise->correlation_ratio;
  // Single-row positions: the sigma of each axis comes from the residuals,
  // first the linear fit's (RSS / (n - 4)), then the full fit's own.
  s->residual_sigma = linear.fit.noise_sigma;
  if (s->from_residuals) ResidualCovariance(s);

  s->obs = CheckObservability(s->positions, s->cov, s->cal, requested);
  Calibration cal_in_output_units = s->cal;  // for the "held at" messages
  estimation::ScaleCalibration(unit, &cal_in_output_units);
  if (Status st = HoldOrRefuse(s->obs, options.hold_unobservable, options.held, cal_in_output_units,
                               data.source, out);
      !st.ok()) {
    return st;
  }
  const int p = static_cast<int>(s->obs.free.size());
  s->dof = 3 * n - p;
  if (s->dof < 0) {
    return InvalidInput(data.source + ": " + std::to_string(p) + " parameters from " +
                        std::to_string(3 * n) + " measurements");
  }
  if (s->from_residuals && s->dof == 0) {
    return InvalidInput(data.source +
                        ": single-row positions with no degrees of freedom left: "
                        "the uncertainty cannot be estimated");
  }
  return Status::Ok();
}

// The solve schedule of the full fit on the estimation core: from the start,
// then once more where the noise model depends on the solution.
Status SolveFull(const Dataset& data, const FullFitOptions& options, FullSetup* s,
                 estimation::Problem* problem, std::vector<Eigen::Matrix3d>* w) {
  const int n = static_cast<int>(data.positions.size());
  if (Status st = estimation::Whiten(data, s->cov, w); !st.ok()) return st;
  if (Status st = problem->SolveFromStart(); !st.ok()) return st;
  // The observation covariance depends on the solution: with angle noise
  // through the model's sensitivity to the angles, with single-row positions
  // through the residuals. Evaluate it there and solve once more.
  if (s->from_residuals) {
    Eigen::Vector3d rss = Eigen::Vector3d::Zero();
    for (int k = 0; k < n; ++k) {
      const Eigen::Vector3d r = data.positions[k].mean - Predict(s->cal, s->positions[k]);
      rss += r.cwiseProduct(r);
    }
    // Each axis carries a third of the parameters' degrees of freedom.
    s->residual_sigma = (rss * 3.0 / static_cast<double>(s->dof)).cwiseSqrt();
    ResidualCovariance(s);
  } else if (options.noise.angle_sigma_arcsec > 0.0) {
    auto again = ComputeObservationNoise(data, s->cal, options.noise);
    if (!again.ok()) return again.status();
    s->cov = again->cov;
  } else {
    return Status::Ok();
  }
  if (Status st = estimation::Whiten(data, s->cov, w); !st.ok()) return st;
  return problem->Refine();
}

// The largest angle-setting error the misfit component may take: its model
// (first order in the angle) holds to well below a degree, and a table that
// misses by more has a gross error, not a noise (fit_test's 180 deg one).
constexpr double kMaxMisfitAngleArcsec = 360.0;

// Chi2 of the fit's residuals under the noise model `s->cov`.
double Chi2At(const Dataset& data, const FullSetup& s) {
  double chi2 = 0.0;
  for (size_t k = 0; k < data.positions.size(); ++k) {
    const Eigen::Vector3d r = data.positions[k].mean - Predict(s.cal, s.positions[k]);
    Eigen::Matrix3d w;
    if (SqrtInformation(s.cov[k], &w)) chi2 += (w * r).squaredNorm();
  }
  return chi2;
}

// What the full fit's misfit component is: an angle-setting error per position.
const estimation::MisfitKind& AngleMisfit() {
  static const estimation::MisfitKind kind = [] {
    estimation::MisfitKind k;
    char b[160];
    std::snprintf(b, sizeof(b), "%.0f", kMaxMisfitAngleArcsec);
    k.component = "angle_sigma_arcsec";
    k.beyond = "beyond_" + std::to_string(static_cast<int>(kMaxMisfitAngleArcsec)) + "_arcsec";
    k.max_value = kMaxMisfitAngleArcsec * kMaxMisfitAngleArcsec;
    k.not_this = std::string("an angle-setting error (it would need more than ") + b +
                 " arcsec per position)";
    k.beyond_advice = "; look at the outlier positions";
    k.estimated_as = "an angle-setting error of %.3g +- %.2g arcsec per position";
    k.say_exceeds = true;
    return k;
  }();
  return kind;
}

// noise.misfit (docs/estimators.md; estimation/misfit.h): `estimate` adds an
// angle-setting error per position, Sigma_k + v G_k G_k' (v in arcsec^2,
// G_k = dv/d(tilt, rotary)), its v by REML around this fit's solve (always
// with angle_sigma_arcsec: auto); `scale` multiplies the covariance by
// chi2 / dof (applied by the tail); `none` only warns.
Status ModelMisfit(const Dataset& data, const FullFitOptions& options, FullSetup* s,
                   estimation::Problem* problem, std::vector<Eigen::Matrix3d>* w, FitInfo* fit) {
  const NoiseOptions& no = options.noise;
  const double given = no.angle_sigma_auto ? 0.0 : no.angle_sigma_arcsec;
  const int n = static_cast<int>(data.positions.size());
  const std::vector<ParamId>& free = s->obs.free;
  auto solve_at = [&](double v) -> Expected<estimation::VarianceModel> {
    NoiseOptions at = no;
    at.angle_sigma_arcsec = std::sqrt(given * given + v);
    auto noise = ComputeObservationNoise(data, s->cal, at);
    if (!noise.ok()) return noise.status();
    s->cov = noise->cov;
    if (Status st = estimation::Whiten(data, s->cov, w); !st.ok()) return st;
    if (Status st = problem->Refine(); !st.ok()) return st;
    estimation::VarianceModel m;
    const std::vector<Eigen::Matrix3d> unit(n, Eigen::Matrix3d::Identity());
    m.jacobian = estimation::Columns(WhitenedModelJacobian(s->positions, unit, s->cal), free);
    for (int k = 0; k < n; ++k) {
      const PositionData& d = data.positions[k];
      const Eigen::Matrix<double, 3, 2> g =
          EvaluateModelJacobian(s->cal, d.tilt_deg, d.rotary_deg).angles;
      const Eigen::Matrix3d shape = kArcsecToRad * kArcsecToRad * g * g.transpose();
      m.shape.push_back(shape);
      m.base.push_back(s->cov[k] - v * shape);
      m.residual.push_back(d.mean - Predict(s->cal, s->positions[k]));
    }
    return m;
  };
  const Calibration before = s->cal;
  const std::vector<Eigen::Matrix3d> before_cov = s->cov;
  auto restore = [&]() -> Status {
    s->cal = before;
    s->cov = before_cov;
    if (Status st = estimation::Whiten(data, s->cov, w); !st.ok()) return st;
    problem->Rebuild();
    return Status::Ok();
  };
  estimation::MisfitInput in;
  in.noise = &no;
  in.angle_auto = no.angle_sigma_auto;
  in.robust = estimation::IsRobust(options.robust.loss);
  in.skip = s->from_residuals || s->dof <= 0;
  in.dof = s->dof;
  in.chi2_given = [&] { return Chi2At(data, *s); };
  return estimation::ResolveMisfit(AngleMisfit(), in, solve_at, restore, data.source, fit);
}

// The full fit of `data` in units of `unit` output units (data, options and
// the linear start already divided by it; `unit` only for messages), without
// the conditioning warning and the final diagnostics, which FitFull adds in
// output units.
Expected<CalibrationResult> FitFullNormalised(const Dataset& data, const FullFitOptions& options,
                                              const CalibrationResult& linear, double unit,
                                              RankAnalysis* analysis) {
  CalibrationResult out;
  FullSetup s;
  if (Status st = SetUpFull(data, options, linear, unit, &s, &out); !st.ok()) return st;
  const std::vector<ParamId>& free = s.obs.free;
  const int n = static_cast<int>(data.positions.size());

  // The layout: the five model.h blocks, what is not estimated held by Ceres.
  estimation::Layout layout;
  estimation::AddCalibrationBlocks(&s.cal, kNumBlocks, free, &layout);
  std::vector<Eigen::Matrix3d> w;
  AngleTrigMemo memo;  // outlives the problem and its cost functions
  estimation::Problem problem(
      data.source, "nonlinear fit", layout, n,
      [&](int k) {
        const PositionData& d = data.positions[k];
        return PositionCost::Create(d.tilt_deg * kDegToRad, d.rotary_deg * kDegToRad,
                                    s.positions[k].dt_s, d.mean, w[k], &memo);
      },
      {options.robust.loss, options.robust.loss_scale, options.max_iterations});
  if (Status st = SolveFull(data, options, &s, &problem, &w); !st.ok()) return st;
  if (Status st = ModelMisfit(data, options, &s, &problem, &w, &out.fit); !st.ok()) return st;
  // The linear start is on CalibrationFromK's branch (a reversed axis as a
  // negative scale, small angles) and the solve moves only locally; should it
  // still end beyond +-90 deg, move it back: same K, and the covariances
  // below are evaluated at the moved point, so they are on the branch too.
  CanonicalizeAxisSigns(&s.cal);
  const Calibration& cal = s.cal;

  // The tail (estimation/conclude.h): `predicted` from the design and the
  // noise model alone; `estimated` is Ceres' own covariance of the free
  // parameters at the solution, or the robust or correlated-noise sandwich.
  w = estimation::SqrtInformations(s.cov);
  estimation::Tail t;
  t.problem = &problem;
  t.source = data.source;
  t.resid.resize(n);
  t.whitened_sq.resize(n);
  for (int k = 0; k < n; ++k) {
    t.resid[k] = data.positions[k].mean - Predict(cal, s.positions[k]);
    t.whitened_sq[k] = (w[k] * t.resid[k]).squaredNorm();
  }
  out.drift_t_ref_s = s.t_ref_s;
  out.output_unit = options.output_unit;
  out.nominal_scale = options.nominal_scale;
  t.model = "full";
  t.calibration = &cal;
  t.estimated = free;
  // FullFitOptions::diagnostics false: the estimates, Ceres' covariance and
  // chi2, nothing else (no predicted covariance, no studentised residuals).
  t.diagnostics =
      options.diagnostics || estimation::IsRobust(options.robust.loss) || s.noise.Correlated();
  t.samples = data.total_samples;
  t.dof = s.dof;
  t.sigma_source = s.sigma_source;
  t.noise_sigma = s.from_residuals ? s.residual_sigma : linear.fit.noise_sigma;
  if (t.diagnostics) {
    t.jw = estimation::Columns(WhitenedModelJacobian(s.positions, w, cal), free);
    t.positions = &data.positions;
    t.cov = &s.cov;
    t.w = w;
    t.outlier_threshold = options.robust.outlier_threshold;
    // noise.model: the position means' errors correlated across positions
    // (flicker, random walk; noise.h's StackedCovariance).
    if (s.noise.Correlated())
      t.correlated = [&] { return WhitenStacked(w, StackedCovariance(s.cov, s.noise)); };
    t.before = DatasetWarnings(data);
    t.noise_warnings = &s.noise_warnings;
    t.correlation_ratio = s.correlation_ratio;
    t.misfit = &AngleMisfit();
    t.finish = false;  // FitFull's, in output units
  }
  auto joint = estimation::Conclude(std::move(t), &out);
  if (!joint.ok()) return joint.status();
  *analysis = s.obs.analysis;
  return out;
}

}  // namespace

Expected<CalibrationResult> FitFull(const Dataset& data, const FullFitOptions& options) {
  LinearFitOptions lo = estimation::LinearStartOptions(options);
  lo.start_only = true;  // conditioning, covariance and residuals are the full fit's own
  auto linear = FitLinear(data, lo);
  if (!linear.ok()) return linear.status();

  const double unit = estimation::NormalisingUnit(linear->calibration);
  RankAnalysis analysis;
  Expected<CalibrationResult> out = [&]() -> Expected<CalibrationResult> {
    if (unit == 1.0) return FitFullNormalised(data, options, *linear, unit, &analysis);
    CalibrationResult start = *linear;
    estimation::ScaleResult(1.0 / unit, &start);
    auto r =
        FitFullNormalised(estimation::ScaledDataset(data, 1.0 / unit),
                          estimation::ScaledOptions(options, 1.0 / unit), start, unit, &analysis);
    if (r.ok()) estimation::ScaleResult(unit, &*r);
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
