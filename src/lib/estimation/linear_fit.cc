#include "estimation/linear_fit.h"
#include "abical/noise.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>

#include <Eigen/Dense>

#include "estimation/diagnostics.h"
#include "estimation/linear_conditioning.h"
#include "estimation/problem.h"
#include "model/jacobian.h"
#include "model/observability.h"
#include "noise/observation_noise.h"
#include "util/io_util.h"
#include "util/stats.h"

namespace abical {
namespace {

constexpr int kUnknownsPerAxis = 4;  // K_i0, K_i1, K_i2, V0_i

// Axis i's unknowns x_i = (K_i0, K_i1, K_i2, V0_i) depend on its own four
// parameters only, in this order of dx/dp's columns.
std::array<int, 4> AxisParams(int i) {
  return {Index(pid::kBiasX) + i, Index(pid::kScaleX) + i, Index(pid::kMisXY) + 2 * i,
          Index(pid::kMisXY) + 2 * i + 1};
}

// The design of the linear model: h_k = (f_k, 1) at the ideal table, and the
// mean readings v_k (rows).
struct LinearDesign {
  Eigen::Matrix<double, Eigen::Dynamic, kUnknownsPerAxis> h;
  Eigen::MatrixXd v;
};

Status BuildDesign(const Dataset& data, LinearDesign* d) {
  const int n = static_cast<int>(data.positions.size());
  if (n < 4) {
    return InvalidInput(data.source + ": " + std::to_string(n) +
                        " position(s); the 12-parameter model needs at least 4 distinct positions");
  }
  const Calibration ideal;
  d->h.resize(n, kUnknownsPerAxis);
  d->v.resize(n, 3);
  for (int k = 0; k < n; ++k) {
    const PositionData& p = data.positions[k];
    d->h.row(k).head<3>() = SpecificForceBody(ideal, p.tilt_deg, p.rotary_deg).transpose();
    d->h(k, 3) = 1.0;
    d->v.row(k) = p.mean.transpose();
  }
  Eigen::FullPivLU<Eigen::MatrixXd> lu(d->h);
  lu.setThreshold(1e-10);
  if (lu.rank() < kUnknownsPerAxis) {
    return Unobservable(data.source + ": these " + std::to_string(n) +
                        " positions cannot separate the 12 parameters of the linear model:" +
                        DescribeDeficiency(d->h) +
                        "\n  add positions whose gravity directions span all three axes");
  }
  return Status::Ok();
}

bool ToCalibration(const Eigen::Matrix<double, 4, 3>& x, Calibration* c) {
  const Eigen::Matrix3d K = x.topRows<3>().transpose();
  const Eigen::Vector3d V0 = x.row(3).transpose();
  return CalibrationFromK(K, V0, c);
}

Status ZeroRow(const Dataset& data) {
  return InvalidInput(data.source + ": the fitted K has a zero row: is an output constant?");
}

// The weighted fit of each axis: its unknowns, their information
// (unscaled: Hw' Hw) and covariance, and its residuals.
struct AxisFits {
  Eigen::Matrix<double, 4, 3> x;
  std::array<Eigen::Matrix4d, 3> info;               // Hw' Hw per axis
  std::array<Eigen::Matrix4d, 3> cov;                // of x per axis (residual-scaled when asked)
  std::array<Eigen::Matrix4d, 3> hat_cov;            // (Hw' Hw)^-1 (scaled): the residuals' hat
  Eigen::Vector3d scale2 = Eigen::Vector3d::Ones();  // residual variance factor per axis
  Eigen::MatrixXd w, resid;                          // n x 3: 1 / variance, observed - model
  Eigen::Vector3d rms, noise_sigma;
  double chi2 = 0.0;
};

void FitAxes(const LinearDesign& d, const ObservationNoise& noise, const NoiseOptions& options,
             AxisFits* f) {
  const int n = static_cast<int>(d.h.rows());
  f->w.resize(n, 3);
  f->resid.resize(n, 3);
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < n; ++k) f->w(k, i) = 1.0 / noise.cov[k](i, i);
    const Eigen::VectorXd sw = f->w.col(i).cwiseSqrt();
    const Eigen::Matrix<double, Eigen::Dynamic, kUnknownsPerAxis> hw = sw.asDiagonal() * d.h;
    const Eigen::VectorXd vw = sw.cwiseProduct(d.v.col(i));
    const Eigen::Vector4d xi = hw.householderQr().solve(vw);
    f->x.col(i) = xi;
    f->info[i] = hw.transpose().lazyProduct(hw);  // 4 x 4: no GEMM
    f->cov[i] = f->info[i].inverse();
    f->resid.col(i) = d.v.col(i) - d.h * xi;
    double wrss = 0.0;
    for (int k = 0; k < n; ++k) wrss += f->w(k, i) * f->resid(k, i) * f->resid(k, i);
    if (noise.from_residuals) {
      f->scale2[i] = wrss / (n - kUnknownsPerAxis);
      f->cov[i] *= f->scale2[i];
    }
    f->hat_cov[i] = f->cov[i];
    f->chi2 += wrss / f->scale2[i];
    f->rms[i] = std::sqrt(f->resid.col(i).squaredNorm() / n);
    f->noise_sigma[i] =
        noise.from_residuals
            ? std::sqrt(f->scale2[i]) * (options.sigma_floor > 0 ? options.sigma_floor : 1.0)
            : noise.sample_sigma[i];
  }
}

