// The covariance of the position means' errors (noise/mean_covariance.h).
#include "noise/mean_covariance.h"

#include <algorithm>
#include <cmath>

namespace abical {
namespace {

constexpr double kPiValue = 3.14159265358979323846;

double Value(const NoiseTerm& t) { return t.present ? t.value : 0.0; }

// G of the coloured terms (G'' = K_y, G even, G(0) = 0).
double ColouredG(double b2_over_pi, double k2, double t) {
  const double a = std::abs(t);
  if (a == 0.0) return 0.0;
  return -0.5 * b2_over_pi * a * a * std::log(a) - k2 * a * a * a / 12.0;
}

}  // namespace

double ColouredMeanCovariance(const AxisNoise& noise, TimeSpan i, TimeSpan j) {
  const double b = Value(noise.bias_instability), k = Value(noise.random_walk);
  const double b2 = b * b / kPiValue, k2 = k * k;
  if (b2 == 0.0 && k2 == 0.0) return 0.0;
  auto g = [&](double t) { return ColouredG(b2, k2, t); };
  const double s = g(i.last_s - j.first_s) - g(i.first_s - j.first_s) - g(i.last_s - j.last_s) +
                   g(i.first_s - j.last_s);
  return s / (i.Length() * j.Length());
}

Eigen::MatrixXd MeanErrorCovariance(const AxisNoise& noise, const std::vector<TimeSpan>& spans) {
  const int n = static_cast<int>(spans.size());
  Eigen::MatrixXd s = Eigen::MatrixXd::Zero(n, n);
  if (n == 0) return s;
  TimeSpan run = spans.front();
  for (const TimeSpan& t : spans) {
    run.first_s = std::min(run.first_s, t.first_s);
    run.last_s = std::max(run.last_s, t.last_s);
  }
  // Times from the run's start: C depends on differences only, and small
  // numbers keep them exact.
  std::vector<TimeSpan> rel(spans);
  for (TimeSpan& t : rel) t.first_s -= run.first_s, t.last_s -= run.first_s;
  const TimeSpan r{0.0, run.last_s - run.first_s};
  const bool coloured = Value(noise.bias_instability) > 0.0 || Value(noise.random_walk) > 0.0;
  if (coloured) {
    Eigen::VectorXd to_run(n);
    for (int p = 0; p < n; ++p) to_run[p] = ColouredMeanCovariance(noise, rel[p], r);
    const double rr = ColouredMeanCovariance(noise, r, r);
    for (int p = 0; p < n; ++p) {
      for (int q = p; q < n; ++q) {
        s(p, q) = ColouredMeanCovariance(noise, rel[p], rel[q]) - to_run[p] - to_run[q] + rr;
        s(q, p) = s(p, q);
      }
    }
  }
  const double w = Value(noise.white), qn = Value(noise.quantization);
  for (int p = 0; p < n; ++p) {
    const double l = rel[p].Length();
    s(p, p) += w * w / l + 2.0 * qn * qn / (l * l);
  }
  return s;
}

TimeSpan SampleSpan(double time_first_s, double time_last_s, long count) {
  const double tau0 = (time_last_s - time_first_s) / static_cast<double>(count - 1);
  return {time_first_s - 0.5 * tau0, time_last_s + 0.5 * tau0};
}

}  // namespace abical
