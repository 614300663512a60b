// Small statistics helpers.
#ifndef ABICAL_STATS_H_
#define ABICAL_STATS_H_

#include <cstdint>

namespace abical {

// P(X > x) for X ~ chi-square with `dof` degrees of freedom.
double Chi2SurvivalFunction(double x, double dof);
// Quantile: the x with P(X <= x) = p.
double Chi2Quantile(double p, double dof);

// A reproducible normal generator (the same numbers on every platform and
// standard library, unlike std::normal_distribution): SplitMix64 seeding a
// xoshiro256** stream, Marsaglia's polar method.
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

}  // namespace abical

#endif  // ABICAL_STATS_H_
