#include "util/stats.h"

#include <cmath>
#include <limits>

namespace abical {
namespace {

// Regularised lower incomplete gamma P(a, x) by its series (x < a + 1) and
// upper Q(a, x) by Lentz's continued fraction otherwise.
double GammaPSeries(double a, double x) {
  double sum = 1.0 / a, term = sum, ap = a;
  for (int n = 0; n < 10000; ++n) {
    ap += 1.0;
    term *= x / ap;
    sum += term;
    if (std::abs(term) < std::abs(sum) * 1e-16) break;
  }
  return sum * std::exp(-x + a * std::log(x) - std::lgamma(a));
}

double GammaQContinuedFraction(double a, double x) {
  constexpr double kTiny = 1e-300;
  double b = x + 1.0 - a, c = 1.0 / kTiny, d = 1.0 / b, h = d;
  for (int i = 1; i < 10000; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < kTiny) d = kTiny;
    c = b + an / c;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    const double del = d * c;
    h *= del;
    if (std::abs(del - 1.0) < 1e-16) break;
  }
  return std::exp(-x + a * std::log(x) - std::lgamma(a)) * h;
}

}  // namespace

double Chi2SurvivalFunction(double x, double dof) {
  if (!(dof > 0.0)) return std::numeric_limits<double>::quiet_NaN();
  if (x <= 0.0) return 1.0;
  const double a = 0.5 * dof, z = 0.5 * x;
  if (z < a + 1.0) return 1.0 - GammaPSeries(a, z);
  return GammaQContinuedFraction(a, z);
}

double Chi2Quantile(double p, double dof) {
  // Bisection on the survival function: monotone and cheap enough.
  double lo = 0.0, hi = dof + 10.0 * std::sqrt(2.0 * dof) + 100.0;
  while (1.0 - Chi2SurvivalFunction(hi, dof) < p) hi *= 2.0;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    // lo and hi adjacent doubles: the remaining rounds would change nothing.
    if (mid == lo || mid == hi) break;
    if (1.0 - Chi2SurvivalFunction(mid, dof) < p) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  return 0.5 * (lo + hi);
}

NormalRng::NormalRng(uint64_t seed) {
  uint64_t z = seed;
  for (auto& s : s_) {
    z += 0x9e3779b97f4a7c15ULL;
    uint64_t x = z;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
    s = x ^ (x >> 31);
  }
}

double Chi2Draw(NormalRng& rng, double dof) {
  double shape = 0.5 * dof;
  double boost = 1.0;  // shapes below 1: Gamma(a) = Gamma(a + 1) U^(1/a)
  if (shape < 1.0) {
    double u = rng.Uniform();
    while (u == 0.0) u = rng.Uniform();
    boost = std::pow(u, 1.0 / shape);
    shape += 1.0;
  }
  const double d = shape - 1.0 / 3.0;
  const double c = 1.0 / std::sqrt(9.0 * d);
  while (true) {
    double x, v;
    do {
      x = rng.Normal();
      v = 1.0 + c * x;
    } while (v <= 0.0);
    v = v * v * v;
    const double u = rng.Uniform();
    const double x2 = x * x;
    if (u < 1.0 - 0.0331 * x2 * x2 ||
        (u > 0.0 && std::log(u) < 0.5 * x2 + d * (1.0 - v + std::log(v)))) {
      return 2.0 * d * v * boost;
    }
  }
}

}  // namespace abical
