// Still detection on the real peer logs in ../shared/peers (skipped when
// absent): every hold found at default settings, and a gravity-norm
// calibration of each that converges.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <vector>

#include "abical/ingest.h"
#include "abical/result.h"
#include "estimation/gravity_fit.h"
#include "test_support.h"

namespace abical {
namespace {

std::string CkLog() { return test::SharedDir() + "/peers/ck-explorer/acc_log.csv"; }
std::string XsensLog() { return test::SharedDir() + "/peers/imu_tk/xsens_acc.mat"; }

// CK-Explorer: 160 holds of 100 samples, back to back, no time column; the
// upside-down holds scatter twice as much. Only the sample rate is given.
TEST(StillPeers, CkExplorerAllHoldsAtDefaultSettings) {
  if (!test::FileExists(CkLog())) GTEST_SKIP() << CkLog() << " is absent";
  IngestOptions o;
  o.orientation = "unknown";
  o.static_detect.rate_hz = 100.0;  // the source states none: it only sets the time axis
  auto obs = LoadObservations(CkLog(), o);
  ASSERT_TRUE(obs.ok()) << obs.status().message();
  constexpr int kHolds = 160, kPerHold = 100;
  // Hold h is lines 2 + 100 h .. 101 + 100 h (line 1: the header).
  std::vector<int> found(kHolds, 0);
  int rejected = 0;
  for (const StaticInterval& iv : obs->intervals) {
    if (!iv.rejected.empty()) {
      ++rejected;
      continue;
    }
    // The hold holding most of the interval's lines.
    const long h = ((iv.first_line + iv.last_line) / 2 - 2) / kPerHold;
    ASSERT_GE(h, 0);
    ASSERT_LT(h, kHolds);
    // At most a few samples of a neighbouring hold: the window across a
    // small jump may join (0.2 s windows do not align with the holds).
    constexpr long kStraddle = 5;
    EXPECT_GE(iv.first_line, 2 + kPerHold * h - kStraddle) << "hold " << h + 1;
    EXPECT_LE(iv.last_line, 101 + kPerHold * h + kStraddle) << "hold " << h + 1;
    // A hand-held hold of 1 s: at least 40% of it is averaged.
    EXPECT_GE(iv.count, 40) << "hold " << h + 1;
    ++found[h];
  }
  for (int h = 0; h < kHolds; ++h) EXPECT_EQ(found[h], 1) << "hold " << h + 1;
  EXPECT_EQ(obs->data.positions.size(), static_cast<size_t>(kHolds));
  std::printf("CK-Explorer: %zu intervals, %d rejected\n", obs->data.positions.size(), rejected);
}

TEST(StillPeers, XsensLogAtLeastAsManyIntervalsAsImuTk) {
  if (!test::FileExists(XsensLog())) GTEST_SKIP() << XsensLog() << " is absent";
  IngestOptions o;
  o.orientation = "unknown";
  auto obs = LoadObservations(XsensLog(), o);
  ASSERT_TRUE(obs.ok()) << obs.status().message();
  // imu_tk finds 38 with its init period; the log has ~37 orientations after it.
  EXPECT_GE(obs->data.positions.size(), 38u);
  EXPECT_LE(obs->data.positions.size(), 50u);
  std::printf("imu_tk Xsens: %zu intervals, %s\n", obs->data.positions.size(),
              SummariseRejected(obs->intervals).c_str());
}

// A calibrate run of each log converges (exit 0) and says chi^2/dof.
void CalibrateConverges(const std::string& log, const std::string& flags) {
  test::TempDir dir;
  test::WriteText(dir.File("c.yaml"), "");
  const std::string out = dir.File("r.yaml");
  auto run = test::RunCli("calibrate '" + dir.File("c.yaml") + "' '" + log +
                          "' --orientation unknown " + flags + " -o '" + out + "'");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  auto r = LoadResultFile(out);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->model, "gravity_norm");
  EXPECT_EQ(r->solver.termination, "CONVERGENCE");
  std::printf("%s: %d positions, chi2 %.1f for %d dof\n", log.c_str(), r->fit.positions,
              r->fit.chi2, r->fit.dof);
  EXPECT_NE(test::ReadText(out).find("static_intervals:"), std::string::npos);
}

TEST(StillPeers, CalibrateConvergesOnCkExplorer) {
  if (!test::FileExists(CkLog())) GTEST_SKIP() << CkLog() << " is absent";
  CalibrateConverges(CkLog(), "--rate 100");
}

TEST(StillPeers, CalibrateConvergesOnXsens) {
  if (!test::FileExists(XsensLog())) GTEST_SKIP() << XsensLog() << " is absent";
  CalibrateConverges(XsensLog(), "--gravity 9.81744 --gravity-unit m/s2");
}

}  // namespace
}  // namespace abical
