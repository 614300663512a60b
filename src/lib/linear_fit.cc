#include "abical/linear_fit.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>

#include <Eigen/Dense>

#include "abical/io_util.h"
#include "abical/jacobian.h"
#include "abical/noise.h"
#include "abical/observability.h"
#include "abical/stats.h"

namespace abical {
namespace {

constexpr int kUnknownsPerAxis = 4;  // K_i0, K_i1, K_i2, V0_i

// The parameter that K_ij (j < 3) or V0_i (j == 3) maps to near identity:
// diagonal -> scale_i, off-diagonal -> mis_ij, column 3 -> bias_i.
ParamId NominalParamOf(int i, int j) {
  if (j == 3) return ParamFromIndex(Index(pid::kBiasX) + i);
  if (i == j) return ParamFromIndex(Index(pid::kScaleX) + i);
  static const ParamId kMis[3][3] = {{pid::kBiasX, pid::kMisXY, pid::kMisXZ},  // diagonal unused
                                     {pid::kMisYX, pid::kBiasX, pid::kMisYZ},
                                     {pid::kMisZX, pid::kMisZY, pid::kBiasX}};
  return kMis[i][j];
}

std::string DescribeDeficiency(const Eigen::MatrixXd& h) {
  // The 4 columns of h are (f_x, f_y, f_z, 1): one null direction of h is a
  // combination that every axis' row of (K, V0) cannot separate.
  std::vector<int> ids = {0, 1, 2, 3};
  RankAnalysis ra = AnalyzeRank(h, ids);
  static const char* kCol[4] = {"f_x", "f_y", "f_z", "constant"};
  std::string msg;
  for (const NullDirection& d : ra.null_directions) {
    std::string cols, params;
    for (const auto& [c, w] : d.components) {
      if (std::abs(w) < 1e-3) continue;
      cols += (cols.empty() ? "" : ", ") + std::string(kCol[c]);
      for (int i = 0; i < 3; ++i) {
        params += (params.empty() ? "" : ", ") + std::string(ParamName(NominalParamOf(i, c)));
      }
    }
    msg += "\n  cannot separate " + params + ": across these positions " + cols +
           " are linearly dependent";
  }
  return msg;
}

// Axis i's unknowns x_i = (K_i0, K_i1, K_i2, V0_i) depend on its own four
// parameters only, in this order of dx/dp's columns.
std::array<int, 4> AxisParams(int i) {
  return {Index(pid::kBiasX) + i, Index(pid::kScaleX) + i, Index(pid::kMisXY) + 2 * i,
          Index(pid::kMisXY) + 2 * i + 1};
}

// True when the whitened Jacobian of the 12 parameters is clearly below the
// ill-conditioning threshold (so that ConditioningWarning would say nothing),
// computed without evaluating the model: with a diagonal observation
// covariance the column-normalised Gram matrix J^T J is block diagonal, axis
// i's block A_i^T (H^T W_i H) A_i with A_i = dx_i/dp_i, and its eigenvalues
// are those of the three 4 x 4 blocks. False (decide with the full analysis)
// when a covariance is not diagonal or the condition number is within 1e-3 of
// the threshold.
bool ClearlyWellConditioned(const std::array<Eigen::Matrix4d, 3>& info,
                            const std::array<Eigen::Matrix4d, 3>& dxdp_axis,
                            const std::vector<Eigen::Matrix3d>& cov) {
  for (const Eigen::Matrix3d& c : cov) {
    if (c(0, 1) != 0.0 || c(0, 2) != 0.0 || c(1, 2) != 0.0 || c(1, 0) != 0.0 ||
        c(2, 0) != 0.0 || c(2, 1) != 0.0) {
      return false;
    }
  }
  double lo = std::numeric_limits<double>::infinity(), hi = 0.0;
  for (int i = 0; i < 3; ++i) {
    Eigen::Matrix4d g = dxdp_axis[i].transpose() * info[i] * dxdp_axis[i];
    Eigen::Vector4d d;
    for (int c = 0; c < 4; ++c) d[c] = g(c, c) > 0.0 ? 1.0 / std::sqrt(g(c, c)) : 1.0;
    g = d.asDiagonal() * g * d.asDiagonal();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> es(g, Eigen::EigenvaluesOnly);
    if (es.info() != Eigen::Success) return false;
    lo = std::min(lo, es.eigenvalues()[0]);
    hi = std::max(hi, es.eigenvalues()[3]);
  }
  const double limit = 0.999 * kIllConditionedThreshold;
  return lo > 0.0 && std::isfinite(hi) && lo * limit * limit > hi;
}

}  // namespace

std::vector<std::string> DatasetWarnings(const Dataset& data) {
  std::vector<std::string> w;
  bool all_small = true, any_nonzero = false;
  for (const auto& p : data.positions) {
    all_small &= std::abs(p.tilt_deg) <= 2.0 * kPi && std::abs(p.rotary_deg) <= 2.0 * kPi;
    any_nonzero |= p.tilt_deg != 0.0 || p.rotary_deg != 0.0;
  }
  if (all_small && any_nonzero && data.positions.size() >= 4) {
    w.push_back(data.source +
                ": every tilt_deg and rotary_deg is within +-2*pi: are the angles in radians? "
                "They are read as degrees");
  }
  return w;
}

std::string ConditioningWarning(const RankAnalysis& whitened, const CalibrationResult& r) {
  if (whitened.num_params == 0 || !(whitened.condition_number > kIllConditionedThreshold)) {
    return "";
  }
  // The combination's main parameters only.
  NullDirection main;
  std::string sigmas;
  for (const auto& [id, w] : whitened.weakest.components) {
    if (std::abs(w) < 0.1) continue;
    main.components.push_back({id, w});
    char b[96];
    const ParamId p = ParamFromIndex(id);
    std::snprintf(b, sizeof(b), "%s%s %.3g%s", sigmas.empty() ? "" : ", ", ParamName(p),
                  r.Sigma(p), IsAngle(p) ? " rad" : "");
    sigmas += b;
  }
  char c[160];
  std::snprintf(c, sizeof(c), "condition number %.3g of the whitened Jacobian exceeds %.3g",
                whitened.condition_number, kIllConditionedThreshold);
  return "the design is nearly singular: " + std::string(c) + "; weakest combination " +
         DescribeDirection(main) + "; sigma " + sigmas +
         " (file units): add positions that separate them";
}

Expected<CalibrationResult> FitLinear(const Dataset& data, const LinearFitOptions& options) {
  const int n = static_cast<int>(data.positions.size());
  if (n < 4) {
    return InvalidInput(data.source + ": " + std::to_string(n) +
                        " position(s); the 12-parameter model needs at least 4 distinct positions");
  }
  const Calibration ideal;
  Eigen::Matrix<double, Eigen::Dynamic, kUnknownsPerAxis> h(n, kUnknownsPerAxis);
  Eigen::MatrixXd v(n, 3);
  for (int k = 0; k < n; ++k) {
    const PositionData& p = data.positions[k];
    h.row(k).head<3>() = SpecificForceBody(ideal, p.tilt_deg, p.rotary_deg).transpose();
    h(k, 3) = 1.0;
    v.row(k) = p.mean.transpose();
  }
  {
    Eigen::FullPivLU<Eigen::MatrixXd> lu(h);
    lu.setThreshold(1e-10);
    if (lu.rank() < kUnknownsPerAxis) {
      return Unobservable(data.source + ": these " + std::to_string(n) +
                          " positions cannot separate the 12 parameters of the linear model:" +
                          DescribeDeficiency(h) +
                          "\n  add positions whose gravity directions span all three axes");
    }
  }

  // A first unweighted pass gives the calibration at which the angle noise's
  // sensitivity is evaluated; then the weighted fit.
  Calibration cal;
  // h has full column rank (checked above), so plain Householder QR (no
  // column pivoting: it would only reveal a rank already known) is stable.
  Eigen::Matrix<double, 4, 3> x = h.householderQr().solve(v);
  auto to_cal = [&](const Eigen::Matrix<double, 4, 3>& xx, Calibration* c) {
    Eigen::Matrix3d K = xx.topRows<3>().transpose();
    Eigen::Vector3d V0 = xx.row(3).transpose();
    return CalibrationFromK(K, V0, c);
  };
  if (!to_cal(x, &cal)) {
    return InvalidInput(data.source + ": the fitted K has a zero row: is an output constant?");
  }
  auto noise = ComputeObservationNoise(data, cal, options.noise);
  if (!noise.ok()) return noise.status();
  const bool from_residuals = noise->from_residuals;
  if (from_residuals && n <= kUnknownsPerAxis) {
    return InvalidInput(data.source + ": " + std::to_string(n) +
                        " single-row positions leave no degrees of freedom to estimate the "
                        "uncertainty; give at least 5 positions or the raw samples");
  }

  Eigen::Matrix<double, 12, 12> cov_x = Eigen::Matrix<double, 12, 12>::Zero();
  Eigen::MatrixXd resid(n, 3), sigma(n, 3), studentised(n, 3);
  Eigen::Vector3d rms, noise_sigma;
  double chi2 = 0.0;
  std::array<Eigen::Matrix4d, 3> info_axis;
  for (int i = 0; i < 3; ++i) {
    Eigen::VectorXd w(n);
    for (int k = 0; k < n; ++k) w[k] = 1.0 / noise->cov[k](i, i);
    const Eigen::VectorXd sw = w.cwiseSqrt();
    const Eigen::Matrix<double, Eigen::Dynamic, kUnknownsPerAxis> hw = sw.asDiagonal() * h;
    const Eigen::VectorXd vw = sw.cwiseProduct(v.col(i));
    const Eigen::Vector4d xi = hw.householderQr().solve(vw);
    x.col(i) = xi;
    const Eigen::Matrix4d info = hw.transpose().lazyProduct(hw);  // 4 x 4: no GEMM
    info_axis[i] = info;
    const Eigen::Matrix4d info_inv = info.inverse();  // once per axis, not per position
    Eigen::Matrix4d ci = info_inv;
    const Eigen::VectorXd r = v.col(i) - h * xi;
    double wrss = 0.0;
    for (int k = 0; k < n; ++k) wrss += w[k] * r[k] * r[k];
    double scale2 = 1.0;
    if (from_residuals) {
      scale2 = wrss / (n - kUnknownsPerAxis);
      ci *= scale2;
    }
    chi2 += wrss / scale2;
    cov_x.block<4, 4>(4 * i, 4 * i) = ci;
    rms[i] = std::sqrt(r.squaredNorm() / n);
    noise_sigma[i] = from_residuals ? std::sqrt(scale2) * (options.noise.sigma_floor > 0
                                                               ? options.noise.sigma_floor
                                                               : 1.0)
                                    : noise->sample_sigma[i];
    for (int k = 0; k < n; ++k) {
      const double var = scale2 / w[k];
      const double lev = w[k] * h.row(k) * info_inv * h.row(k).transpose();
      resid(k, i) = r[k];
      sigma(k, i) = std::sqrt(var);
      studentised(k, i) = lev < 1.0 - 1e-9 ? r[k] / std::sqrt(var * (1.0 - lev)) : 0.0;
    }
  }
  if (!to_cal(x, &cal)) {
    return InvalidInput(data.source + ": the fitted K has a zero row: is an output constant?");
  }

  CalibrationResult out;
  out.residuals.reserve(n);
  out.model = "linear";
  out.output_unit = options.output_unit;
  out.nominal_scale = options.nominal_scale;
  out.calibration = cal;
  for (ParamId id : TriadLinearParams()) out.estimated.push_back(id);
  // dx/dp is block diagonal up to the order of p (AxisParams): invert its
  // three 4 x 4 blocks rather than the 12 x 12.
  const Eigen::Matrix<double, 12, 12> dxdp = LinearUnknownsJacobian(cal);
  std::array<Eigen::Matrix4d, 3> dxdp_axis;
  Eigen::Matrix<double, 12, 12> dpdx = Eigen::Matrix<double, 12, 12>::Zero();
  for (int i = 0; i < 3; ++i) {
    const std::array<int, 4> cols = AxisParams(i);
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) dxdp_axis[i](r, c) = dxdp(4 * i + r, cols[c]);
    const Eigen::Matrix4d inv = dxdp_axis[i].inverse();
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) dpdx(cols[c], 4 * i + r) = inv(c, r);
  }
  out.cov_estimated = dpdx * cov_x * dpdx.transpose();
  out.cov_estimated = 0.5 * (out.cov_estimated + out.cov_estimated.transpose());
  out.cov_predicted = out.cov_estimated;
  out.K = KFromCalibration(cal);
  out.K_inv = out.K.inverse();
  out.fit.positions = n;
  out.fit.samples = data.total_samples;
  out.fit.dof = 3 * n - kNumTriadLinear;
  out.fit.rms = rms;
  out.fit.noise_sigma = noise_sigma;
  out.fit.chi2 = chi2;
  out.fit.p_value = out.fit.dof > 0 ? Chi2SurvivalFunction(chi2, out.fit.dof) : 1.0;
  out.fit.sigma_source = from_residuals ? "residuals" : "scatter";
  for (int k = 0; k < n; ++k) {
    const PositionData& p = data.positions[k];
    PositionResidual pr;
    pr.label = p.label;
    pr.tilt_deg = p.tilt_deg;
    pr.rotary_deg = p.rotary_deg;
    pr.count = p.count;
    pr.residual = resid.row(k).transpose();
    pr.normalized = studentised.row(k).transpose();
    pr.norm = pr.normalized.norm();
    pr.outlier = pr.norm > options.outlier_threshold;
    out.residuals.push_back(pr);
  }
  out.warnings = DatasetWarnings(data);
  if (options.check_conditioning && !ClearlyWellConditioned(info_axis, dxdp_axis, noise->cov)) {
    // Conditioning of the whitened Jacobian over the 12 parameters.
    std::vector<Position> positions;
    std::vector<Eigen::Matrix3d> sqrt_info(n, Eigen::Matrix3d::Zero());
    for (int k = 0; k < n; ++k) {
      positions.push_back({data.positions[k].tilt_deg, data.positions[k].rotary_deg});
      SqrtInformation(noise->cov[k], &sqrt_info[k]);
    }
    const Eigen::MatrixXd j =
        WhitenedModelJacobian(positions, sqrt_info, cal).leftCols(kNumTriadLinear);
    std::string w = ConditioningWarning(AnalyzeRank(j, out.estimated), out);
    if (!w.empty()) out.warnings.push_back(w);
  }
  // The diagnostics of every fit (chi2 on both tails, few dof, sigma from
  // the residuals, small samples, outliers).
  FinishFitDiagnostics("position",
                       "the model or the noise model does not fit the data (turntable errors? "
                       "angle noise?)",
                       &out);
  return out;
}

}  // namespace abical
