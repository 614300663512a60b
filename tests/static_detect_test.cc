#include "abical/static_detect.h"

#include <gtest/gtest.h>

#include "abical/fit.h"
#include "abical/result_io.h"
#include "abical/simulate.h"
#include "abical/simulate_continuous.h"
#include "test_support.h"

namespace abical {
namespace {

// Fixed-point text of the simulator (9 decimals): +-5e-10 per sample.
constexpr double kTextRounding = 1e-9;
// A used interval may start or end up to two windows (0.2 s each) plus one
// sample inside the ideal cut: the window straddling the dwell's edge is loud,
// and the settling cut is rounded to whole windows.
constexpr double kWindowSlackS = 0.41;
// The test's acceptance of an estimate against the truth, in reported sigma.
constexpr double kSigmas = 4.0;

ContinuousSimulationOptions Lab(uint64_t seed) {
  ContinuousSimulationOptions o;
  o.sample_rate_hz = 200.0;
  o.sigma = 2e-5;
  o.dwell_s = 8.0;
  o.rate_deg_s = 40.0;
  o.overshoot_deg = 0.3;
  o.vibration = 3e-3;
  o.seed = seed;
  return o;
}

// Every used interval lies inside its true dwell, after the overshoot.
void ExpectInsideDwells(const StaticDetection& d, const std::vector<SimulatedDwell>& dwells,
                        const StaticDetectOptions& o) {
  ASSERT_EQ(d.intervals.size(), dwells.size());
  for (size_t k = 0; k < dwells.size(); ++k) {
    const StaticInterval& iv = d.intervals[k];
    EXPECT_EQ(iv.position, static_cast<int>(k));
    EXPECT_GE(iv.used_start_s, dwells[k].start_s + o.settle_s) << "position " << k + 1;
    EXPECT_LE(iv.used_end_s, dwells[k].end_s - o.settle_s + 1e-9) << "position " << k + 1;
    EXPECT_GT(iv.count, 0);
  }
}

TEST(StaticDetect, NoiselessLogGivesTheTrueOutputs) {
  const Calibration truth = test::QuartzFlexTruth();
  const Scheme scheme = EightPositionScheme();
  ContinuousSimulationOptions o;
  o.sigma = 0.0;
  o.dwell_s = 6.0;
  std::vector<SimulatedDwell> dwells;
  const std::string csv = SimulateContinuousCsv(truth, scheme, o, &dwells);
  const StaticDetectOptions opt;
  auto d = DetectStaticText(csv, "log.csv", scheme, opt);
  ASSERT_TRUE(d.ok()) << d.status().message();
  ExpectInsideDwells(*d, dwells, opt);
  for (size_t k = 0; k < scheme.positions.size(); ++k) {
    const Eigen::Vector3d v =
        PredictOutput(truth, scheme.positions[k].tilt_deg, scheme.positions[k].rotary_deg);
    EXPECT_LT((d->data.positions[k].mean - v).cwiseAbs().maxCoeff(), kTextRounding);
    // The whole dwell is usable but for the settling cuts.
    EXPECT_LT(d->intervals[k].used_start_s, dwells[k].start_s + opt.settle_s + kWindowSlackS);
    EXPECT_GT(d->intervals[k].used_end_s, dwells[k].end_s - opt.settle_s - kWindowSlackS);
    EXPECT_EQ(d->data.positions[k].label, std::to_string(k + 1));
  }
}

TEST(StaticDetect, MotionOvershootVibrationAndVariableDwell) {
  const Calibration truth = test::QuartzFlexTruth();
  const Scheme scheme = TwelvePositionScheme();
  ContinuousSimulationOptions o = Lab(11);
  // Dwells of 4.8 to 11.2 s: the shortest, less its ~0.7 s of overshoot,
  // still exceeds the 3 s minimum dwell.
  o.dwell_jitter = 0.4;
  std::vector<SimulatedDwell> dwells;
  const std::string csv = SimulateContinuousCsv(truth, scheme, o, &dwells);
  const StaticDetectOptions opt;
  auto d = DetectStaticText(csv, "log.csv", scheme, opt);
  ASSERT_TRUE(d.ok()) << d.status().message();
  ExpectInsideDwells(*d, dwells, opt);
  // The detected noise is the simulated one (pooled over ~10^4 samples: 2%).
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(d->noise_sigma[i], o.sigma, 0.05 * o.sigma);
}

TEST(StaticDetect, CalibrationFromAContinuousLogMatchesTheTruth) {
  Calibration truth = test::QuartzFlexTruth();
  const Scheme scheme = EightPositionScheme();
  ContinuousSimulationOptions o = Lab(5);
  o.dwell_jitter = 0.3;
  const std::string csv = SimulateContinuousCsv(truth, scheme, o);
  auto d = DetectStaticText(csv, "log.csv", scheme, StaticDetectOptions());
  ASSERT_TRUE(d.ok()) << d.status().message();
  FullFitOptions fo;
  fo.nominal_scale = 1.25;
  auto r = FitFull(d->data, fo);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->estimated.size(), 12u);
  for (ParamId id : r->estimated) {
    const double sigma = r->Sigma(id);
    ASSERT_GT(sigma, 0.0) << ParamName(id);
    EXPECT_LT(std::abs(r->calibration.Get(id) - truth.Get(id)), kSigmas * sigma) << ParamName(id);
  }
}

TEST(StaticDetect, LogStartingInMotionStillFindsEveryPosition) {
  const Calibration truth = test::QuartzFlexTruth();
  const Scheme scheme = EightPositionScheme();
  ContinuousSimulationOptions o = Lab(8);
  // A slow first move into position 1 whose windows look quiet until the
  // noise level is known: simulate a full scheme and drop the first dwell.
  Scheme with_lead = scheme;
  with_lead.positions.insert(with_lead.positions.begin(), Position{-80.0, 0.0});
  std::vector<SimulatedDwell> dwells;
  std::string csv = SimulateContinuousCsv(truth, with_lead, o, &dwells);
  // Keep the header and the rows from the start of the first move.
  const size_t header_end = csv.find('\n') + 1;
  const long drop = static_cast<long>(dwells[0].end_s * o.sample_rate_hz) - 5;
  size_t cut = header_end;
  for (long i = 0; i < drop; ++i) cut = csv.find('\n', cut) + 1;
  csv = csv.substr(0, header_end) + csv.substr(cut);
  auto d = DetectStaticText(csv, "log.csv", scheme, StaticDetectOptions());
  ASSERT_TRUE(d.ok()) << d.status().message();
  ASSERT_EQ(d->intervals.size(), 8u);
  for (size_t k = 0; k < 8; ++k)
    EXPECT_GE(d->intervals[k].used_start_s, dwells[k + 1].start_s) << "position " << k + 1;
}

TEST(StaticDetect, MissingPositionIsRefusedAndNamed) {
  const Calibration truth = test::QuartzFlexTruth();
  const Scheme scheme = EightPositionScheme();
  Scheme seven = scheme;
  seven.positions.erase(seven.positions.begin() + 4);  // (215.26, 0) never visited
  const std::string csv = SimulateContinuousCsv(truth, seven, Lab(3));
  auto d = DetectStaticText(csv, "log.csv", scheme, StaticDetectOptions());
  ASSERT_FALSE(d.ok());
  const std::string& m = d.status().message();
  EXPECT_NE(m.find("found 7 static intervals"), std::string::npos) << m;
  EXPECT_NE(m.find("8 positions of scheme 'eight'"), std::string::npos) << m;
  EXPECT_NE(m.find("missing position 5 (tilt 215.26, rotary 0.00)"), std::string::npos) << m;
  EXPECT_NE(m.find("#1 0.00-"), std::string::npos) << "the times are listed: " << m;
}

TEST(StaticDetect, ShortDwellIsNotAnInterval) {
  const Calibration truth = test::QuartzFlexTruth();
  ContinuousSimulationOptions o = Lab(4);
  o.dwell_s = 2.0;  // below the 3 s minimum dwell
  auto d = DetectStaticText(SimulateContinuousCsv(truth, EightPositionScheme(), o), "log.csv",
                            EightPositionScheme(), StaticDetectOptions());
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.status().message().find("found 0 static intervals"), std::string::npos)
      << d.status().message();
}

