// Private to the library: golden-section search for the maximum of a
// unimodal function on [a, b], to an interval of `tolerance`.
#ifndef ABICAL_UTIL_GOLDEN_SECTION_H_
#define ABICAL_UTIL_GOLDEN_SECTION_H_

#include <cmath>

namespace abical {

template <typename F>
double GoldenSectionMax(F&& f, double a, double b, double tolerance) {
  const double r = (std::sqrt(5.0) - 1.0) / 2.0;
  double c = b - r * (b - a), d = a + r * (b - a);
  double fc = f(c), fd = f(d);
  while (b - a > tolerance) {
    if (fc > fd) {
      b = d;
      d = c;
      fd = fc;
      c = b - r * (b - a);
      fc = f(c);
    } else {
      a = c;
      c = d;
      fc = fd;
      d = a + r * (b - a);
      fd = f(d);
    }
  }
  return 0.5 * (a + b);
}

}  // namespace abical

#endif  // ABICAL_UTIL_GOLDEN_SECTION_H_
