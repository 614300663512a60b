// The streaming Allan deviation (allan.h): `abical noise`'s work on a static
// log in MB/s of CSV (one thread), and the accumulator alone in samples/s.
//
// The log is generated once into $ABICAL_BENCH_DIR (default
// /tmp/abical_bench) and reused; delete it to regenerate.
#include <benchmark/benchmark.h>

#include <sys/stat.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "abical/noise.h"

namespace abical {
namespace {

constexpr long kRows = 1000000;  // 1000 s at 1 kHz, ~45 MB
constexpr double kTau0 = 1e-3;

std::string StaticLog() {
  const char* d = std::getenv("ABICAL_BENCH_DIR");
  const std::string dir = d && *d ? d : "/tmp/abical_bench";
  ::mkdir(dir.c_str(), 0755);
  const std::string path = dir + "/static_" + std::to_string(kRows) + ".csv";
  struct stat st;
  if (::stat(path.c_str(), &st) == 0) return path;
  std::fprintf(stderr, "generating %s (%ld rows, once)...\n", path.c_str(), kRows);
  AxisNoise n;
  n.white = {true, 2e-5, 0.0};
  n.bias_instability = {true, 2e-6, 0.0};
  n.random_walk = {true, 1e-7, 0.0};
  std::vector<double> y[3];
  for (int i = 0; i < 3; ++i) y[i] = SimulateNoise(n, kTau0, kRows, 7 + i);
  FILE* f = std::fopen(path.c_str(), "w");
  if (!f) return path;
  std::fprintf(f, "time_s,vx,vy,vz\n");
  for (long k = 0; k < kRows; ++k)
    std::fprintf(f, "%.3f,%.8f,%.8f,%.8f\n", k * kTau0, 0.0021 + y[0][k], -0.0014 + y[1][k],
                 1.0008 + y[2][k]);
  std::fclose(f);
  return path;
}

long FileBytes(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 ? static_cast<long>(st.st_size) : 0;
}

// The whole of `abical noise LOG` but the printing: read, accumulate, fit.
void BM_AllanLog(benchmark::State& state) {
  const std::string path = StaticLog();
  for (auto _ : state) {
    auto a = AnalyzeAllanLog(path, AllanOptions());
    if (!a.ok()) state.SkipWithError(a.status().message().c_str());
    benchmark::DoNotOptimize(a);
  }
  state.SetBytesProcessed(state.iterations() * FileBytes(path));
}
BENCHMARK(BM_AllanLog)->Unit(benchmark::kMillisecond);

// The accumulator alone: three axes per sample, every octave.
void BM_AllanAccumulate(benchmark::State& state) {
  const long n = 1 << 20;
  std::vector<double> y(3 * n);
  for (long k = 0; k < 3 * n; ++k) y[k] = 1e-5 * static_cast<double>((k * 2654435761u) % 1000);
  for (auto _ : state) {
    AllanAccumulator acc;
    for (long k = 0; k < n; ++k) acc.Add(&y[3 * k]);
    benchmark::DoNotOptimize(acc.Octaves());
  }
  state.SetItemsProcessed(state.iterations() * n);
}
BENCHMARK(BM_AllanAccumulate)->Unit(benchmark::kMillisecond);

// The covariance basis of the octave estimates (AllanCovariance: every pair of
// octaves, each noise type) for a 10^7-sample log: 22 octaves, m = 1 .. 2^21.
void BM_AllanCovariance(benchmark::State& state) {
  const long n = 10000000;
  std::vector<AllanPoint> points;
  for (long m = 1; m <= n / 4; m *= 2) {
    AllanPoint p;
    p.m = m;
    p.stride = std::max(1L, m / 1024);
    p.terms = (n - 2 * m) / p.stride + 1;
    p.tau_s = double(m) * kTau0;
    points.push_back(p);
  }
  for (auto _ : state) {
    AllanCovariance c(points);
    benchmark::DoNotOptimize(c);
  }
  state.counters["octaves"] = static_cast<double>(points.size());
}
BENCHMARK(BM_AllanCovariance)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace abical
