// Degenerate numerics and determinism: a nearly singular design warns (and
// still reports sigma), raw ADC counts fit from the linear start, and the
// same inputs and seed give byte-identical files across runs and threads.
#include <gtest/gtest.h>

#include <cstdlib>

#include <cmath>
#include <string>

#include "abical/model.h"
#include "abical/result.h"
#include "abical/simulate.h"
#include "estimation/fit.h"
#include "estimation/linear_fit.h"
#include "test_support.h"

namespace abical {
namespace {

// A 16-bit-style ADC read as raw counts: bias at mid-scale 32768 counts,
// scale 16384 counts/g, misalignments of tens of arcseconds.
Calibration RawCountsTruth() {
  Calibration c;
  const double as = kArcsecToRad;
  c.bias = {32768.0 + 41.0, 32768.0 - 37.0, 32768.0 + 32.0};
  c.scale = {16384.0 * 1.0004, 16384.0 * 0.9987, 16384.0 * 1.0019};
  c.mis = {25 * as, -40 * as, 18 * as, 33 * as, -27 * as, 12 * as};
  return c;
}

Dataset Simulated(const Calibration& truth, const Scheme& scheme, double sigma, uint64_t seed,
                  int samples = 50) {
  SimulationOptions o;
  o.samples_per_position = samples;
  o.sigma = sigma;
  o.seed = seed;
  return SimulateDataset(truth, scheme, o);
}

std::string JoinWarnings(const CalibrationResult& r) {
  std::string s;
  for (const auto& w : r.warnings) s += w + "\n";
  return s;
}

bool HasWarning(const CalibrationResult& r, const std::string& text) {
  for (const auto& w : r.warnings)
    if (w.find(text) != std::string::npos) return true;
  return false;
}

constexpr double kWithin = 4.0;  // a noisy estimate lies within 4 sigma of the truth

TEST(RawCounts, FullFitConvergesFromTheLinearStartWithinSigma) {
  const Calibration truth = RawCountsTruth();
  const Dataset d = Simulated(truth, EightPositionScheme(), 2.0, 11);  // 2 counts a sample
  FullFitOptions o;
  o.output_unit = "counts";
  o.nominal_scale = 16384.0;
  auto r = FitFull(d, o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->solver.termination, "CONVERGENCE");
  for (ParamId id : r->estimated) {
    SCOPED_TRACE(ParamName(id));
    const double s = r->Sigma(id);
    ASSERT_GT(s, 0.0);
    EXPECT_LT(std::abs(r->calibration.Get(id) - truth.Get(id)), kWithin * s);
  }
  EXPECT_FALSE(HasWarning(*r, "nearly singular"));
}

TEST(RawCounts, NoiselessRecoveryIsExact) {
  // Relative round-off of a fit on values near 5e4: ~1e-16 * 5e4 / 1.6e4.
  constexpr double kRelative = 1e-9;
  const Calibration truth = RawCountsTruth();
  const Dataset d = Simulated(truth, EightPositionScheme(), 0.0, 1, 2);
  FullFitOptions o;
  o.noise.sigma_floor = 1e-6;  // zero scatter: the floor sets the weights
  auto r = FitFull(d, o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  for (ParamId id : r->estimated) {
    SCOPED_TRACE(ParamName(id));
    const double scale = IsAngle(id) ? 1.0 : std::abs(truth.Get(id));
    EXPECT_NEAR(r->calibration.Get(id), truth.Get(id), kRelative * scale);
  }
}

// Two tilt levels only 0.01 deg apart, four rotary angles each: the z axis
// sees the same -sin(35 deg) everywhere (to 1.4e-4 g), so each bias is nearly
// confounded with what multiplies f_z (bias_z with scale_z, bias_x with
// mis_xz, bias_y with mis_yz): condition number 1.7e4 > kIllConditionedThreshold.
Scheme CloseTiltLevels() {
  Scheme s;
  for (double tilt : {35.26, 35.27})
    for (double rotary : {0.0, 90.0, 180.0, 270.0}) s.positions.push_back({tilt, rotary});
  return s;
}

TEST(NearlySingular, BothFitsWarnAndStillReportSigma) {
  const Calibration truth = test::QuartzFlexTruth();
  const Dataset d = Simulated(truth, CloseTiltLevels(), 1e-5, 5);
  auto good = FitLinear(Simulated(truth, EightPositionScheme(), 1e-5, 5), LinearFitOptions{});
  ASSERT_TRUE(good.ok()) << good.status().message();
  // The paper's scheme is perfectly conditioned.
  EXPECT_FALSE(HasWarning(*good, "nearly singular")) << JoinWarnings(*good);
  for (const std::string model : {"linear", "full"}) {
    SCOPED_TRACE(model);
    Expected<CalibrationResult> r = InvalidInput("unset");
    if (model == "linear") {
      r = FitLinear(d, LinearFitOptions{});
    } else {
      r = FitFull(d, FullFitOptions{});
    }
    ASSERT_TRUE(r.ok()) << r.status().message();
    std::string w;
    for (const auto& x : r->warnings)
      if (x.find("nearly singular") != std::string::npos) w = x;
    ASSERT_FALSE(w.empty()) << JoinWarnings(*r);
    for (const char* s : {"condition number", "bias_", "sigma"}) {
      EXPECT_NE(w.find(s), std::string::npos) << s << " in " << w;
    }
    EXPECT_TRUE(w.find("scale_z") != std::string::npos || w.find("mis_xz") != std::string::npos ||
                w.find("mis_yz") != std::string::npos)
        << w;
    // It reports sigma, and the sigma is the large one it warns about.
    EXPECT_GT(r->Sigma(pid::kScaleZ), 1000.0 * good->Sigma(pid::kScaleZ));
  }
}

TEST(Determinism, SameSeedSameBytesAcrossRunsAndThreads) {
  const Calibration truth = test::QuartzFlexTruth();
  SimulationOptions so;
  so.samples_per_position = 30;
  so.sigma = 1e-5;
  so.angle_sigma_arcsec = 2.0;
  so.seed = 42;
  EXPECT_EQ(SimulateCsv(truth, TwelvePositionScheme(), so),
            SimulateCsv(truth, TwelvePositionScheme(), so));
  const Dataset d = SimulateDataset(truth, TwelvePositionScheme(), so);
  FullFitOptions o;
  o.noise.angle_sigma_arcsec = 2.0;
  o.turntable = {pid::kTiltAxisLevel};
  std::string first;
  for (int threads : {1, 1, 2, 4}) {
    SCOPED_TRACE(threads);
    o.num_threads = threads;
    auto r = FitFull(d, o);
    ASSERT_TRUE(r.ok()) << r.status().message();
    const std::string yaml = ResultToYaml(*r);
    if (first.empty()) first = yaml;
    EXPECT_EQ(yaml, first);
  }
}

TEST(Determinism, CliFilesAreByteIdentical) {
  test::TempDir dir;
  test::WriteText(dir.File("truth.yaml"), TruthToYaml(test::QuartzFlexTruth()));
  test::WriteText(dir.File("config.yaml"), "noise:\n  sigma: 1e-5\n");
  // The result records the run's time (SOURCE_DATE_EPOCH fixes it) and its
  // command line: the same command, into the same file, each time.
  setenv("SOURCE_DATE_EPOCH", "1765000000", 1);
  std::string yaml[2];
  for (const char* name : {"a", "b"}) {
    auto s = test::RunCli("simulate --truth '" + dir.File("truth.yaml") +
                          "' --samples 20 --sigma 1e-5 --seed 9 -o '" +
                          dir.File(std::string(name) + ".csv") + "'");
    ASSERT_EQ(s.exit_code, 0) << s.err;
    // The same input file both times (the result may name its source).
    auto c = test::RunCli("calibrate '" + dir.File("config.yaml") + "' '" + dir.File("a.csv") +
                          "' -o '" + dir.File("r.yaml") + "'");
    ASSERT_EQ(c.exit_code, 0) << c.err;
    yaml[*name - 'a'] = test::ReadText(dir.File("r.yaml"));
  }
  unsetenv("SOURCE_DATE_EPOCH");
  EXPECT_EQ(test::ReadText(dir.File("a.csv")), test::ReadText(dir.File("b.csv")));
  const std::string a = yaml[0];
  EXPECT_NE(a.find("abical_result"), std::string::npos);
  EXPECT_NE(a.find("run_utc: \"2025-12-06T05:46:40Z\""), std::string::npos);
  EXPECT_EQ(a, yaml[1]);
  // A different seed is a different file: the comparison can fail.
  auto s = test::RunCli("simulate --truth '" + dir.File("truth.yaml") +
                        "' --samples 20 --sigma 1e-5 --seed 10 -o '" + dir.File("c.csv") + "'");
  ASSERT_EQ(s.exit_code, 0) << s.err;
  EXPECT_NE(test::ReadText(dir.File("a.csv")), test::ReadText(dir.File("c.csv")));
}

}  // namespace
}  // namespace abical
