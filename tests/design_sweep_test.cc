// The paper's design analysis (design.h): |M| of the eight scheme against
// theta1 (Table 1), its optimum atan(1/sqrt 2), and the D-efficiency bound.
#include "abical/design.h"

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>

#include "abical/model.h"
#include "test_support.h"

namespace abical {
namespace {

constexpr double kDetRel = 1e-12;        // a 4x4 determinant of O(1) entries
constexpr double kOptimumTolDeg = 1e-6;  // golden section runs to 1e-10 deg; |M| is flat there

// For the eight scheme, sum_k h h^T = diag(4 c^2, 4 c^2, 8 s^2, 8) with
// c = cos(theta1), s = sin(theta1): the closed form of |sum h h^T|.
double EightDet4ClosedForm(double tilt_deg) {
  const double c = std::cos(tilt_deg * kDegToRad), s = std::sin(tilt_deg * kDegToRad);
  return 1024.0 * std::pow(c, 4) * s * s;
}

TEST(Design, EightSchemeDeterminantMatchesTheClosedForm) {
  for (double t : {5.0, 20.0, 35.0, kOptimalTiltDeg, 50.0, 75.0}) {
    const auto pos = EightPositionScheme(t).positions;
    EXPECT_NEAR(LinearInfoDet4(pos), EightDet4ClosedForm(t), kDetRel * EightDet4ClosedForm(t)) << t;
    EXPECT_NEAR(LinearInfoDet12(pos), std::pow(LinearInfoDet4(pos), 3),
                kDetRel * LinearInfoDet12(pos));
  }
}

TEST(Design, SweepArgmaxIs35DegOnA5DegGrid) {
  const auto rows = SweepEightTilt(0.0, 90.0, 5.0);
  ASSERT_EQ(rows.size(), 19u);
  EXPECT_DOUBLE_EQ(rows.front().tilt_deg, 0.0);
  EXPECT_DOUBLE_EQ(rows.back().tilt_deg, 90.0);
  size_t best = 0;
  for (size_t i = 0; i < rows.size(); ++i) {
    if (rows[i].det12 > rows[best].det12) best = i;
  }
  for (const TiltSweepRow& row : rows) {
    EXPECT_NEAR(row.det12, std::pow(EightDet4ClosedForm(row.tilt_deg), 3), 1e-10 * rows[best].det12)
        << row.tilt_deg;
  }
  EXPECT_DOUBLE_EQ(rows[best].tilt_deg, 35.0);
  // 0 and 90 deg leave an axis unseen (|M| = 0).
  EXPECT_LT(rows.front().det12, 1e-20);
  EXPECT_LT(rows.back().det12, 1e-20);
}

TEST(Design, ContinuousOptimumIsAtanOfOneOverRoot2) {
  const double expected = std::atan(1.0 / std::sqrt(2.0)) / kDegToRad;  // 35.26438968...
  EXPECT_NEAR(expected, 35.264389682754654, 1e-12);
  EXPECT_NEAR(kOptimalTiltDeg, expected, 1e-12);
  EXPECT_NEAR(OptimalEightTiltDeg(), expected, kOptimumTolDeg);
}

TEST(Design, DEfficiencyIsOneForEightAtOptimumAndForTwelve) {
  EXPECT_NEAR(LinearDEfficiency(EightPositionScheme(kOptimalTiltDeg).positions), 1.0, 1e-12);
  EXPECT_NEAR(LinearDEfficiency(TwelvePositionScheme().positions), 1.0, 1e-12);
  // Away from the optimum it drops, and a degenerate design has 0.
  const double at35 = LinearDEfficiency(EightPositionScheme(35.0).positions);
  EXPECT_LT(at35, 1.0);
  EXPECT_GT(at35, 0.999);
  EXPECT_NEAR(LinearDEfficiency(EightPositionScheme(20.0).positions),
              std::pow(EightDet4ClosedForm(20.0) / LinearInfoDet4Bound(8), 0.25), 1e-12);
  // A singular design (no gravity along z): no efficiency, up to round-off.
  EXPECT_LT(LinearDEfficiency(EightPositionScheme(0.0).positions), 1e-6);
  EXPECT_NEAR(LinearInfoDet4Bound(8), 4096.0 / 27.0, 1e-12);
}

TEST(DesignCli, SweepTiltPrintsTable1AndTheOptimum) {
  const test::CliRun r = test::RunCli("design --sweep-tilt 0:90:5");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::istringstream in(r.out);
  std::string line;
  int rows = 0;
  double best_tilt = -1, best_det = -1;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    double t, det, eff;
    if (ls >> t >> det >> eff) {
      ++rows;
      EXPECT_NEAR(det, std::pow(EightDet4ClosedForm(t), 3),
                  1e-5 * std::pow(EightDet4ClosedForm(kOptimalTiltDeg), 3))
          << line;
      if (det > best_det) best_det = det, best_tilt = t;
    }
  }
  EXPECT_EQ(rows, 19);
  EXPECT_EQ(best_tilt, 35.0);
  EXPECT_NE(r.out.find("grid maximum: theta1 = 35.000"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("continuous maximum: theta1 = 35.26439"), std::string::npos) << r.out;
}

TEST(DesignCli, SchemesAndBadRanges) {
  const std::string cfg = test::SourceDir() + "/configs/eight_position.yaml";
  test::CliRun r = test::RunCli("design '" + cfg + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("D-efficiency = 1.000000"), std::string::npos) << r.out;
  r = test::RunCli("design --scheme twelve");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("12 positions"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("D-efficiency = 1.000000"), std::string::npos) << r.out;
  for (const char* bad : {"0:90", "0:90:0", "90:0:5", "a:90:5"}) {
    r = test::RunCli(std::string("design --sweep-tilt ") + bad);
    EXPECT_EQ(r.exit_code, 2) << bad;
    EXPECT_NE(r.err.find("--sweep-tilt"), std::string::npos) << r.err;
  }
}

}  // namespace
}  // namespace abical