// The residuals studentised by the estimation core: the linear model is
// axis-separable and its noise model diagonal, so each (position, axis) is a
// 1-D observation of its axis' four unknowns (variance scale2 / w, whitened
// Jacobian row sqrt(w / scale2) h_k, irls = the axis' covariance). R_k is
// then diagonal, and the Mahalanobis norm of the position is the Euclidean
// norm of its three studentised values.
void StudentiseResiduals(const Dataset& data, const LinearDesign& d, const AxisFits& f,
                         double outlier_threshold, std::vector<PositionResidual>* out) {
  const int n = static_cast<int>(d.h.rows());
  out->reserve(n);
  Eigen::VectorXd r(1);
  Eigen::MatrixXd sigma(1, 1), sqrt_info(1, 1), jrow(1, kUnknownsPerAxis);
  std::array<Eigen::MatrixXd, 3> irls;
  for (int i = 0; i < 3; ++i) irls[i] = f.hat_cov[i];
  for (int k = 0; k < n; ++k) {
    const PositionData& p = data.positions[k];
    PositionResidual pr;
    pr.label = p.label;
    pr.tilt_deg = p.tilt_deg;
    pr.rotary_deg = p.rotary_deg;
    pr.count = p.count;
    double norm2 = 0.0;
    for (int i = 0; i < 3; ++i) {
      const double wi = f.w(k, i) / f.scale2[i];
      r[0] = f.resid(k, i);
      sigma(0, 0) = 1.0 / wi;
      sqrt_info(0, 0) = std::sqrt(wi);
      jrow = sqrt_info(0, 0) * d.h.row(k);
      const estimation::Studentised st =
          estimation::Studentise(r, sigma, sqrt_info, jrow, 1.0, irls[i]);
      pr.residual[i] = r[0];
      pr.normalized[i] = st.normalized[0];
      norm2 += st.norm * st.norm;
    }
    pr.norm = std::sqrt(norm2);
    pr.outlier = pr.norm > outlier_threshold;
    out->push_back(pr);
  }
}

// noise.model: the covariance of each axis' unknowns with the position
// means' errors correlated across positions (flicker, random walk;
// noise.h's StackedCovariance), the fit weighted as before: the sandwich
// H^-1 Hw' S Hw H^-1 of the estimation core, S = W^1/2 Sigma_i W^1/2.
Status CorrelatedAxisCovariance(const Dataset& data, const LinearDesign& d,
                                const ObservationNoise& noise, AxisFits* f) {
  const int n = static_cast<int>(d.h.rows());
  const Eigen::MatrixXd stacked = StackedCovariance(noise.cov, noise);
  for (int i = 0; i < 3; ++i) {
    const Eigen::VectorXd sw = f->w.col(i).cwiseSqrt();
    Eigen::MatrixXd s(n, n);
    for (int p = 0; p < n; ++p)
      for (int q = 0; q < n; ++q) s(p, q) = sw[p] * stacked(3 * p + i, 3 * q + i) * sw[q];
    const Eigen::MatrixXd hw = sw.asDiagonal() * d.h;
    auto c = estimation::CorrelatedSandwich(hw, s, data.source);
    if (!c.ok()) return c.status();
    f->cov[i] = *c;
  }
  return Status::Ok();
}

