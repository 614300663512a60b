// Small statistics helpers.
#ifndef ABICAL_UTIL_STATS_H_
#define ABICAL_UTIL_STATS_H_

#include <cmath>
#include <cstdint>

namespace abical {

// P(X > x) for X ~ chi-square with `dof` degrees of freedom.
double Chi2SurvivalFunction(double x, double dof);
// Quantile: the x with P(X <= x) = p.
double Chi2Quantile(double p, double dof);

// A reproducible normal generator (the same numbers on every platform and
// standard library, unlike std::normal_distribution): SplitMix64 seeding a
// xoshiro256** stream, Marsaglia's polar method. Defined here, inline: a
// simulation draws millions of them, and the calls (Normal -> Uniform ->
// Next, not inlined across them when they lived in stats.cc) were a third of
// each draw's instructions.
class NormalRng {
 public:
  explicit NormalRng(uint64_t seed);
  double Uniform();  // in [0, 1)
  double Normal();   // N(0, 1)
  uint64_t Next();

 private:
  uint64_t s_[4];
  bool have_spare_ = false;
  double spare_ = 0.0;
};

inline uint64_t NormalRng::Next() {
  auto rotl = [](uint64_t x, int k) { return (x << k) | (x >> (64 - k)); };
  const uint64_t result = rotl(s_[1] * 5, 7) * 9;
  const uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = rotl(s_[3], 45);
  return result;
}

inline double NormalRng::Uniform() { return (Next() >> 11) * 0x1.0p-53; }

inline double NormalRng::Normal() {
  if (have_spare_) {
    have_spare_ = false;
    return spare_;
  }
  double u, v, s;
  do {
    u = 2.0 * Uniform() - 1.0;
    v = 2.0 * Uniform() - 1.0;
    s = u * u + v * v;
  } while (s >= 1.0 || s == 0.0);
  const double m = std::sqrt(-2.0 * std::log(s) / s);
  spare_ = v * m;
  have_spare_ = true;
  return u * m;
}

// A chi-square draw with `dof` > 0 degrees of freedom from `rng`: twice a
// Gamma(dof / 2) draw by Marsaglia and Tsang's method (ACM TOMS 26:363, 2000;
// shapes below 1 through Gamma(a) = Gamma(a + 1) U^(1/a)). About one normal
// and one uniform per draw for the dof of a calibration's positions.
double Chi2Draw(NormalRng& rng, double dof);

}  // namespace abical

#endif  // ABICAL_UTIL_STATS_H_
