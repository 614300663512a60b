// The covariance of the octave Allan-variance estimates for Gaussian noise of
// the model (allan.h AllanCovariance; docs/noise.md derives it).
//
// In sample units (S_i = sum_{j<i} y_j, the accumulator's sums) each estimate
// is AVAR_a = sum_k d^a_k^2 / n_a, n_a = 2 m_a^2 M_a, with the second
// differences d^a_k = S_{u+2m} - 2 S_{u+m} + S_u at the starts u = s_a k. For
// Gaussian noise Cov(AVAR_a, AVAR_b) = 2 / (n_a n_b) sum_{k,l} Cov(d^a_k, d^b_l)^2,
// and Cov(d^a_u, d^b_u') = f(u - u') = sum_{p,q} c_p c_q K(u - u' + p m_a - q m_b)
// (c = 1, -2, 1) with K a generalised covariance of S (second differences
// annihilate polynomials of degree 1, so K is defined up to those). Per unit
// squared term:
//   quantisation Q^2: K(t) = delta(t) / tau0^2        (S = phase / tau0, white)
//   white N^2:        K(t) = -|t| / (2 tau0)          (sigma^2 = N^2 / tau0 per sample)
//   flicker B^2:      K(t) = t^2 ln|t| / (2 pi)       (AVAR = 4 ln 2 / (2 pi) = 2 ln 2 / pi)
//   random walk K^2:  K(t) = tau0 |t|^3 / 12          (AVAR = K^2 m tau0 / 3 = K^2 tau / 3)
// The double sum depends on the lag only: sum_j count(j) f(s_a j)^2, count(j)
// the pairs (k, l) with k - r l = j (r = s_b / s_a). f is a polynomial (white,
// random walk, quantisation: zero) or analytic (flicker) between 9 break
// points, count piecewise linear (in the mean) between 4: the lags within
// kDense of a break point are summed exactly, the gaps between by the midpoint
// rule's integral (Gauss-Legendre on geometrically growing pieces) with the
// first Euler-Maclaurin correction. Accuracy against the exact double sum:
// tests/allan_test.cc (Allan.CovarianceEqualsTheExactDoubleSum).
#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "abical/noise.h"

