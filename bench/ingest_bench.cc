// Reading logs: CSV ingestion in MB/s (single thread), static detection on a
// continuous log, and `abical calibrate` end to end on a 10-million-row log
// against `wc -l` on the same file (wall time and the child's peak memory).
//
// The logs are generated once into $ABICAL_BENCH_DIR (default
// /tmp/abical_bench) and reused; delete the folder to regenerate them.
#include <benchmark/benchmark.h>

#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "abical/ingest.h"
#include "abical/simulate.h"

extern char** environ;

namespace abical {
namespace {

constexpr long kIngestRows = 1000000;     // ~55 MB: past the caches, quick to make
constexpr long kEndToEndRows = 10000000;  // the 10-million-row log
constexpr double kRateHz = 1000.0;

std::string BenchDir() {
  const char* d = std::getenv("ABICAL_BENCH_DIR");
  std::string dir = d && *d ? d : "/tmp/abical_bench";
  ::mkdir(dir.c_str(), 0755);
  return dir;
}

bool Exists(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0;
}

long FileBytes(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 ? static_cast<long>(st.st_size) : 0;
}

Calibration Truth() {
  Calibration c;
  c.bias = {2.1e-3, -1.4e-3, 0.8e-3};
  c.scale = {1.2504, 1.2487, 1.2519};
  c.mis = {1.2e-4, -1.9e-4, 0.9e-4, 1.6e-4, -1.3e-4, 0.6e-4};
  return c;
}

// An eight-position run at 1 kHz lasting `rows` samples in all.
std::string MakeLog(long rows, bool labelled) {
  const std::string path = BenchDir() + "/log_" + std::to_string(rows) +
                           (labelled ? "_positions" : "_continuous") + ".csv";
  if (Exists(path)) return path;
  ContinuousSimulationOptions o;
  o.sample_rate_hz = kRateHz;
  o.sigma = 2e-5;
  o.overshoot_deg = 0.2;
  o.vibration = 2e-3;
  o.dwell_jitter = 0.2;
  o.labelled = labelled;
  o.seed = 42;
  // Moves take ~5 s each; the dwells take the rest.
  o.dwell_s = static_cast<double>(rows) / kRateHz / 8.0 - 5.0;
  std::fprintf(stderr, "generating %s (%ld rows, once)...\n", path.c_str(), rows);
  Status s = WriteContinuousCsv(path, Truth(), EightPositionScheme(), o);
  if (!s.ok()) std::fprintf(stderr, "%s\n", s.message().c_str());
  return path;
}

void BM_CsvParse(benchmark::State& state) {
  const std::string path = MakeLog(kIngestRows, true);
  CsvSpec spec;
  spec.required = {"tilt_deg", "rotary_deg", "vx", "vy", "vz"};
  spec.optional = {"time_s", "temp_c"};
  spec.text_column = "position";
  double sink = 0.0;
  for (auto _ : state) {
    CsvHeaderInfo header;
    Status s = ReadCsvFile(
        path, spec,
        [&](const CsvRow& r) {
          sink += r.values[2];
          return Status::Ok();
        },
        &header);
    if (!s.ok()) state.SkipWithError(s.message().c_str());
  }
  benchmark::DoNotOptimize(sink);
  state.SetBytesProcessed(state.iterations() * FileBytes(path));
}
BENCHMARK(BM_CsvParse)->Unit(benchmark::kMillisecond);

// The ingestion figure: a positions log into per-position statistics.
void BM_CsvIngestion(benchmark::State& state) {
  const std::string path = MakeLog(kIngestRows, true);
  for (auto _ : state) {
    auto d = ReadDatasetCsv(path);
    if (!d.ok()) state.SkipWithError(d.status().message().c_str());
    benchmark::DoNotOptimize(d);
  }
  state.SetBytesProcessed(state.iterations() * FileBytes(path));
}
BENCHMARK(BM_CsvIngestion)->Unit(benchmark::kMillisecond);

void BM_StaticDetection(benchmark::State& state) {
  const std::string path = MakeLog(kIngestRows, false);
  for (auto _ : state) {
    auto d = DetectStaticCsv(path, EightPositionScheme(), StaticDetectOptions());
    if (!d.ok()) state.SkipWithError(d.status().message().c_str());
    benchmark::DoNotOptimize(d);
  }
  state.SetBytesProcessed(state.iterations() * FileBytes(path));
}
BENCHMARK(BM_StaticDetection)->Unit(benchmark::kMillisecond);

struct ChildRun {
  double wall_s = 0.0;
  double peak_mb = 0.0;
  double cpu_s = 0.0;  // user + system
  int status = -1;
};

// Runs argv with stdout and stderr to /dev/null; wall time and peak RSS.
ChildRun Run(const std::vector<std::string>& argv) {
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
  ChildRun r;
  const auto t0 = std::chrono::steady_clock::now();
  pid_t pid = 0;
  if (posix_spawnp(&pid, args[0], &fa, nullptr, args.data(), environ) != 0) return r;
  int status = 0;
  struct rusage ru {};
  ::wait4(pid, &status, 0, &ru);
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.peak_mb = static_cast<double>(ru.ru_maxrss) / 1024.0;
  r.cpu_s = static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
            1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  posix_spawn_file_actions_destroy(&fa);
  return r;
}

// Arg 0: a positions log; arg 1: a continuous log (static detection).
void BM_CalibrateEndToEnd(benchmark::State& state) {
  const bool continuous = state.range(0) == 1;
  const std::string log = MakeLog(kEndToEndRows, !continuous);
  const std::string config = BenchDir() + "/config.yaml";
  if (!Exists(config)) {
    std::ofstream(config) << "plan:\n  scheme: eight\nsensor:\n  output_unit: mA\n"
                             "  nominal_scale: 1.25\n";
  }
  double wc_s = 0.0, cal_s = 0.0, wc_cpu = 0.0, cal_cpu = 0.0, peak_mb = 0.0;
  for (auto _ : state) {
    const ChildRun wc = Run({"wc", "-l", log});
    const ChildRun cal = Run({ABICAL_CLI, "calibrate", config, log});
    if (cal.status != 0) {
      state.SkipWithError("abical calibrate failed on the generated log");
      break;
    }
    state.SetIterationTime(cal.wall_s);
    wc_s += wc.wall_s;
    cal_s += cal.wall_s;
    wc_cpu += wc.cpu_s;
    cal_cpu += cal.cpu_s;
    peak_mb = std::max(peak_mb, cal.peak_mb);
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["wc_l_s"] = wc_s / n;
  state.counters["peak_MB"] = peak_mb;
  state.counters["x_wc_l"] = cal_s / wc_s;  // target: <= 2
  // The same in CPU time: what a loaded machine does not distort.
  state.counters["cpu_s"] = cal_cpu / n;
  state.counters["x_wc_l_cpu"] = cal_cpu / wc_cpu;
  state.SetBytesProcessed(state.iterations() * FileBytes(log));
  state.SetLabel(continuous ? "continuous log" : "positions log");
}
BENCHMARK(BM_CalibrateEndToEnd)
    ->Arg(0)
    ->Arg(1)
    ->UseManualTime()
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace abical
