#include "abical/ingest.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "abical/result.h"
#include "abical/simulate.h"
#include "estimation/fit.h"
#include "test_support.h"
#include "util/batch_means.h"
#include "util/stats.h"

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
  ASSERT_GE(d.intervals.size(), dwells.size());
  for (size_t k = dwells.size(); k < d.intervals.size(); ++k)
    EXPECT_FALSE(d.intervals[k].rejected.empty()) << "after the positions: rejected ones only";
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
  ASSERT_EQ(d->data.positions.size(), 8u);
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

// A rest before the first position (and one between two positions) in an
// orientation of no position: rejected with its reason, the other intervals
// matched, and the calibration the same as without the extra holds.
TEST(StaticDetect, HoldsMatchingNoPositionAreRejectedNotFatal) {
  const Calibration truth = test::QuartzFlexTruth();
  const Scheme scheme = EightPositionScheme();
  Scheme extra = scheme;
  extra.positions.insert(extra.positions.begin(), Position{60.0, 30.0});       // pre-roll
  extra.positions.insert(extra.positions.begin() + 5, Position{100.0, 45.0});  // a pause
  const std::string csv = SimulateContinuousCsv(truth, extra, Lab(5));
  auto d = DetectStaticText(csv, "log.csv", scheme, StaticDetectOptions());
  ASSERT_TRUE(d.ok()) << d.status().message();
  ASSERT_EQ(d->data.positions.size(), 8u);
  int rejected = 0;
  for (const StaticInterval& iv : d->intervals) {
    if (iv.rejected.find("matches no position") == std::string::npos) continue;
    ++rejected;
    EXPECT_EQ(iv.position, -1);
  }
  EXPECT_EQ(rejected, 2);
  for (size_t k = 0; k < 8; ++k) {
    const Eigen::Vector3d ideal =
        PredictOutput(truth, scheme.positions[k].tilt_deg, scheme.positions[k].rotary_deg);
    EXPECT_LT((d->data.positions[k].mean - ideal).norm(), 1e-4) << "position " << k + 1;
  }
}

TEST(StaticDetect, ShortDwellIsNotAnIntervalAndIsListedAsRejected) {
  const Calibration truth = test::QuartzFlexTruth();
  ContinuousSimulationOptions o = Lab(4);
  o.dwell_s = 2.5;  // below a 3 s minimum dwell, above half of it (listed)
  StaticDetectOptions opt;
  opt.min_dwell_s = 3.0;
  auto d = DetectStaticText(SimulateContinuousCsv(truth, EightPositionScheme(), o), "log.csv",
                            EightPositionScheme(), opt);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.status().message().find("found 0 static intervals"), std::string::npos)
      << d.status().message();
  EXPECT_NE(d.status().message().find("8 candidates rejected"), std::string::npos)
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
  // Repeated stamps are accepted; a stamp before the previous one is not.
  auto d = DetectStaticText("time_s,vx,vy,vz\n0,0,1,0\n0.01,0,1,0\n0.01,0,1,0\n0.005,0,1,0\n",
                            "log.csv", EightPositionScheme(), StaticDetectOptions());
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.status().message().find("log.csv:5: time_s 0.005000 goes back"), std::string::npos)
      << d.status().message();
}

TEST(StaticDetect, MissingColumnIsRefused) {
  auto d =
      DetectStaticText("time_s,vx\n0,0\n", "log.csv", EightPositionScheme(), StaticDetectOptions());
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.status().message().find("'vy', 'vz'"), std::string::npos) << d.status().message();
  EXPECT_NE(d.status().message().find("(or ax,ay,az)"), std::string::npos) << d.status().message();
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

// Twenty tumble directions (any (tilt, rotary)), for logs with no scheme.
Scheme TumbleScheme(int n, uint64_t seed) {
  NormalRng rng(seed);
  Scheme s;
  s.name = "tumble";
  for (int k = 0; k < n; ++k) {
    Eigen::Vector3d d(rng.Normal(), rng.Normal(), rng.Normal());
    d.normalize();
    s.positions.push_back({-std::asin(d.z()) / kDegToRad, std::atan2(d.x(), d.y()) / kDegToRad});
  }
  return s;
}

// The still intervals of a simulated text log, with no scheme to match.
Expected<StaticDetection> DetectTumbleText(const std::string& csv, const StaticDetectOptions& o) {
  return DetectStaticIntervals(
      "log.csv", o,
      [&](const CsvRowFn& fn, CsvHeaderInfo* h) {
        // The continuous columns, as ContinuousCsvReader reads them.
        return ParseCsvText(
            csv, "log.csv", ContinuousCsvSpec(),
            [&](const CsvRow& r) {
              double v[5] = {r.values[3], r.values[0], r.values[1], r.values[2], r.values[4]};
              CsvRow out = r;
              out.values = v;
              return fn(out);
            },
            h);
      },
      nullptr);
}

