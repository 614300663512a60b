// abical noise --longest-still on logs of one orientation (a lab's static
// log with a disturbance in it) and on a real hand-held log: the longest still
// stretch is found whatever the number of orientations, and --columns reads
// another tool's column names.
#include <cmath>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "abical/noise.h"
#include "test_support.h"

namespace abical {
namespace {

// 30 s still, 3 s of handling (a tilt of a few degrees with vibration), 60 s
// still at the same orientation: one orientation, two still stretches.
std::string OneOrientationLog() {
  AxisNoise n;
  n.white = {true, 2e-4, 0.0};
  const double rate = 100.0;
  const long total = static_cast<long>(93 * rate);
  const auto y0 = SimulateNoise(n, 1.0 / rate, total, 11);
  const auto y1 = SimulateNoise(n, 1.0 / rate, total, 12);
  const auto y2 = SimulateNoise(n, 1.0 / rate, total, 13);
  std::string csv = "Acc_X [g];Acc_Y [g];Acc_Z [g]\n";
  char b[128];
  for (long i = 0; i < total; ++i) {
    const double t = double(i) / rate;
    double dx = 0.0, dz = 0.0;
    if (t >= 30.0 && t < 33.0) {
      dx = 0.05 * std::sin(2 * M_PI * 7.0 * t);  // handling: 50 mg at 7 Hz
      dz = 0.02;
    }
    std::snprintf(b, sizeof b, "%.9f;%.9f;%.9f\n", 0.01 + dx + y0[i], 0.02 + y1[i],
                  0.9997 + dz + y2[i]);
    csv += b;
  }
  return csv;
}

TEST(AllanStill, LongestStillOfAOneOrientationLogWithAnotherToolsColumns) {
  test::TempDir dir;
  test::WriteText(dir.File("static.csv"), OneOrientationLog());
  AllanOptions o;
  o.rate_hz = 100.0;
  o.longest_still = true;
  o.columns.map = {{"vx", "acc_x"}, {"vy", "acc_y"}, {"vz", "acc_z"}};
  auto a = AnalyzeAllanLog(dir.File("static.csv"), o);
  ASSERT_TRUE(a.ok()) << a.status().message();
  // The 60 s stretch (its ends cut by the detector's window tests), not the 30 s one.
  EXPECT_GT(a->start_s, 32.9);
  EXPECT_GT(a->end_s - a->start_s, 55.0);
  for (int k = 0; k < 3; ++k) {
    ASSERT_TRUE(a->axis[k].white.present) << k;
    EXPECT_LT(std::abs(a->axis[k].white.value - 2e-4), 4 * a->axis[k].white.sigma)
        << k << ": " << a->axis[k].white.value << " +- " << a->axis[k].white.sigma;
  }
  // The same through the command line, the mapping given by --columns.
  auto r = test::RunCli("noise " + dir.File("static.csv") +
                        " --rate 100 --longest-still --columns vx=acc_x,vy=acc_y,vz=acc_z");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  // Without the mapping the Acc_X names are read through their aliases too;
  // a mapping to a column the log lacks is refused, naming it.
  r = test::RunCli("noise " + dir.File("static.csv") + " --rate 100 --columns vx=ax_raw");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("ax_raw"), std::string::npos) << r.err;
}

// imucal's hand-held session: six holds, one per axis up and down, too few
// orientations for a gravity-norm calibration but enough still stretches for
// the noise. The longest hold is analysed.
TEST(AllanStill, ImucalSessionLongestHold) {
  const std::string log = test::SharedDir() + "/peers/imucal/example_ferraris_session.csv";
  if (!test::FileExists(log)) GTEST_SKIP() << log << " is absent";
  AllanOptions o;
  o.rate_hz = 102.4;
  o.longest_still = true;
  auto a = AnalyzeAllanLog(log, o);
  ASSERT_TRUE(a.ok()) << a.status().message();
  EXPECT_GT(a->end_s - a->start_s, 5.0);
  EXPECT_GT(a->samples, 500);
  for (int k = 0; k < 3; ++k) EXPECT_TRUE(a->axis[k].white.present) << k;
}

}  // namespace
}  // namespace abical
