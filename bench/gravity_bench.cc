// The gravity-norm field calibration on imu_tk's published Xsens log
// (../shared/peers/imu_tk/xsens_acc.mat, 51,175 samples): reading the text,
// finding the still intervals and fitting, the same work as imu_tk's
// accelerometer calibration (0.456 s on a machine like ours). Skipped when
// the file is absent.
#include <benchmark/benchmark.h>

#include <cstdio>

#include "estimation/gravity_fit.h"

namespace abical {
namespace {

std::string ImuTkLog() { return std::string(ABICAL_SHARED_DIR) + "/peers/imu_tk/xsens_acc.mat"; }

bool Present(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f) std::fclose(f);
  return f != nullptr;
}

GravityFitOptions XsensOptions() {
  GravityFitOptions o;
  o.gravity.local = 9.81744;  // the authors' local gravity
  o.gravity.unit = "m/s2";
  o.output_unit = "counts";
  return o;
}

// Read + static detection + ellipsoid start + Ceres + covariance.
void BM_GravityImuTkLog(benchmark::State& state) {
  const std::string path = ImuTkLog();
  if (!Present(path)) {
    state.SkipWithError((path + " is absent").c_str());
    return;
  }
  for (auto _ : state) {
    auto log = DetectTumbleLog(path, "imu_tk", StaticDetectOptions());
    if (!log.ok()) {
      state.SkipWithError(log.status().message().c_str());
      return;
    }
    auto r = FitGravityNorm(log->detection.data, XsensOptions());
    if (!r.ok()) {
      state.SkipWithError(r.status().message().c_str());
      return;
    }
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_GravityImuTkLog)->Unit(benchmark::kMillisecond);

// The fit alone, on the intervals found once.
void BM_GravityImuTkFitOnly(benchmark::State& state) {
  const std::string path = ImuTkLog();
  if (!Present(path)) {
    state.SkipWithError((path + " is absent").c_str());
    return;
  }
  auto log = DetectTumbleLog(path, "imu_tk", StaticDetectOptions());
  if (!log.ok()) {
    state.SkipWithError(log.status().message().c_str());
    return;
  }
  for (auto _ : state) {
    auto r = FitGravityNorm(log->detection.data, XsensOptions());
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_GravityImuTkFitOnly)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace abical