std::vector<const StaticInterval*> Rejected(const StaticDetection& d) {
  std::vector<const StaticInterval*> r;
  for (const auto& iv : d.intervals)
    if (!iv.rejected.empty()) r.push_back(&iv);
  return r;
}

TEST(StaticDetect, BackToBackHoldsAreSplitAtTheJumpInTheMean) {
  const Calibration truth = test::QuartzFlexTruth();
  const Scheme scheme = TwelvePositionScheme();
  ContinuousSimulationOptions o = Lab(21);
  o.back_to_back = true;  // no motion at all between the holds
  o.dwell_s = 1.03;       // not a whole number of 0.2 s windows: windows straddle the jumps
  o.overshoot_deg = 0.0;
  std::vector<SimulatedDwell> dwells;
  const std::string csv = SimulateContinuousCsv(truth, scheme, o, &dwells);
  // Consecutive positions of the scheme differ: every boundary is a jump.
  const StaticDetectOptions opt;
  auto d = DetectStaticText(csv, "log.csv", scheme, opt);
  ASSERT_TRUE(d.ok()) << d.status().message();
  ExpectInsideDwells(*d, dwells, opt);
  for (size_t k = 0; k < scheme.positions.size(); ++k) {
    // At most the straddling window (0.2 s) plus a sample is lost at each end.
    EXPECT_GT(d->intervals[k].count, (dwells[k].end_s - dwells[k].start_s - 0.41) * 200.0)
        << "position " << k + 1;
  }
}

TEST(StaticDetect, HoldsWithDifferentNoiseAreAllKept) {
  const Calibration truth = test::QuartzFlexTruth();
  const Scheme scheme = EightPositionScheme();
  ContinuousSimulationOptions o = Lab(22);
  // Upside-down holds twice as noisy, one hold four times: one threshold
  // for the log would drop them.
  o.sigma_factors = {1.0, 1.0, 1.0, 1.0, 2.0, 2.0, 4.0, 2.0};
  std::vector<SimulatedDwell> dwells;
  const std::string csv = SimulateContinuousCsv(truth, scheme, o, &dwells);
  const StaticDetectOptions opt;
  auto d = DetectStaticText(csv, "log.csv", scheme, opt);
  ASSERT_TRUE(d.ok()) << d.status().message();
  ExpectInsideDwells(*d, dwells, opt);
  // Each interval's scatter is its own hold's (about 1400 samples: 2% at 1 sigma).
  for (size_t k = 0; k < 8; ++k)
    for (int i = 0; i < 3; ++i)
      EXPECT_NEAR(d->intervals[k].stddev[i] / (o.sigma * o.sigma_factors[k]), 1.0, 0.1)
          << "position " << k + 1 << " axis " << i;
}

TEST(StaticDetect, RepeatedStampsOfACoarseClockAreAccepted) {
  const Calibration truth = test::QuartzFlexTruth();
  const Scheme scheme = EightPositionScheme();
  ContinuousSimulationOptions o = Lab(23);
  o.time_resolution_s = 0.01;  // a 10 ms clock at 200 Hz: every stamp twice
  std::vector<SimulatedDwell> dwells;
  const std::string csv = SimulateContinuousCsv(truth, scheme, o, &dwells);
  ASSERT_NE(csv.find("\n0.0000,"), std::string::npos);
  ASSERT_NE(csv.find("\n0.0000,", csv.find("\n0.0000,") + 1), std::string::npos);
  const StaticDetectOptions opt;
  auto d = DetectStaticText(csv, "log.csv", scheme, opt);
  ASSERT_TRUE(d.ok()) << d.status().message();
  ExpectInsideDwells(*d, dwells, opt);
  EXPECT_GT(d->repeated_stamps, 0.45 * dwells.back().end_s * o.sample_rate_hz);
  EXPECT_EQ(d->gaps, 0);
  bool noted = false;
  for (const auto& n : d->data.notes) noted |= n.find("repeat the previous row's time_s") != n.npos;
  EXPECT_TRUE(noted);
}

