// The streaming overlapping Allan deviation and the noise-term fit (allan.h).
#include "abical/noise.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include <Eigen/Dense>

#include "abical/ingest.h"
#include "ingest/tumble_log.h"
#include "util/io_util.h"
#include "util/stats.h"

namespace abical {

// One octave: S at every `stride`-th index, in a ring of the last 2 m/stride + 1
// (the strided octaves; the unstrided ones read the accumulator's shared ring).
struct AllanAccumulator::Level {
  long m = 1, stride = 1, mq = 1;
  size_t mask = 0;
  std::vector<double> ring;  // 3 per entry, interleaved
  long pushes = 0, terms = 0;
  double sum[4] = {0, 0, 0, 0};  // the 4th: the shared ring's padding lane (stays 0)

  Level(long m_in, long stride_in, bool own_ring)
      : m(m_in), stride(stride_in), mq(m_in / stride_in) {
    if (!own_ring) return;
    size_t size = 1;
    while (size < static_cast<size_t>(2 * mq + 1)) size <<= 1;
    mask = size - 1;
    ring.assign(3 * size, 0.0);
  }
  void Push(const double s[3]) {
    const size_t p = static_cast<size_t>(pushes);
    double* at = &ring[3 * (p & mask)];
    at[0] = s[0], at[1] = s[1], at[2] = s[2];
    ++pushes;
    if (pushes <= 2 * mq) return;
    const double* a = &ring[3 * ((p - mq) & mask)];
    const double* b = &ring[3 * ((p - 2 * mq) & mask)];
    for (int k = 0; k < 3; ++k) {
      const double d = s[k] - 2.0 * a[k] + b[k];
      sum[k] += d * d;
    }
    ++terms;
  }
  const double* Entry(long p) const { return &ring[3 * (static_cast<size_t>(p) & mask)]; }
};

AllanAccumulator::AllanAccumulator(int overlap_points)
    : overlap_points_(std::max(1, overlap_points)) {
  size_t size = 1;
  while (size < static_cast<size_t>(2 * overlap_points_ + 1)) size <<= 1;
  base_.assign(4 * size, 0.0);  // S_0 = 0; 4 per entry (3 axes, a zero lane: SIMD pairs)
  base_mask_ = size - 1;
  levels_.push_back(std::make_unique<Level>(1, 1, false));
  shared_ = 1;
}
AllanAccumulator::~AllanAccumulator() = default;
AllanAccumulator::AllanAccumulator(AllanAccumulator&&) noexcept = default;
AllanAccumulator& AllanAccumulator::operator=(AllanAccumulator&&) noexcept = default;

// The next octave starts when the last one holds S_0 .. S_2m: its entries at
// the new stride are the new level's history (an unstrided octave's history
// is the shared ring's).
void AllanAccumulator::Grow() {
  const Level& last = *levels_.back();
  const long m = 2 * last.m;
  const long stride = std::max(1L, m / overlap_points_);
  const bool own = stride > 1;
  auto next = std::make_unique<Level>(m, stride, own);
  if (own) {
    const bool last_shared = levels_.size() <= shared_;
    const long pushes = last_shared ? samples_ + 1 : last.pushes;
    const long step = stride / last.stride;
    for (long p = 0; p < pushes; p += step)
      next->Push(last_shared ? &base_[4 * (static_cast<size_t>(p) & base_mask_)] : last.Entry(p));
  }
  levels_.push_back(std::move(next));
  if (!own) ++shared_;
}

// Per sample: the shared ring's entry and a second difference for every
// unstrided octave with 2 m <= n; then the strided octaves whose stride divides
// n (strides grow with the octave: the first that does not ends the loop).
void AllanAccumulator::Add(const double y[3]) {
  if (samples_ == 0) ref_[0] = y[0], ref_[1] = y[1], ref_[2] = y[2];
  for (int k = 0; k < 3; ++k) sum_[k] += y[k] - ref_[k];
  ++samples_;
  const size_t n = static_cast<size_t>(samples_);
  const double s[4] = {sum_[0], sum_[1], sum_[2], 0.0};
  double* const base = base_.data();
  const size_t mask = base_mask_;
  std::copy(s, s + 4, base + 4 * (n & mask));
  for (size_t i = 0; i < shared_; ++i) {
    Level& level = *levels_[i];
    const size_t m = static_cast<size_t>(level.m);
    if (n < 2 * m) break;
    const double* a = base + 4 * ((n - m) & mask);
    const double* b = base + 4 * ((n - 2 * m) & mask);
    double sq[4];
    for (int k = 0; k < 4; ++k) {
      const double d = s[k] - 2.0 * a[k] + b[k];
      sq[k] = d * d;
    }
    for (int k = 0; k < 4; ++k) level.sum[k] += sq[k];
    ++level.terms;
  }
  for (size_t i = shared_; i < levels_.size(); ++i) {
    Level& level = *levels_[i];
    if ((n & static_cast<size_t>(level.stride - 1)) != 0) break;
    level.Push(sum_);
  }
  const Level& last = *levels_.back();
  const long pushes = levels_.size() <= shared_ ? samples_ + 1 : last.pushes;
  if (pushes == 2 * last.mq + 1) Grow();
}

std::vector<AllanAccumulator::Octave> AllanAccumulator::Octaves() const {
  std::vector<Octave> out;
  for (const auto& level : levels_) {
    if (level->terms < 1 || level->m > samples_ / 4) continue;
    Octave o;
    o.m = level->m;
    o.stride = level->stride;
    o.terms = level->terms;
    const double norm = 2.0 * double(level->m) * double(level->m) * double(level->terms);
    for (int k = 0; k < 3; ++k) o.avar[k] = level->sum[k] / norm;
    out.push_back(o);
  }
  return out;
}

namespace {

constexpr double kFlickerFactor = 2.0 * 0.69314718055994530942 / 3.14159265358979323846;
constexpr int kTerms = 4;  // Q, N, B, K
enum Term { kQuant = 0, kWhite = 1, kFlicker = 2, kWalk = 3 };
// chi2 above this quantile of chi-square(dof) (p < 5 % for a right model):
// the model does not describe the points within their covariance, and the
// sigmas are widened by the Birge ratio sqrt(chi2 / dof).
constexpr double kBirgeQuantile = 0.95;
// The GLS iteration (the covariance at the current model, refitted): at most
// this many steps, converged when no term moves by more than kGlsTolerance of
// its own sigma in a step.
constexpr int kGlsIterations = 200;
constexpr double kGlsTolerance = 1e-6;

// Regressors of AVAR in the squared terms (Q^2, N^2, B^2, K^2).
Eigen::Vector4d Regressors(double tau) {
  return {3.0 / (tau * tau), 1.0 / tau, kFlickerFactor, tau / 3.0};
}

// NIST SP 1065 Table 5 (Howe, Allan, Barnes 1981): the EDF of the overlapping
// Allan variance for white FM, N phase points, averaging factor m: the points'
// EDF when no term could be fitted.
double WhiteFmEdf(double n, double m) {
  const double edf =
      (3.0 * (n - 1.0) / (2.0 * m) - 2.0 * (n - 2.0) / n) * 4.0 * m * m / (4.0 * m * m + 5.0);
  return std::isfinite(edf) ? std::max(1.0, edf) : 1.0;
}

double TermValue(const AxisNoise& a, int t) {
  const NoiseTerm* terms[kTerms] = {&a.quantization, &a.white, &a.bias_instability, &a.random_walk};
  return terms[t]->present ? terms[t]->value : 0.0;
}

struct GlsFit {
  Eigen::Vector4d c = Eigen::Vector4d::Zero();
  Eigen::Matrix4d cov = Eigen::Matrix4d::Zero();
  double chi2 = 0.0;
  int dof = 0;
  bool converged = false;
  std::string failure;  // why not converged
};

// One least-squares solve of y = X c with the residuals whitened by `white`
// (the inverse Cholesky factor applied to rows), columns scaled to unit norm:
// the regressors span many decades.
void SolveWhitened(const Eigen::MatrixXd& a, const Eigen::VectorXd& b, const std::vector<int>& cols,
                   GlsFit* fit) {
  const int p = static_cast<int>(cols.size());
  Eigen::VectorXd scale = a.colwise().norm().transpose();
  for (int k = 0; k < p; ++k) scale[k] = scale[k] > 0 ? scale[k] : 1.0;
  const Eigen::MatrixXd as = a * scale.cwiseInverse().asDiagonal();
  const Eigen::MatrixXd info = as.transpose() * as;
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(info);
  const Eigen::VectorXd cs = ldlt.solve(as.transpose() * b);
  const Eigen::MatrixXd covs = ldlt.solve(Eigen::MatrixXd::Identity(p, p));
  fit->c.setZero();
  fit->cov.setZero();
  for (int k = 0; k < p; ++k) {
    fit->c[cols[k]] = cs[k] / scale[k];
    for (int l = 0; l < p; ++l) fit->cov(cols[k], cols[l]) = covs(k, l) / (scale[k] * scale[l]);
  }
  fit->chi2 = (as * cs - b).squaredNorm();
}

// The whitening of the points at a model (squared terms, negative ones taken
// as 0): C(model) scaled to a correlation matrix (the diagonal spans many
// decades), then its Cholesky factor. A model whose covariance is singular (a
// term alone that leaves the points' covariance rank deficient, or all terms
// at 0) gains the white term of the start's scale, whose covariance is
// positive definite: the step's weights are then still those of a model near
// the current one.
bool Whiten(const AllanCovariance& covariance, Eigen::Vector4d model, double white_floor,
            const Eigen::MatrixXd& x, const Eigen::VectorXd& y, Eigen::MatrixXd* a,
            Eigen::VectorXd* b) {
  const int n = static_cast<int>(y.size());
  for (int attempt = 0; attempt < 2; ++attempt) {
    if (attempt == 1) model[kWhite] = std::max(model[kWhite], white_floor);
    if (model.isZero()) continue;
    const Eigen::MatrixXd c = covariance.At(model);
    Eigen::VectorXd d(n);
    for (int j = 0; j < n; ++j) d[j] = 1.0 / std::sqrt(std::max(c(j, j), 1e-300));
    const Eigen::LLT<Eigen::MatrixXd> llt(d.asDiagonal() * c * d.asDiagonal());
    if (llt.info() != Eigen::Success) continue;
    *a = llt.matrixL().solve(d.asDiagonal() * x);
    *b = llt.matrixL().solve(d.cwiseProduct(y));
    if (a->allFinite() && b->allFinite()) return true;
  }
  return false;
}

// Generalised least squares of the points' AVAR on the active terms: the
// fixed point c = GLS(C(c)), C the points' covariance at the model c
// (negative squares taken as 0), iterated from a fit of the relative
// residuals. Each step moves towards the refit by a factor lambda, halved
// when a step is not shorter than the one before (the undamped iteration can
// cycle), doubled back towards 1 when it is; converged when no term moves by
// more than kGlsTolerance of its sigma. chi2 = r^T C^-1 r. A fit that does not
// converge says why (fit.failure); it is never returned as if it had.
GlsFit FitActive(const std::vector<AllanPoint>& pts, int axis, const std::vector<bool>& active,
                 const AllanCovariance& covariance) {
  std::vector<int> cols;
  for (int t = 0; t < kTerms; ++t)
    if (active[t]) cols.push_back(t);
  const int p = static_cast<int>(cols.size()), n = static_cast<int>(pts.size());
  Eigen::MatrixXd x(n, p);
  Eigen::VectorXd y(n);
  for (int j = 0; j < n; ++j) {
    const Eigen::Vector4d g = Regressors(pts[j].tau_s);
    for (int k = 0; k < p; ++k) x(j, k) = g[cols[k]];
    y[j] = pts[j].adev[axis] * pts[j].adev[axis];
  }
  GlsFit fit;
  fit.dof = n - p;
  const Eigen::VectorXd w0 = y.cwiseInverse();
  SolveWhitened(w0.asDiagonal() * x, w0.cwiseProduct(y), cols, &fit);
  // The white term that alone fits the points' scale (relative residuals):
  // the covariance's floor when the model's own is singular.
  double white_floor = 0.0;
  for (int j = 0; j < n; ++j) white_floor += y[j] * pts[j].tau_s / n;
  white_floor *= 1e-3;
  Eigen::Vector4d c = fit.c;
  double lambda = 1.0, last_step = std::numeric_limits<double>::infinity();
  for (int iter = 0; iter < kGlsIterations; ++iter) {
    Eigen::MatrixXd a;
    Eigen::VectorXd b;
    if (!Whiten(covariance, c.cwiseMax(0.0), white_floor, x, y, &a, &b)) {
      fit.converged = false;
      fit.failure = "the points' covariance at the model is not positive definite";
      return fit;
    }
    SolveWhitened(a, b, cols, &fit);
    double step = 0.0;  // the refit's move, in sigmas of the terms
    for (int t : cols)
      step = std::max(step, std::abs(fit.c[t] - c[t]) / std::sqrt(std::max(fit.cov(t, t), 1e-300)));
    if (!std::isfinite(step)) break;
    if (step <= kGlsTolerance) {
      fit.converged = true;
      return fit;
    }
    lambda = step < last_step ? std::min(1.0, 2.0 * lambda) : std::max(1.0 / 64, 0.5 * lambda);
    last_step = step;
    c += lambda * (fit.c - c);
  }
  fit.converged = false;
  char why[160];
  std::snprintf(why, sizeof why,
                "the GLS iteration did not converge in %d steps (last step %.2g sigma)",
                kGlsIterations, last_step);
  fit.failure = why;
  return fit;
}

}  // namespace

double AxisNoise::Avar(double tau_s) const {
  const Eigen::Vector4d g = Regressors(tau_s);
  double v = 0.0;
  for (int t = 0; t < kTerms; ++t) v += g[t] * TermValue(*this, t) * TermValue(*this, t);
  return v;
}

AxisNoise FitNoiseTerms(const std::vector<AllanPoint>& points, int axis) {
  return FitNoiseTerms(points, axis, AllanCovariance(points));
}

namespace {

// The fitted terms from the fit: values, sigmas (widened), the correlation and
// the floor's tau.
AxisNoise TermsFromFit(const GlsFit& fit, const std::vector<bool>& active, double widen,
                       const std::vector<AllanPoint>& pts) {
  AxisNoise out;
  NoiseTerm* terms[kTerms] = {&out.quantization, &out.white, &out.bias_instability,
                              &out.random_walk};
  for (int t = 0; t < kTerms; ++t) {
    if (!active[t]) continue;
    terms[t]->present = true;
    terms[t]->value = std::sqrt(fit.c[t]);
    terms[t]->sigma = widen * std::sqrt(fit.cov(t, t)) / (2.0 * terms[t]->value);
    for (int u = 0; u < kTerms; ++u)
      if (active[u])
        out.correlation(t, u) = fit.cov(t, u) / std::sqrt(fit.cov(t, t) * fit.cov(u, u));
  }
  out.chi2 = fit.chi2;
  out.dof = fit.dof;
  out.converged = fit.converged;
  out.fit_failure = fit.failure;
  out.widened = widen;
  if (out.bias_instability.present) {
    // The floor: the smallest fitted sigma_A over the points' tau range.
    const double lo = std::log(pts.front().tau_s), hi = std::log(pts.back().tau_s);
    double best = out.Avar(pts.front().tau_s);
    out.bias_instability_tau_s = pts.front().tau_s;
    for (int i = 0; i <= 400; ++i) {
      const double tau = std::exp(lo + (hi - lo) * i / 400.0);
      if (out.Avar(tau) < best) best = out.Avar(tau), out.bias_instability_tau_s = tau;
    }
  }
  return out;
}

}  // namespace

AxisNoise FitNoiseTerms(const std::vector<AllanPoint>& points, int axis,
                        const AllanCovariance& covariance) {
  std::vector<AllanPoint> pts;
  std::vector<int> keep;
  for (size_t i = 0; i < points.size(); ++i)
    if (points[i].adev[axis] > 0 && std::isfinite(points[i].adev[axis]))
      pts.push_back(points[i]), keep.push_back(static_cast<int>(i));
  std::vector<bool> active(kTerms, true);
  // Fewer points than terms: keep white and flicker, the terms of short logs.
  if (pts.size() < 5) active[kQuant] = active[kWalk] = false;
  if (pts.size() < 3) return AxisNoise();
  // The covariance of the points kept (all of them, usually: no copy).
  const AllanCovariance* cov = &covariance;
  AllanCovariance subset;
  if (static_cast<int>(keep.size()) != covariance.size()) {
    subset = AllanCovariance(pts);
    cov = &subset;
  }
  for (;;) {
    const GlsFit fit = FitActive(pts, axis, active, *cov);
    const bool significant =
        fit.dof > 0 && fit.chi2 > Chi2Quantile(kBirgeQuantile, static_cast<double>(fit.dof));
    const double widen = significant ? std::sqrt(fit.chi2 / fit.dof) : 1.0;
    // A term whose square is below its own sigma (the term below twice its
    // sigma) is not supported by the data.
    int worst = -1;
    double worst_z = 1.0;
    for (int t = 0; t < kTerms; ++t) {
      if (!active[t]) continue;
      const double z = fit.c[t] / (widen * std::sqrt(std::max(fit.cov(t, t), 1e-300)));
      if (z < worst_z) worst_z = z, worst = t;
    }
    if (worst < 0) return TermsFromFit(fit, active, widen, pts);
    active[worst] = false;
    if (std::count(active.begin(), active.end(), true) == 0) return AxisNoise();
  }
}

AllanAnalysis AnalyzeAllan(const AllanAccumulator& acc, double sample_interval_s,
                           const AllanOptions& options) {
  AllanAnalysis a;
  a.samples = acc.samples();
  a.sample_interval_s = sample_interval_s;
  for (const auto& o : acc.Octaves()) {
    AllanPoint p;
    p.tau_s = double(o.m) * sample_interval_s;
    p.m = o.m;
    p.stride = o.stride;
    p.terms = o.terms;
    p.adev = o.avar.cwiseSqrt();
    a.points.push_back(p);
  }
  // One covariance basis for the three axes (it depends on the octaves only).
  const AllanCovariance covariance(a.points);
  const double n_base = double(a.samples);
  for (int axis = 0; axis < 3; ++axis) {
    const AxisNoise model = FitNoiseTerms(a.points, axis, covariance);
    a.axis[axis] = model;
    if (!model.converged)
      a.warnings.push_back(std::string("axis ") + "xyz"[axis] +
                           ": the noise fit did not converge: " + model.fit_failure);
    // EDF: 2 AVAR^2 / Var(AVAR) of the model (the covariance's diagonal).
    const Eigen::MatrixXd c = covariance.At(model);
    const double lo_p = 0.5 * (1.0 + options.confidence), hi_p = 0.5 * (1.0 - options.confidence);
    for (size_t j = 0; j < a.points.size(); ++j) {
      AllanPoint& p = a.points[j];
      const double v = model.Avar(p.tau_s);
      double edf = model.any() && c(j, j) > 0 ? 2.0 * v * v / c(j, j) : 0.0;
      if (!(edf >= 1.0) || !std::isfinite(edf))
        edf = model.any()
                  ? 1.0
                  : WhiteFmEdf(std::floor(n_base / double(p.stride)) + 1.0, double(p.m / p.stride));
      p.edf[axis] = edf;
      p.lo[axis] = p.adev[axis] * std::sqrt(edf / Chi2Quantile(lo_p, edf));
      p.hi[axis] = p.adev[axis] * std::sqrt(edf / Chi2Quantile(hi_p, edf));
    }
  }
  if (a.points.size() < 3) a.warnings.push_back("fewer than 3 averaging times: no noise terms");
  return a;
}

Status AllanOptions::Validate() const {
  std::vector<std::string> bad;
  if (!(rate_hz >= 0.0 && std::isfinite(rate_hz))) bad.push_back("--rate must be >= 0 and finite");
  if (std::isnan(from_s) || std::isnan(to_s) || !(from_s < to_s))
    bad.push_back("--from-s must be below --to-s");
  if (overlap_points < 1 || overlap_points > (1 << 20) ||
      (overlap_points & (overlap_points - 1)) != 0)
    bad.push_back("overlap_points must be a power of two in 1..2^20");
  if (!(confidence > 0.0 && confidence < 1.0)) bad.push_back("--confidence must be in (0, 1)");
  if (format != "auto" && format != "csv" && format != "imu_tk")
    bad.push_back("--format must be auto, csv or imu_tk, found '" + format + "'");
  if (bad.empty()) return Status::Ok();
  std::string msg;
  for (const auto& b : bad) msg += (msg.empty() ? "" : "\n") + b;
  return InvalidInput(msg);
}

namespace {

// The rows of the log (time_s or NaN, vx, vy, vz, ...) from its format.
Expected<ContinuousReadFn> LogReader(const std::string& path, const std::string& format,
                                     const CsvColumns& columns) {
  std::string f = format;
  if (f == "auto") {
    auto sniffed = SniffLogFormat(path);
    if (!sniffed.ok()) return sniffed.status();
    f = *sniffed;
  }
  if (f == "csv") return ContinuousCsvReader(path, columns);
  return ContinuousReadFn(
      [path](const CsvRowFn& fn, CsvHeaderInfo*) { return ReadImuTkText(path, fn); });
}

// The time range of the longest still interval (static_detect.h on the log).
Status LongestStill(const std::string& path, const AllanOptions& o, const ContinuousReadFn& read,
                    double* from_s, double* to_s) {
  StaticDetectOptions so;
  so.rate_hz = o.rate_hz;
  so.min_orientations = 1;  // a static log holds one orientation: any still stretch will do
  Scheme scheme;
  auto det = DetectStaticIntervals(path, so, read, &scheme);
  if (!det.ok()) return det.status();
  double longest = -1.0;
  for (const auto& iv : det->intervals) {
    if (!iv.rejected.empty()) continue;
    if (iv.used_end_s - iv.used_start_s > longest) {
      longest = iv.used_end_s - iv.used_start_s;
      *from_s = iv.used_start_s, *to_s = iv.used_end_s;
    }
  }
  if (longest < 0) return InvalidInput(path + ": no still interval found (--longest-still)");
  return Status::Ok();
}

}  // namespace

Expected<AllanAnalysis> AnalyzeAllanLog(const std::string& path, const AllanOptions& options) {
  if (Status s = options.Validate(); !s.ok()) return s;
  auto read = LogReader(path, options.format, options.columns);
  if (!read.ok()) return read.status();
  double from_s = options.from_s, to_s = options.to_s;
  if (options.longest_still) {
    if (Status s = LongestStill(path, options, *read, &from_s, &to_s); !s.ok()) return s;
  }
  AllanAccumulator acc(options.overlap_points);
  long index = 0, used_lines = 0, repeated = 0;
  double first_t = NAN, last_t = NAN, max_step = 0.0;
  bool has_time = false;
  long first_line = 0;
  CsvHeaderInfo header;
  Status s = (*read)(
      [&](const CsvRow& r) -> Status {
        double t = r.values[0];
        if (index == 0) {
          has_time = !std::isnan(t);
          first_line = r.line;
          if (!has_time && !(options.rate_hz > 0))
            return InvalidInput(path + ": no time_s column: give the sample rate (--rate HZ)");
        }
        if (!has_time) t = double(index) / options.rate_hz;
        ++index;
        if (std::isnan(t)) return InvalidInput(path + ":" + std::to_string(r.line) + ": no time");
        if (t < from_s || t > to_s) return Status::Ok();
        if (used_lines > 0) {
          if (t < last_t)
            return InvalidInput(path + ":" + std::to_string(r.line) + ": time goes backwards (" +
                                std::to_string(t) + " s after " + std::to_string(last_t) + " s)");
          if (t == last_t) ++repeated;
          max_step = std::max(max_step, t - last_t);
        } else {
          first_t = t;
        }
        last_t = t;
        ++used_lines;
        acc.Add(r.values + 1);
        return Status::Ok();
      },
      &header);
  if (!s.ok()) return s;
  (void)first_line;
  if (acc.samples() < 16)
    return InvalidInput(path + ": " + std::to_string(acc.samples()) +
                        " samples in the range used: at least 16 needed for an Allan deviation");
  const double tau0 = (last_t - first_t) / double(acc.samples() - 1);
  if (!(tau0 > 0))
    return InvalidInput(path + ": the samples used span no time: no sample interval");
  AllanAnalysis a = AnalyzeAllan(acc, tau0, options);
  for (const AllanPoint& p : a.points) {
    if (!p.adev.allFinite()) {
      return InvalidInput(path + ": the Allan sums overflow at tau " + FormatDouble(p.tau_s) +
                          " s: the values are too large for double precision; give them in a "
                          "smaller unit");
    }
  }
  a.source = path;
  a.start_s = first_t;
  a.end_s = last_t;
  if (max_step > 2.0 * tau0) {
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "the longest time step (%.6g s) is over twice the mean (%.6g s): the Allan "
                  "deviation assumes a uniform rate",
                  max_step, tau0);
    a.warnings.push_back(buf);
  }
  if (repeated > 0)
    a.warnings.push_back(std::to_string(repeated) + " repeated time stamps (coarse clock)");
  return a;
}

}  // namespace abical