namespace abical {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr long kDense = 16;  // lags summed exactly on each side of a break point
constexpr int kQ = 0, kN = 1, kB = 2, kK = 3;

// Second difference at step h, centred at v, of t^2 ln|t| less its constant
// 3 h^2 (annihilated by the outer difference), without the cancellation of
// large terms: 2 h^2 ln|v| + R(v) for |v| > 2 h (R its series in (h/v)^2).
double FlickerSecond(double v, double h) {
  const double av = std::abs(v);
  if (av <= 2.0 * h) {
    auto k = [](double t) { return t == 0.0 ? 0.0 : t * t * std::log(std::abs(t)); };
    return k(v - h) - 2.0 * k(v) + k(v + h) - 3.0 * h * h;
  }
  return 2.0 * h * h * std::log(av);  // the caller adds FlickerRemainder
}
// R(v) = -4 h^2 sum_{n>=2} (h/v)^(2n-2) / (2n (2n-1) (2n-2)), |v| > 2 h.
double FlickerRemainder(double v, double h) {
  static constexpr std::array<double, 40> coef = [] {
    std::array<double, 40> c{};
    for (int n = 2; n < 40; ++n) c[n] = 1.0 / (2.0 * n * (2.0 * n - 1.0) * (2.0 * n - 2.0));
    return c;
  }();
  const double x2 = (h / v) * (h / v);
  double sum = 0.0, p = x2;
  for (int n = 2; n < 40; ++n) {
    const double term = p * coef[n];
    sum += term;
    if (term < 1e-18 * sum) break;
    p *= x2;
  }
  return -4.0 * h * h * sum;
}

double Cube(double x) { return x * x * x; }  // of |x| where the caller wants it

// f per unit squared term at the lag L (samples): Cov(d^a_u, d^b_{u-L}).
void CovD(double lag, double ma, double mb, double tau0, double f[4]) {
  const double h = ma;
  double v[3];
  for (int q = 0; q < 3; ++q) v[q] = lag + ma - q * mb;
  const double c[3] = {1.0, -2.0, 1.0};
  f[kQ] = f[kN] = f[kB] = f[kK] = 0.0;
  bool far = true;
  for (int q = 0; q < 3; ++q) {
    const double av = std::abs(v[q]);
    // Quantisation: the second difference of a delta (integer lags only).
    if (av == h) f[kQ] += c[q];
    if (av == 0.0) f[kQ] -= 2.0 * c[q];
    if (av < h) f[kN] += c[q] * (-(h - av)) / tau0;
    f[kK] += c[q] * tau0 *
             (av >= h ? av * h * h / 2.0
                      : (Cube(std::abs(v[q] - h)) - 2.0 * av * av * av + Cube(v[q] + h)) / 12.0);
    far = far && av > 2.0 * h;
  }
  f[kQ] /= tau0 * tau0;
  double fb = 0.0;
  if (far && std::abs(v[1]) > 2.0 * mb) {
    const double x = mb / v[1];
    fb = 2.0 * h * h * std::log1p(-x * x);
  } else {
    for (int q = 0; q < 3; ++q) fb += c[q] * FlickerSecond(v[q], h);
  }
  for (int q = 0; q < 3; ++q)
    if (std::abs(v[q]) > 2.0 * h) fb += c[q] * FlickerRemainder(v[q], h);
  f[kB] = fb / (2.0 * kPi);
}

struct Octave {
  double m, s, terms;
};

// The pairs (k, l), 0 <= k < Ma, 0 <= l < Mb, with k - r l = j: exact at an
// integer j, its mean over r consecutive lags (floor x -> x - (r - 1) / 2r)
// between break points.
double Count(double j, double r, double ma, double mb, bool exact) {
  const double off = exact ? 0.0 : (r - 1.0) / (2.0 * r);
  const double lower = j >= 0 ? 0.0 : (exact ? std::ceil(-j / r) : -j / r + off);
  const double top = exact ? std::floor((ma - 1.0 - j) / r) : (ma - 1.0 - j) / r - off;
  const double upper = std::min(mb - 1.0, top);
  return std::max(0.0, upper - lower + 1.0);
}

// sum_j count(j) f_t f_u over the lags of the pair (a, b), m_a <= m_b.
Eigen::Matrix4d PairSum(const Octave& a, const Octave& b, double tau0) {
  const double r = b.s / a.s;
  const double jlo = -r * (b.terms - 1.0), jhi = a.terms - 1.0;
  Eigen::Matrix4d sum = Eigen::Matrix4d::Zero();
  auto h = [&](double j, bool exact, Eigen::Matrix4d* out, double weight) {
    double f[4];
    CovD(j * a.s, a.m, b.m, tau0, f);
    const double w = weight * Count(j, r, a.terms, b.terms, exact);
    if (w == 0.0) return;
    const Eigen::Map<const Eigen::Vector4d> fv(f);
    *out += w * fv * fv.transpose();
  };
  std::vector<double> bps = {jlo, 0.0, a.terms - 1.0 - r * (b.terms - 1.0), jhi};
  for (int q = 0; q < 3; ++q)
    for (int e = 0; e < 3; ++e) bps.push_back((q * b.m - e * a.m) / a.s);
  for (double& bp : bps) bp = std::min(jhi, std::max(jlo, bp));
  std::sort(bps.begin(), bps.end());
  // Windows [bp - kDense, bp + kDense], merged; exact sums inside, quadrature between.
  double next = jlo;  // first lag not yet summed
  size_t i = 0;
  while (i < bps.size()) {
    double w0 = std::max(next, bps[i] - kDense), w1 = std::min(jhi, bps[i] + kDense);
    while (i + 1 < bps.size() && bps[i + 1] - kDense <= w1 + 1)
      w1 = std::min(jhi, bps[++i] + kDense);
    ++i;
    if (w0 > next) {
      // The gap [next, w0 - 1]: sum_j h(j) = integral over [next - 1/2, w0 - 1/2]
      // - (h'(B) - h'(A)) / 24 (the midpoint rule's Euler-Maclaurin term).
      const double A = next - 0.5, B = w0 - 0.5, mid = 0.5 * (A + B);
      static const double x8[4] = {0.1834346424956498, 0.5255324099163290, 0.7966664774136267,
                                   0.9602898564975363};
      static const double w8[4] = {0.3626837833783620, 0.3137066458778873, 0.2223810344533745,
                                   0.1012285362903763};
      auto piece = [&](double x0, double x1) {
        const double c = 0.5 * (x0 + x1), half = 0.5 * (x1 - x0);
        for (int k = 0; k < 4; ++k) {
          h(c - half * x8[k], false, &sum, half * w8[k]);
          h(c + half * x8[k], false, &sum, half * w8[k]);
        }
      };
      double step = kDense, x = A;
      while (x + step < mid) piece(x, x + step), x += step, step *= 2;
      piece(x, mid);
      step = kDense, x = B;
      while (x - step > mid) piece(x - step, x), x -= step, step *= 2;
      piece(mid, x);
      const double d = 0.25;
      h(B + d, false, &sum, -1.0 / (24.0 * 2.0 * d));
      h(B - d, false, &sum, 1.0 / (24.0 * 2.0 * d));
      h(A + d, false, &sum, 1.0 / (24.0 * 2.0 * d));
      h(A - d, false, &sum, -1.0 / (24.0 * 2.0 * d));
    }
    for (double j = w0; j <= w1; ++j) h(j, true, &sum, 1.0);
    next = w1 + 1;
  }
  return sum;
}

}  // namespace

AllanCovariance::AllanCovariance(const std::vector<AllanPoint>& points) {
  n_ = static_cast<int>(points.size());
  blocks_.assign(static_cast<size_t>(n_) * n_, Eigen::Matrix4d::Zero());
  std::vector<Octave> oct;
  for (const auto& p : points) oct.push_back({double(p.m), double(p.stride), double(p.terms)});
  const double tau0 = n_ > 0 ? points[0].tau_s / double(points[0].m) : 1.0;
  for (int i = 0; i < n_; ++i) {
    for (int j = i; j < n_; ++j) {
      const bool ij = oct[i].m <= oct[j].m;
      const Octave& a = ij ? oct[i] : oct[j];
      const Octave& b = ij ? oct[j] : oct[i];
      const double na = 2.0 * a.m * a.m * a.terms, nb = 2.0 * b.m * b.m * b.terms;
      const Eigen::Matrix4d block = 2.0 * PairSum(a, b, tau0) / (na * nb);
      blocks_[i * n_ + j] = blocks_[j * n_ + i] = block;
    }
  }
}

Eigen::MatrixXd AllanCovariance::At(const Eigen::Vector4d& squared_terms) const {
  Eigen::MatrixXd c(n_, n_);
  for (int i = 0; i < n_; ++i)
    for (int j = 0; j < n_; ++j) c(i, j) = squared_terms.dot(blocks_[i * n_ + j] * squared_terms);
  return c;
}

Eigen::MatrixXd AllanCovariance::At(const AxisNoise& model) const {
  auto sq = [](const NoiseTerm& t) { return t.present ? t.value * t.value : 0.0; };
  return At(Eigen::Vector4d(sq(model.quantization), sq(model.white), sq(model.bias_instability),
                            sq(model.random_walk)));
}

}  // namespace abical
