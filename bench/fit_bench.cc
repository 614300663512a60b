// Fits on simulated runs: the paper's linear fit and the full Ceres fit with
// covariance, for 8, 16 and 32 positions.
#include <benchmark/benchmark.h>

#include "abical/simulate.h"
#include "estimation/fit.h"
#include "estimation/linear_fit.h"

namespace abical {
namespace {

Scheme GridScheme(int n) {
  // n positions: tilts spread over the circle, four rotary angles each.
  Scheme s;
  const int tilts = n / 4;
  for (int t = 0; t < tilts; ++t)
    for (double r : {0.0, 90.0, 180.0, 270.0}) s.positions.push_back({t * 360.0 / tilts + 10.0, r});
  return s;
}

Dataset Data(int n) {
  Calibration truth;
  truth.bias = {1e-3, -2e-3, 5e-4};
  truth.scale = {1.001, 0.999, 1.0005};
  truth.mis = {1e-4, -2e-4, 1.5e-4, 5e-5, -1e-4, 2e-4};
  truth.table = {5e-5, -8e-5, 1e-4};
  SimulationOptions o;
  o.samples_per_position = 100;
  o.sigma = 1e-5;
  o.seed = 3;
  return SimulateDataset(truth, n == 8 ? EightPositionScheme() : GridScheme(n), o);
}

void BM_LinearFit(benchmark::State& state) {
  const Dataset d = Data(static_cast<int>(state.range(0)));
  LinearFitOptions o;
  for (auto _ : state) {
    auto r = FitLinear(d, o);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_LinearFit)->Arg(8)->Arg(16)->Arg(32)->Unit(benchmark::kMicrosecond);

void BM_FullFitWithCovariance(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Dataset d = Data(n);
  FullFitOptions o;
  if (n > 8) o.turntable = {pid::kTiltZero, pid::kTiltAxisLevel, pid::kRotaryNonorth};
  for (auto _ : state) {
    auto r = FitFull(d, o);
    if (!r.ok()) state.SkipWithError(r.status().message().c_str());
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_FullFitWithCovariance)->Arg(8)->Arg(16)->Arg(32)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace abical
