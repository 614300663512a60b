// What the positions can separate, found by computation (fit.h's
// CheckObservability), and how a refusal reaches the user.
#include "model/observability.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "abical/result.h"
#include "abical/simulate.h"
#include "estimation/fit.h"
#include "noise/observation_noise.h"
#include "test_schemes.h"
#include "test_support.h"

namespace abical {
namespace {

constexpr double kAs = kArcsecToRad;

using test::Grid45;

std::vector<ParamId> Twelve() {
  std::vector<ParamId> ids;
  for (ParamId id : TriadLinearParams()) ids.push_back(id);
  return ids;
}

ObservabilityCheck Check(const Scheme& s, std::vector<ParamId> extra) {
  const Calibration at = test::QuartzFlexTruth();
  std::vector<ParamId> requested = Twelve();
  requested.insert(requested.end(), extra.begin(), extra.end());
  return CheckObservability(s.positions, PlannedObservationNoise(s.positions, at, 1e-5, 100, 0.0),
                            at, requested);
}

bool Contains(const std::vector<ParamId>& v, ParamId id) {
  return std::find(v.begin(), v.end(), id) != v.end();
}

const std::vector<ParamId> kAllTable = {pid::kTiltZero, pid::kTiltAxisLevel, pid::kRotaryNonorth};

TEST(Observability, EightSchemeSeparatesOnlyTheTiltAxisLevel) {
  const ObservabilityCheck c = Check(EightPositionScheme(), kAllTable);
  EXPECT_EQ(c.unobservable, (std::vector<ParamId>{pid::kTiltZero, pid::kRotaryNonorth}));
  EXPECT_TRUE(Contains(c.free, pid::kTiltAxisLevel));
  EXPECT_EQ(c.free.size(), 13u);
  EXPECT_TRUE(c.analysis.FullRank());
  ASSERT_EQ(c.messages.size(), 2u);
  EXPECT_EQ(c.messages[0].rfind("tilt_zero cannot be estimated from these positions: it only "
                                "rescales scale_x, scale_y, scale_z; add positions at tilt "
                                "90/270 or hold it",
                                0),
            0u)
      << c.messages[0];
  EXPECT_EQ(c.messages[1].rfind("rotary_nonorth cannot be estimated from these positions: it is "
                                "confounded with mis_xy, mis_yx;",
                                0),
            0u)
      << c.messages[1];
}

TEST(Observability, EachTurntableErrorAloneOnTheEightScheme) {
  EXPECT_EQ(Check(EightPositionScheme(), {pid::kTiltZero}).unobservable,
            std::vector<ParamId>{pid::kTiltZero});
  EXPECT_EQ(Check(EightPositionScheme(), {pid::kRotaryNonorth}).unobservable,
            std::vector<ParamId>{pid::kRotaryNonorth});
  EXPECT_TRUE(Check(EightPositionScheme(), {pid::kTiltAxisLevel}).unobservable.empty());
}

TEST(Observability, EightSchemeCannotSeparateK2z) {
  const ObservabilityCheck c = Check(EightPositionScheme(), {pid::kK2X, pid::kK2Y, pid::kK2Z});
  EXPECT_EQ(c.unobservable, std::vector<ParamId>{pid::kK2Z});
  EXPECT_TRUE(Contains(c.free, pid::kK2X));
  EXPECT_TRUE(Contains(c.free, pid::kK2Y));
  ASSERT_EQ(c.messages.size(), 1u);
  // Each z reading is +-g/sqrt(3): k2_z adds the same to every one of them.
  EXPECT_NE(c.messages[0].find("k2_z cannot be estimated from these positions: it is confounded "
                               "with bias_z"),
            std::string::npos)
      << c.messages[0];
}

TEST(Observability, GridSeparatesAllTurntableErrors) {
  const ObservabilityCheck c = Check(Grid45(), kAllTable);
  EXPECT_TRUE(c.unobservable.empty());
  EXPECT_EQ(c.free.size(), 15u);
  EXPECT_TRUE(c.analysis.FullRank());
  EXPECT_TRUE(c.messages.empty());
}

TEST(Observability, TooFewPositionsRefuseTheTwelve) {
  Scheme s;
  for (double r : {0.0, 90.0, 180.0}) s.positions.push_back({0.0, r});  // all in one plane
  const ObservabilityCheck c = Check(s, {});
  EXPECT_FALSE(c.unobservable.empty());
  EXPECT_TRUE(c.free.empty());
  ASSERT_FALSE(c.messages.empty());
  EXPECT_NE(c.messages[0].find("these positions cannot separate"), std::string::npos);
}

Calibration TruthWithTable() {
  Calibration c = test::QuartzFlexTruth();
  c.table = {20 * kAs, -15 * kAs, 25 * kAs};
  return c;
}

TEST(Observability, FitRefusesOrHoldsWhatTheEightSchemeCannotSee) {
  SimulationOptions so;
  so.seed = 4;
  const Dataset d = SimulateDataset(TruthWithTable(), EightPositionScheme(), so);
  FullFitOptions o;
  o.turntable = kAllTable;
  auto refused = FitFull(d, o);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), StatusCode::kUnobservable);
  EXPECT_EQ(ExitCode(refused.status()), 2);
  EXPECT_NE(refused.status().message().find("tilt_zero cannot be estimated"), std::string::npos);
  EXPECT_NE(refused.status().message().find("rotary_nonorth cannot be estimated"),
            std::string::npos);

