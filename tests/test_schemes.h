// Position schemes several tests share (header-only, so that only the tests
// that use them include it).
#ifndef ABICAL_TESTS_TEST_SCHEMES_H_
#define ABICAL_TESTS_TEST_SCHEMES_H_

#include <cstdint>
#include <random>

#include "abical/model.h"

namespace abical::test {

// tilt 0..315 step 45 x rotary 0/90/180/270 (32 positions): every turntable
// error observable.
inline Scheme Grid45() {
  Scheme s;
  s.name = "grid45";
  for (int t = 0; t < 8; ++t)
    for (double r : {0.0, 90.0, 180.0, 270.0}) s.positions.push_back({45.0 * t, r});
  return s;
}

// n positions at random (tilt, rotary), fixed seed: every axis at many levels.
inline Scheme RandomScheme(int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> deg(0.0, 360.0);
  Scheme s;
  s.name = "random";
  for (int k = 0; k < n; ++k) s.positions.push_back({deg(rng), deg(rng)});
  return s;
}

}  // namespace abical::test

#endif  // ABICAL_TESTS_TEST_SCHEMES_H_