TEST(StaticDetect, GapIsReportedWithItsLinesAndEndsAnInterval) {
  const Calibration truth = test::QuartzFlexTruth();
  const Scheme scheme = TumbleScheme(12, 7);
  ContinuousSimulationOptions o = Lab(24);
  o.dwell_s = 6.0;
  std::vector<SimulatedDwell> dwells;
  SimulateContinuousCsv(truth, scheme, o, &dwells);
  o.gap_at_s = dwells[3].start_s + 3.0;  // 1.5 s missing in the middle of the fourth hold
  o.gap_s = 1.5;
  const std::string csv = SimulateContinuousCsv(truth, scheme, o, &dwells);
  auto d = DetectTumbleText(csv, StaticDetectOptions());
  ASSERT_TRUE(d.ok()) << d.status().message();
  EXPECT_EQ(d->gaps, 1);
  // The fourth hold is two intervals, one each side of the gap.
  ASSERT_EQ(d->data.positions.size(), 13u);
  EXPECT_LE(d->data.positions[3].time_last_s, o.gap_at_s);
  EXPECT_GE(d->data.positions[4].time_first_s, o.gap_at_s + o.gap_s - 1e-9);
  const long line_before = static_cast<long>(std::ceil(o.gap_at_s * 200.0 - 1e-9)) + 1;
  std::string note;
  for (const auto& n : d->data.notes)
    if (n.find("a gap of 1.50") != n.npos) note = n;
  EXPECT_NE(note.find("between lines " + std::to_string(line_before) + " and " +
                      std::to_string(line_before + 1)),
            std::string::npos)
      << note;
}

TEST(StaticDetect, NoTimeColumnNeedsTheSampleRate) {
  const Calibration truth = test::QuartzFlexTruth();
  const Scheme scheme = EightPositionScheme();
  ContinuousSimulationOptions o = Lab(25);
  o.time_column = false;
  o.temperature = false;
  std::vector<SimulatedDwell> dwells;
  const std::string csv = SimulateContinuousCsv(truth, scheme, o, &dwells);
  ASSERT_EQ(csv.rfind("vx,vy,vz\n", 0), 0u);
  StaticDetectOptions opt;
  auto none = DetectStaticText(csv, "log.csv", scheme, opt);
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.status().message().find("log.csv:2: no time_s"), std::string::npos)
      << none.status().message();
  EXPECT_NE(none.status().message().find("--rate HZ or sensor.rate_hz"), std::string::npos);
  opt.rate_hz = o.sample_rate_hz;
  auto d = DetectStaticText(csv, "log.csv", scheme, opt);
  ASSERT_TRUE(d.ok()) << d.status().message();
  ExpectInsideDwells(*d, dwells, opt);
  // ax, ay, az name the same columns.
  auto alias = DetectStaticText("ax,ay,az" + csv.substr(csv.find('\n')), "log.csv", scheme, opt);
  ASSERT_TRUE(alias.ok()) << alias.status().message();
  EXPECT_EQ(alias->data.positions[7].mean, d->data.positions[7].mean);
}