  o.hold_unobservable = true;
  o.held[pid::kTiltZero] = 5 * kAs;
  auto held = FitFull(d, o);
  ASSERT_TRUE(held.ok()) << held.status().message();
  EXPECT_EQ(held->held, (std::vector<ParamId>{pid::kTiltZero, pid::kRotaryNonorth}));
  EXPECT_FALSE(Contains(held->estimated, pid::kTiltZero));
  EXPECT_TRUE(Contains(held->estimated, pid::kTiltAxisLevel));
  // Held by Ceres at the configured values.
  EXPECT_EQ(held->calibration.Get(pid::kTiltZero), 5 * kAs);
  EXPECT_EQ(held->calibration.Get(pid::kRotaryNonorth), 0.0);
}

// Through the command line: refusal with exit code 2, --hold-unobservable
// proceeds and lists what it held; the full model is the default.
class ObservabilityCli : public ::testing::Test {
 protected:
  void SetUp() override {
    SimulationOptions so;
    so.seed = 9;
    so.samples_per_position = 20;
    test::WriteText(dir_.File("data.csv"),
                    SimulateCsv(TruthWithTable(), EightPositionScheme(), so));
    test::WriteText(dir_.File("config.yaml"), "noise:\n  sigma: 1.0e-5\n");
  }
  std::string Args(const std::string& extra) const {
    return "calibrate '" + dir_.File("config.yaml") + "' '" + dir_.File("data.csv") + "' " + extra;
  }
  test::TempDir dir_;
};

TEST_F(ObservabilityCli, RefusesTiltZeroWithExitCode2) {
  const std::string out = dir_.File("result.yaml");
  const test::CliRun r = test::RunCli(Args("--turntable tilt_zero -o '" + out + "'"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("tilt_zero cannot be estimated from these positions: it only rescales "
                       "scale_x, scale_y, scale_z; add positions at tilt 90/270 or hold it"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(test::FileExists(out));
}

TEST_F(ObservabilityCli, HoldUnobservableProceedsAndListsThem) {
  const std::string out = dir_.File("result.yaml");
  const test::CliRun r = test::RunCli(Args(
      "--turntable tilt_zero,tilt_axis_level,rotary_nonorth --hold-unobservable -o '" + out + "'"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto res = LoadResultFile(out);
  ASSERT_TRUE(res.ok()) << res.status().message();
  EXPECT_EQ(res->model, "full");
  EXPECT_EQ(res->held, (std::vector<ParamId>{pid::kTiltZero, pid::kRotaryNonorth}));
  EXPECT_TRUE(Contains(res->estimated, pid::kTiltAxisLevel));
  EXPECT_TRUE(res->solver.used);
  EXPECT_NE(r.err.find("tilt_zero cannot be estimated"), std::string::npos) << r.err;
}

TEST_F(ObservabilityCli, FullModelIsTheDefault) {
  const std::string out = dir_.File("result.yaml");
  const test::CliRun r = test::RunCli(Args("-o '" + out + "'"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto res = LoadResultFile(out);
  ASSERT_TRUE(res.ok()) << res.status().message();
  EXPECT_EQ(res->model, "full");
  EXPECT_EQ(res->solver.termination, "CONVERGENCE");
  const test::CliRun lin = test::RunCli(Args("--model linear -o '" + dir_.File("lin.yaml") + "'"));
  ASSERT_EQ(lin.exit_code, 0) << lin.err;
  auto lres = LoadResultFile(dir_.File("lin.yaml"));
  ASSERT_TRUE(lres.ok());
  EXPECT_EQ(lres->model, "linear");
  EXPECT_FALSE(lres->solver.used);
}

}  // namespace
}  // namespace abical
