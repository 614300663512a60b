// Recalibration drift between two simulated calibrations.
#include "abical/qa.h"

#include <gtest/gtest.h>

#include "abical/calibrate.h"
#include "abical/result.h"
#include "abical/simulate.h"
#include "test_support.h"

namespace abical {
namespace {

CalibrationResult Calibrate(const Calibration& truth, uint64_t seed) {
  SimulationOptions so;
  so.samples_per_position = 100;
  so.sigma = 2e-5;
  so.seed = seed;
  auto r = FitWithConfig(SimulateDataset(truth, EightPositionScheme(), so), Config());
  EXPECT_TRUE(r.ok()) << r.status().message();
  return *r;
}

TEST(Compare, SameInstrumentTwiceShowsNoDrift) {
  const Calibration truth = test::QuartzFlexTruth();
  const DriftReport d = *CompareResults(Calibrate(truth, 1), Calibrate(truth, 2), DriftOptions());
  ASSERT_EQ(d.params.size(), 12u);
  for (const auto& p : d.params) {
    EXPECT_FALSE(p.significant) << ParamName(p.id) << " z = " << p.z;
    EXPECT_NEAR(p.sigma, std::hypot(p.old_sigma, p.new_sigma), 1e-20);
  }
  EXPECT_FALSE(d.Drift());
  EXPECT_EQ(d.chi2_dof, 12);
  EXPECT_GT(d.chi2_p_value, 1e-3);
}

TEST(Compare, SimulatedDriftIsFlaggedOnThatParameter) {
  const Calibration truth = test::QuartzFlexTruth();
  const CalibrationResult before = Calibrate(truth, 1);
  Calibration drifted = truth;
  // 10 sigma of the change on bias_y, 8 sigma on mis_zx.
  const double sb = std::hypot(before.Sigma(pid::kBiasY), before.Sigma(pid::kBiasY));
  const double sm = std::hypot(before.Sigma(pid::kMisZX), before.Sigma(pid::kMisZX));
  drifted.bias[1] += 10 * sb;
  drifted.mis[4] += 8 * sm;
  const DriftReport d = *CompareResults(before, Calibrate(drifted, 2), DriftOptions());
  for (const auto& p : d.params) {
    const bool should = p.id == pid::kBiasY || p.id == pid::kMisZX;
    EXPECT_EQ(p.significant, should) << ParamName(p.id) << " z = " << p.z;
  }
  EXPECT_TRUE(d.Drift());
  EXPECT_LT(d.chi2_p_value, 1e-6);
}

TEST(Compare, ConfiguredDriftLimitFlagsASmallButTooLargeChange) {
  const Calibration truth = test::QuartzFlexTruth();
  const CalibrationResult a = Calibrate(truth, 1), b = Calibrate(truth, 2);
  DriftOptions o;
  const double change = std::abs(b.calibration.scale[0] - a.calibration.scale[0]);
  o.limits[pid::kScaleX].drift = 0.5 * change;  // tighter than the change
  o.limits[pid::kScaleY].drift = 1.0;           // generous
  const DriftReport d = *CompareResults(a, b, o);
  for (const auto& p : d.params) {
    EXPECT_EQ(p.beyond_limit, p.id == pid::kScaleX) << ParamName(p.id);
  }
  EXPECT_TRUE(d.Drift());
}

TEST(CompareCli, ExitCodesFollowTheDrift) {
  const Calibration truth = test::QuartzFlexTruth();
  test::TempDir dir;
  const CalibrationResult a = Calibrate(truth, 1);
  Calibration drifted = truth;
  drifted.scale[2] *= 1.0 + 200e-6;  // 200 ppm
  test::WriteText(dir.File("a.yaml"), ResultToYaml(a));
  test::WriteText(dir.File("b.yaml"), ResultToYaml(Calibrate(truth, 2)));
  test::WriteText(dir.File("c.yaml"), ResultToYaml(Calibrate(drifted, 3)));
  auto run = test::RunCli("compare '" + dir.File("a.yaml") + "' '" + dir.File("b.yaml") + "'");
  EXPECT_EQ(run.exit_code, 0) << run.out << run.err;
  EXPECT_NE(run.out.find("no significant drift"), std::string::npos);
  run = test::RunCli("compare '" + dir.File("a.yaml") + "' '" + dir.File("c.yaml") + "' -o '" +
                     dir.File("d.yaml") + "'");
  EXPECT_EQ(run.exit_code, 1) << run.out << run.err;
  EXPECT_NE(run.out.find("DRIFT"), std::string::npos);
  EXPECT_NE(test::ReadText(dir.File("d.yaml")).find("drift: true"), std::string::npos);
  // A config drift limit of 1 (output units/g) on scale_z... and a bad config.
  test::WriteText(dir.File("bad.yaml"), "qa:\n  scale_q: {drift: 1}\n");
  run = test::RunCli("compare '" + dir.File("a.yaml") + "' '" + dir.File("b.yaml") +
                     "' --config '" + dir.File("bad.yaml") + "'");
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.err.find("bad.yaml:2"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("scale_q"), std::string::npos) << run.err;
  run = test::RunCli("compare '" + dir.File("a.yaml") + "' '" + dir.File("missing.yaml") + "'");
  EXPECT_EQ(run.exit_code, 2);
}

}  // namespace
}  // namespace abical