TEST(StaticDetect, WrongOrderIsRefusedAndNamed) {
  const Calibration truth = test::QuartzFlexTruth();
  const Scheme scheme = EightPositionScheme();
  Scheme swapped = scheme;
  std::swap(swapped.positions[1], swapped.positions[2]);
  const std::string csv = SimulateContinuousCsv(truth, swapped, Lab(6));
  auto d = DetectStaticText(csv, "log.csv", scheme, StaticDetectOptions());
  ASSERT_FALSE(d.ok());
  const std::string& m = d.status().message();
  EXPECT_NE(m.find("not in the scheme's order"), std::string::npos) << m;
  EXPECT_NE(m.find("interval #2"), std::string::npos) << m;
  EXPECT_NE(m.find("nearest is position 3"), std::string::npos) << m;
  EXPECT_EQ(m.find("interval #1 "), std::string::npos) << m;
}

TEST(StaticDetect, TimeGoingBackIsRefusedWithItsLine) {
  auto d = DetectStaticText("time_s,vx,vy,vz\n0,0,1,0\n0.01,0,1,0\n0.005,0,1,0\n", "log.csv",
                            EightPositionScheme(), StaticDetectOptions());
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.status().message().find("log.csv:4: time_s"), std::string::npos)
      << d.status().message();
}

