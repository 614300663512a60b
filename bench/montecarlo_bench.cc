// The observability check, and Monte Carlo throughput: full fits (15
// parameters with covariance) of freshly simulated 16-position runs per
// second on every core.
#include <benchmark/benchmark.h>

#include <sys/resource.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include "abical/simulate.h"
#include "estimation/fit.h"
#include "noise/observation_noise.h"

namespace abical {
namespace {

Scheme Grid(int n) {
  // n positions: tilts spread over the circle, four rotary angles each.
  Scheme s;
  const int tilts = n / 4;
  for (int t = 0; t < tilts; ++t)
    for (double r : {0.0, 90.0, 180.0, 270.0}) s.positions.push_back({t * 360.0 / tilts + 10.0, r});
  return s;
}

Calibration Truth() {
  Calibration c;
  c.bias = {1e-3, -2e-3, 5e-4};
  c.scale = {1.001, 0.999, 1.0005};
  c.mis = {1e-4, -2e-4, 1.5e-4, 5e-5, -1e-4, 2e-4};
  c.table = {5e-5, -8e-5, 1e-4};
  return c;
}

const std::vector<ParamId> kTable = {pid::kTiltZero, pid::kTiltAxisLevel, pid::kRotaryNonorth};

void BM_ObservabilityCheck(benchmark::State& state) {
  const Scheme s = Grid(static_cast<int>(state.range(0)));
  const std::vector<Eigen::Matrix3d> cov =
      PlannedObservationNoise(s.positions, Truth(), 1e-5, 100, 0.0);
  std::vector<ParamId> requested;
  for (ParamId id : TriadLinearParams()) requested.push_back(id);
  requested.insert(requested.end(), kTable.begin(), kTable.end());
  for (auto _ : state) {
    ObservabilityCheck c = CheckObservability(s.positions, cov, Truth(), requested);
    benchmark::DoNotOptimize(c);
  }
}
BENCHMARK(BM_ObservabilityCheck)->Arg(8)->Arg(16)->Arg(32)->Unit(benchmark::kMicrosecond);

// Each thread simulates and fits its own trials (no shared state but the
// counter); the figure is fits per second of wall time.
void BM_MonteCarloFitsPerSecond(benchmark::State& state) {
  const int threads = static_cast<int>(std::thread::hardware_concurrency());
  const int per_thread = static_cast<int>(state.range(0));
  const Scheme scheme = Grid(16);
  FullFitOptions fo;
  fo.turntable = kTable;
  fo.diagnostics = false;  // as RunMonteCarlo's trials
  long fits = 0;
  double wall = 0.0;
  std::atomic<int> failed{0};
  auto process_cpu_s = [] {
    struct rusage ru {};
    ::getrusage(RUSAGE_SELF, &ru);
    return static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
           1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
  };
  const double cpu0 = process_cpu_s();
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t) {
      pool.emplace_back([&, t] {
        for (int i = 0; i < per_thread; ++i) {
          SimulationOptions so;
          so.seed = 1000003ull * static_cast<uint64_t>(t) + static_cast<uint64_t>(i) + 1;
          auto r = FitFull(SimulateDatasetStatistics(Truth(), scheme, so), fo);
          if (!r.ok()) ++failed;
        }
      });
    }
    for (auto& th : pool) th.join();
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    state.SetIterationTime(dt);
    wall += dt;
    fits += static_cast<long>(threads) * per_thread;
  }
  if (failed > 0) state.SkipWithError("some Monte Carlo fits failed");
  state.counters["fits_per_s"] = static_cast<double>(fits) / wall;
  state.counters["threads"] = threads;
  // Per CPU-second times the cores: the wall figure of an otherwise idle machine.
  state.counters["fits_per_cpu_s_x_cores"] =
      static_cast<double>(fits) / (process_cpu_s() - cpu0) * threads;
}
BENCHMARK(BM_MonteCarloFitsPerSecond)->Arg(500)->UseManualTime()->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace abical