// The covariance of the 12 exact parameters from those of the unknowns
// (block diagonal per axis): dx/dp is block diagonal up to the order of p
// (AxisParams), so each axis' 4 x 4 block is inverted and mapped on its own
// (dp/dx_i C_i dp/dx_i'), rather than 12 x 12 products that are two-thirds
// zeros; the covariance between axes is exactly 0. `dxdp_axis` gets the
// blocks.
Eigen::Matrix<double, 12, 12> ParameterCovariance(const Calibration& cal, const AxisFits& f,
                                                  std::array<Eigen::Matrix4d, 3>* dxdp_axis) {
  const Eigen::Matrix<double, 12, 12> dxdp = LinearUnknownsJacobian(cal);
  Eigen::Matrix<double, 12, 12> cov = Eigen::Matrix<double, 12, 12>::Zero();
  for (int i = 0; i < 3; ++i) {
    const std::array<int, 4> cols = AxisParams(i);
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) (*dxdp_axis)[i](r, c) = dxdp(4 * i + r, cols[c]);
    const Eigen::Matrix4d inv = (*dxdp_axis)[i].inverse();
    const Eigen::Matrix4d ci = inv.lazyProduct(f.cov[i]).lazyProduct(inv.transpose());
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b) cov(cols[a], cols[b]) = 0.5 * (ci(a, b) + ci(b, a));
  }
  return cov;
}

// The warnings of the linear fit: the data's, the conditioning (by the
// per-axis Gram blocks when they decide it), chi2 and the outliers.
void AddWarnings(const Dataset& data, const LinearFitOptions& options, const AxisFits& f,
                 const std::array<Eigen::Matrix4d, 3>& dxdp_axis, const ObservationNoise& noise,
                 CalibrationResult* out) {
  out->warnings = DatasetWarnings(data);
  if (options.check_conditioning) {
    std::string w = LinearConditioningWarning(data, f.info, dxdp_axis, noise.cov, *out);
    if (!w.empty()) out->warnings.push_back(w);
  }
  // The diagnostics of every fit (chi2 on both tails, few dof, sigma from
  // the residuals, small samples, outliers).
  FinishFitDiagnostics("position",
                       "the model or the noise model does not fit the data (turntable errors? "
                       "angle noise?)",
                       out);
}

}  // namespace

Expected<CalibrationResult> FitLinear(const Dataset& data, const LinearFitOptions& options) {
  LinearDesign d;
  if (Status s = BuildDesign(data, &d); !s.ok()) return s;
  const int n = static_cast<int>(data.positions.size());
  // A first unweighted pass gives the calibration at which the angle noise's
  // sensitivity is evaluated; then the weighted fit. h has full column rank
  // (checked above), so plain Householder QR (no column pivoting: it would
  // only reveal a rank already known) is stable.
  Calibration cal;
  if (!ToCalibration(d.h.householderQr().solve(d.v), &cal)) return ZeroRow(data);
  auto noise = ComputeObservationNoise(data, cal, options.noise);
  if (!noise.ok()) return noise.status();
  if (noise->from_residuals && n <= kUnknownsPerAxis) {
    return InvalidInput(data.source + ": " + std::to_string(n) +
                        " single-row positions leave no degrees of freedom to estimate the "
                        "uncertainty; give at least 5 positions or the raw samples");
  }
  AxisFits f;
  FitAxes(d, *noise, options.noise, &f);
  if (!ToCalibration(f.x, &cal)) return ZeroRow(data);

  CalibrationResult out;
  out.model = "linear";
  out.output_unit = options.output_unit;
  out.nominal_scale = options.nominal_scale;
  out.calibration = cal;
  for (ParamId id : TriadLinearParams()) out.estimated.push_back(id);
  out.K = KFromCalibration(cal);
  out.K_inv = out.K.inverse();
  out.fit.positions = n;
  out.fit.samples = data.total_samples;
  out.fit.dof = 3 * n - kNumTriadLinear;
  out.fit.rms = f.rms;
  out.fit.noise_sigma = f.noise_sigma;
  out.fit.chi2 = f.chi2;
  out.fit.p_value = out.fit.dof > 0 ? Chi2SurvivalFunction(f.chi2, out.fit.dof) : 1.0;
  out.fit.sigma_source = noise->SigmaSource();
  if (options.start_only) return out;
  if (noise->Correlated()) {
    if (Status s = CorrelatedAxisCovariance(data, d, *noise, &f); !s.ok()) return s;
    out.fit.noise_correlation = "full";
  }
  std::array<Eigen::Matrix4d, 3> dxdp_axis;
  out.cov_estimated = ParameterCovariance(cal, f, &dxdp_axis);
  out.cov_predicted = out.cov_estimated;
  StudentiseResiduals(data, d, f, options.outlier_threshold, &out.residuals);
  AddWarnings(data, options, f, dxdp_axis, *noise, &out);
  return out;
}

}  // namespace abical