TEST(StaticDetect, RejectedCandidatesAreListedWithReasonAndLines) {
  const Calibration truth = test::QuartzFlexTruth();
  const Scheme scheme = TumbleScheme(12, 8);
  ContinuousSimulationOptions o = Lab(26);
  o.dwell_s = 4.5;
  o.overshoot_deg = 0.0;  // the pieces around the gap below last 2 s each
  o.sigma_factors.assign(12, 1.0);
  o.sigma_factors[5] = 40.0;  // a vibrating rest: far above the log's still noise
  std::vector<SimulatedDwell> dwells;
  SimulateContinuousCsv(truth, scheme, o, &dwells);
  StaticDetectOptions opt;
  opt.min_dwell_s = 3.0;
  // Hold 9 is cut to 2 s by a gap: shorter than the minimum dwell on both sides.
  o.gap_at_s = dwells[8].start_s + 2.0;
  o.gap_s = 0.5;
  const std::string csv = SimulateContinuousCsv(truth, scheme, o, &dwells);
  auto d = DetectTumbleText(csv, opt);
  ASSERT_TRUE(d.ok()) << d.status().message();
  EXPECT_EQ(d->data.positions.size(), 10u);
  const auto rejected = Rejected(*d);
  ASSERT_EQ(rejected.size(), 3u);
  EXPECT_NE(rejected[0]->rejected.find("noise"), std::string::npos) << rejected[0]->rejected;
  EXPECT_NE(rejected[0]->rejected.find("static.max_noise_ratio"), std::string::npos);
  for (int j : {1, 2})
    EXPECT_NE(rejected[j]->rejected.find("shorter than static.min_dwell_s"), std::string::npos)
        << rejected[j]->rejected;
  // Line ranges inside their holds (line = 2 + sample index, 200 Hz).
  const int hold[3] = {5, 8, 8};
  for (int j = 0; j < 3; ++j) {
    EXPECT_GE(rejected[j]->first_line, 2 + dwells[hold[j]].start_s * 200.0 - 1) << j;
    EXPECT_LE(rejected[j]->last_line, 2 + dwells[hold[j]].end_s * 200.0 + 1) << j;
  }
  const std::string summary = SummariseRejected(d->intervals);
  EXPECT_NE(summary.find("3 still runs rejected (1 noise"), std::string::npos) << summary;
  EXPECT_NE(summary.find("2 shorter than static.min_dwell_s"), std::string::npos) << summary;
  EXPECT_NE(summary.find("lines " + std::to_string(rejected[1]->first_line) + "-"),
            std::string::npos)
      << summary;
  const std::string yaml = StaticIntervalsToYaml(d->intervals, TumbleScheme(10, 8));
  EXPECT_NE(yaml.find("rejected_intervals:"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("lines: [" + std::to_string(rejected[2]->first_line) + ", "),
            std::string::npos)
      << yaml;
}

TEST(StaticDetect, TooFewDistinctOrientationsSaysHowManyAndWhatToChange) {
  const Calibration truth = test::QuartzFlexTruth();
  Scheme scheme = TumbleScheme(5, 9);
  for (int k = 0; k < 5; ++k) scheme.positions.push_back(scheme.positions[k]);  // each twice
  ContinuousSimulationOptions o = Lab(27);
  o.dwell_s = 3.0;
  auto d = DetectTumbleText(SimulateContinuousCsv(truth, scheme, o), StaticDetectOptions());
  ASSERT_FALSE(d.ok());
  const std::string& m = d.status().message();
  EXPECT_NE(m.find("10 still intervals at 5 distinct orientations"), std::string::npos) << m;
  EXPECT_NE(m.find("static.min_dwell_s"), std::string::npos) << m;
}

// The variance of an interval mean of AR(1) noise with lag-1 correlation rho
// (stationary variance s2, n samples):
//   s2 / n * [(1 + rho) / (1 - rho) - 2 rho (1 - rho^n) / (n (1 - rho)^2)].
double Ar1MeanVariance(double s2, double rho, double n) {
  return s2 / n *
         ((1 + rho) / (1 - rho) - 2 * rho * (1 - std::pow(rho, n)) / (n * (1 - rho) * (1 - rho)));
}

TEST(StaticDetect, BatchMeansGiveTheVarianceOfACorrelatedMean) {
  const Calibration truth = test::QuartzFlexTruth();
  Scheme one;
  one.name = "one";
  one.positions.push_back({0.0, 0.0});
  ContinuousSimulationOptions o;
  o.sample_rate_hz = 100.0;
  o.sigma = 1e-3;
  o.ar1 = 0.72;  // an upsampled stream's lag-1 correlation (issue 14)
  o.dwell_s = 120.0;
  o.temperature = false;
  constexpr int kRuns = 60;
  std::vector<double> ratio;  // estimate / theory, per axis and run
  double over_white = 0.0;    // estimate / (s^2 / n), mean over axes and runs
  for (int run = 0; run < kRuns; ++run) {
    o.seed = 1000 + run;
    auto d = DetectStaticText(SimulateContinuousCsv(truth, one, o), "ar1.csv", one,
                              StaticDetectOptions());
    ASSERT_TRUE(d.ok()) << d.status().message();
    const StaticInterval& iv = d->intervals[0];
    const double theory = Ar1MeanVariance(o.sigma * o.sigma, o.ar1, iv.count);
    for (int i = 0; i < 3; ++i) ratio.push_back(iv.mean_var[i] / theory);
    for (int i = 0; i < 3; ++i)
      over_white += iv.mean_var[i] / (iv.stddev[i] * iv.stddev[i] / iv.count) / (3.0 * kRuns);
  }
  // The white-noise formula is 1 / 6.1 of it; the fit pools the ratio over
  // positions (noise.cc), as here over runs (one estimate of ~19 batches
  // has a relative sigma of ~0.33).
  EXPECT_GT(over_white, 5.0);
  double mean = 0.0, ss = 0.0;
  for (double r : ratio) mean += r / ratio.size();
  for (double r : ratio) ss += (r - mean) * (r - mean) / (ratio.size() - 1);
  // The batches of one interval: its 0.2 s windows (20 samples) grouped by
  // BatchMeans into 16..32 batches of ~600 samples. Each estimate then has a
  // relative sigma of sqrt(2 / (m - 1)); the batch length's bias is
  // -2 rho / ((1 - rho)^2 tau b) ~ -0.4% (tau = 6.1). Mean over 180: ~2.5%.
  BatchMeans probe;
  for (long j = 0; j < 12000 / 20; ++j) probe.AddBlock(20, Eigen::Vector3d::Zero());
  const double m = probe.batches();
  ASSERT_GE(m, BatchMeans::kMaxBatches / 2);
  ASSERT_LE(m, BatchMeans::kMaxBatches);
  const double se = std::sqrt(ss / ratio.size());
  std::printf("batch means / theory: mean %.4f, sd %.4f over %zu (%g batches)\n", mean,
              std::sqrt(ss), ratio.size(), m);
  EXPECT_NEAR(mean, 1.0, 4.0 * se + 0.02);
  EXPECT_NEAR(std::sqrt(ss), std::sqrt(2.0 / (m - 1.0)), 0.4 * std::sqrt(2.0 / (m - 1.0)));
  // Fewer than 8 batches: unknown.
  BatchMeans seven;
  for (int j = 0; j < 7; ++j) seven.AddBlock(20, Eigen::Vector3d::Constant(j));
  EXPECT_EQ(seven.MeanVariance(), Eigen::Vector3d::Zero());
}

TEST(StaticDetect, PreSegmentedTumbleLogIsOneIntervalPerPosition) {
  test::TempDir dir;
  const Calibration truth = test::QuartzFlexTruth();
  const Scheme scheme = TumbleScheme(12, 10);
  ContinuousSimulationOptions o = Lab(28);
  o.labelled = true;  // position,tilt_deg,rotary_deg,time_s,vx,vy,vz: the settled rows only
  o.dwell_s = 3.0;
  o.ar1 = 0.5;
  ASSERT_TRUE(WriteContinuousCsv(dir.File("seg.csv"), truth, scheme, o).ok());
  IngestOptions io;
  io.orientation = "unknown";
  auto obs = LoadObservations(dir.File("seg.csv"), io);
  ASSERT_TRUE(obs.ok()) << obs.status().message();
  EXPECT_EQ(obs->kind, InputKind::kTumbleLog);
  ASSERT_EQ(obs->data.positions.size(), 12u);
  double ratio = 0.0;  // batch-means variance over sigma^2 / n, averaged
  for (size_t k = 0; k < 12; ++k) {
    const PositionData& p = obs->data.positions[k];
    EXPECT_EQ(p.label, std::to_string(k + 1));
    const Eigen::Vector3d v =
        PredictOutput(truth, scheme.positions[k].tilt_deg, scheme.positions[k].rotary_deg);
    // 4 sigma of a mean of AR(1) noise: sigma^2 / n x 3 at rho = 0.5.
    const double se = o.sigma * std::sqrt(3.0 / static_cast<double>(p.count));
    EXPECT_LT((p.mean - v).cwiseAbs().maxCoeff(), 4.0 * se) << "position " << k + 1;
    for (int i = 0; i < 3; ++i)
      ratio += p.mean_var[i] / (p.stddev[i] * p.stddev[i] / p.count) / 36.0;
  }
  // Batch means see the correlation: (1 + rho) / (1 - rho) = 3 times the
  // white-noise sigma^2 / n, less the bias of ~20-sample batches (~15%);
  // the mean of 36 estimates (each +-32%) has a sigma of ~0.15.
  EXPECT_GT(ratio, 2.0);
  EXPECT_LT(ratio, 3.6);
  EXPECT_EQ(obs->intervals.size(), 12u);
}

TEST(StaticDetect, CalibrateCliUsesTheSchemeAndReportsIntervals) {
  test::TempDir dir;
  const std::string log = dir.File("log.csv");
  test::WriteText(dir.File("truth.yaml"), TruthToYaml(test::QuartzFlexTruth()));
  auto sim = test::RunCli(
      "simulate --truth '" + dir.File("truth.yaml") +
      "' --scheme eight --continuous --dwell 8 --dwell-jitter 0.3 --seed 9 -o '" + log + "'");
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  EXPECT_EQ(test::ReadText(log).rfind("time_s,vx,vy,vz,temp_c\n", 0), 0u);
  test::WriteText(dir.File("config.yaml"),
                  "plan:\n  scheme: eight\nsensor:\n  nominal_scale: 1.25\n");
  const std::string out = dir.File("result.yaml");
  auto run =
      test::RunCli("calibrate '" + dir.File("config.yaml") + "' '" + log + "' -o '" + out + "'");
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