TEST(StaticDetect, MissingColumnIsRefused) {
  auto d = DetectStaticText("time_s,vx,vy\n0,0,1\n", "log.csv", EightPositionScheme(),
                            StaticDetectOptions());
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.status().message().find("'vz'"), std::string::npos) << d.status().message();
}

TEST(StaticDetect, HeaderProbeFindsThePositionColumn) {
  test::TempDir dir;
  test::WriteText(dir.File("a.csv"), "\xEF\xBB\xBF# comment\n\ntime_s, \"position\" ,vx\n1,2,3\n");
  test::WriteText(dir.File("b.csv"), "time_s,vx,vy,vz,temp_c\n");
  auto a = CsvHasPositionColumn(dir.File("a.csv"));
  auto b = CsvHasPositionColumn(dir.File("b.csv"));
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_TRUE(*a);
  EXPECT_FALSE(*b);
  EXPECT_FALSE(CsvHasPositionColumn(dir.File("none.csv")).ok());
}

TEST(StaticDetect, CalibrateCliUsesTheSchemeAndReportsIntervals) {
  test::TempDir dir;
  const std::string log = dir.File("log.csv");
  test::WriteText(dir.File("truth.yaml"), TruthToYaml(test::QuartzFlexTruth()));
  auto sim = test::RunCli("simulate --truth '" + dir.File("truth.yaml") +
                          "' --scheme eight --continuous --dwell 8 --dwell-jitter 0.3 --seed 9 -o '" +
                          log + "'");
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  EXPECT_EQ(test::ReadText(log).rfind("time_s,vx,vy,vz,temp_c\n", 0), 0u);
  test::WriteText(dir.File("config.yaml"), "plan:\n  scheme: eight\nsensor:\n  nominal_scale: 1.25\n");
  const std::string out = dir.File("result.yaml");
  auto run = test::RunCli("calibrate '" + dir.File("config.yaml") + "' '" + log + "' -o '" + out + "'");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.err.find("position 8 (tilt 215.26, rotary 270.00): static"), std::string::npos)
      << run.err;
  const std::string yaml = test::ReadText(out);
  EXPECT_NE(yaml.find("static_intervals:"), std::string::npos);
  EXPECT_NE(yaml.find("{position: \"8\""), std::string::npos);
  EXPECT_TRUE(LoadResultFile(out).ok()) << "the result still reads back";

  auto wrong = test::RunCli("calibrate '" + dir.File("config.yaml") + "' '" + log +
                            "' --scheme twelve -o '" + dir.File("r2.yaml") + "'");
  EXPECT_EQ(wrong.exit_code, 2);
  EXPECT_NE(wrong.err.find("found 8 static intervals"), std::string::npos) << wrong.err;
  EXPECT_FALSE(test::FileExists(dir.File("r2.yaml")));
}

}  // namespace
}  // namespace abical
