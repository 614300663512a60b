// The CSV reader and the per-position statistics (dataset.h, csv.h), and the
// refusal of every bad input of issue 2 through the CLI: exit code 2, a
// message naming file, line (and column) and the problem, no output written.
#include "abical/ingest.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "abical/simulate.h"
#include "estimation/linear_fit.h"
#include "test_support.h"
#include "util/stats.h"

namespace abical {
namespace {

// Means and scatters of text-rounded numbers: %.17g round-trips exactly, so
// only the arithmetic of a few thousand additions remains.
constexpr double kStatsRel = 1e-12;

TEST(Dataset, ColumnsInAnyOrderWithOptionalAndExtraColumns) {
  const std::string csv =
      "vz,comment,rotary_deg,position,temp_c,vy,time_s,tilt_deg,vx\n"
      "0.3,first,90,A,25.0,0.2,0.0,35.5,0.1\n"
      "0.5,second,90,A,25.2,0.4,0.1,35.5,0.3\n"
      "1.5,,0,B,26.0,1.4,0.2,0,1.3\n";
  auto d = ParseDatasetCsv(csv, "order.csv");
  ASSERT_TRUE(d.ok()) << d.status().message();
  ASSERT_EQ(d->positions.size(), 2u);
  const PositionData& a = d->positions[0];
  EXPECT_EQ(a.label, "A");
  EXPECT_EQ(a.count, 2);
  EXPECT_DOUBLE_EQ(a.tilt_deg, 35.5);
  EXPECT_DOUBLE_EQ(a.rotary_deg, 90.0);
  EXPECT_NEAR(a.mean[0], 0.2, 1e-15);
  EXPECT_NEAR(a.mean[1], 0.3, 1e-15);
  EXPECT_NEAR(a.mean[2], 0.4, 1e-15);
  EXPECT_NEAR(a.stddev[0], std::sqrt(0.02), 1e-15);
  EXPECT_NEAR(a.temp_mean_c, 25.1, 1e-12);
  EXPECT_DOUBLE_EQ(a.time_first_s, 0.0);
  EXPECT_DOUBLE_EQ(a.time_last_s, 0.1);
  EXPECT_EQ(a.first_line, 2);
  EXPECT_EQ(a.last_line, 3);
  EXPECT_EQ(d->positions[1].label, "B");
  EXPECT_EQ(d->total_samples, 3);
  ASSERT_EQ(d->notes.size(), 1u);
  EXPECT_NE(d->notes[0].find("'comment'"), std::string::npos) << d->notes[0];
  EXPECT_NE(d->notes[0].find("ignored"), std::string::npos) << d->notes[0];
}

TEST(Dataset, WithoutOptionalColumnsTimeAndTemperatureAreNaN) {
  auto d = ParseDatasetCsv("position,tilt_deg,rotary_deg,vx,vy,vz\n1,0,0,1,2,3\n", "min.csv");
  ASSERT_TRUE(d.ok()) << d.status().message();
  EXPECT_TRUE(d->notes.empty());
  EXPECT_TRUE(std::isnan(d->positions[0].temp_mean_c));
  EXPECT_TRUE(std::isnan(d->positions[0].time_first_s));
  EXPECT_TRUE(d->SingleSamplePositions());
}

// Welford's running statistics against the textbook two-pass formulas, on
// values with a large common offset (where the naive one-pass sum of squares
// loses every digit).
TEST(Dataset, WelfordMatchesTwoPassReference) {
  NormalRng rng(3);
  std::vector<Eigen::Vector3d> xs;
  RunningStats rs;
  for (int k = 0; k < 5000; ++k) {
    const Eigen::Vector3d x(1e3 + 1e-4 * rng.Normal(), -2.5 + 3e-7 * rng.Normal(),
                            1.25 + 2e-6 * rng.Normal());
    xs.push_back(x);
    rs.Add(x);
  }
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& x : xs) mean += x;
  mean /= static_cast<double>(xs.size());
  Eigen::Vector3d ss = Eigen::Vector3d::Zero();
  for (const auto& x : xs) ss += (x - mean).cwiseAbs2();
  const Eigen::Vector3d sd = (ss / static_cast<double>(xs.size() - 1)).cwiseSqrt();
  EXPECT_EQ(rs.count, 5000);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(rs.mean[i], mean[i], kStatsRel * std::abs(mean[i]));
    // The scatter is 1e-7 of the offset on axis 0: relative accuracy 1e-6 is
    // what a stable algorithm keeps (a naive sum of squares keeps none).
    EXPECT_NEAR(rs.Stddev()[i], sd[i], 1e-6 * sd[i]) << i;
  }
  RunningStats one;
  one.Add(Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(one.Stddev(), Eigen::Vector3d::Zero());
}

// A raw log (many rows per position) and the same run averaged to one row
// per position give the same means; the raw log's statistics equal the
// two-pass ones of its rows.
TEST(Dataset, RawLogAndOneRowPerPositionAgree) {
  SimulationOptions o;
  o.samples_per_position = 50;
  o.sigma = 2e-6;
  o.seed = 11;
  const Scheme scheme = EightPositionScheme();
  const Calibration truth = test::QuartzFlexTruth();
  auto raw = ParseDatasetCsv(SimulateCsv(truth, scheme, o), "raw.csv");
  ASSERT_TRUE(raw.ok()) << raw.status().message();
  const Dataset direct = SimulateDataset(truth, scheme, o);
  ASSERT_EQ(raw->positions.size(), 8u);
  EXPECT_FALSE(raw->SingleSamplePositions());
  EXPECT_EQ(raw->total_samples, 400);
  std::string averaged = "position,tilt_deg,rotary_deg,vx,vy,vz\n";
  for (size_t k = 0; k < 8; ++k) {
    const PositionData& p = raw->positions[k];
    EXPECT_EQ(p.count, 50);
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(p.mean[i], direct.positions[k].mean[i], kStatsRel * 2.0);
      EXPECT_NEAR(p.stddev[i], direct.positions[k].stddev[i], 1e-9 * o.sigma);
    }
    char line[256];
    std::snprintf(line, sizeof(line), "%s,%.17g,%.17g,%.17g,%.17g,%.17g\n", p.label.c_str(),
                  p.tilt_deg, p.rotary_deg, p.mean[0], p.mean[1], p.mean[2]);
    averaged += line;
  }
  auto avg = ParseDatasetCsv(averaged, "avg.csv");
  ASSERT_TRUE(avg.ok()) << avg.status().message();
  EXPECT_TRUE(avg->SingleSamplePositions());
  // A floor far above the scatter gives every raw position the same weight,
  // as the one-row fit has: then the point estimates must be equal.
  LinearFitOptions equal_weights;
  equal_weights.noise.sigma_floor = 1.0;
  auto fr = FitLinear(*raw, equal_weights);
  auto fa = FitLinear(*avg, LinearFitOptions{});
  ASSERT_TRUE(fr.ok() && fa.ok());
  EXPECT_EQ(fr->fit.sigma_source, "scatter");
  EXPECT_EQ(fa->fit.sigma_source, "residuals");
  for (ParamId id : TriadLinearParams()) {
    EXPECT_NEAR(fr->calibration.Get(id), fa->calibration.Get(id), 1e-6 * fa->Sigma(id))
        << ParamName(id);
  }
}

// ---- Bad input through the CLI --------------------------------------------

const std::string kHeader = "position,tilt_deg,rotary_deg,vx,vy,vz\n";

struct BadRun {
  test::CliRun run;
  bool wrote_output = true;
};

BadRun CalibrateText(const std::string& csv, const std::string& extra_flags = "") {
  test::TempDir dir;
  const std::string data = dir.File("bad.csv"), out = dir.File("result.yaml");
  test::WriteText(data, csv);
  BadRun b;
  b.run = test::RunCli("calibrate '" + test::SourceDir() + "/configs/eight_position.yaml' '" +
                       data + "' -o '" + out + "' " + extra_flags);
  b.wrote_output = test::FileExists(out);
  // Nothing else either (no temporary file left behind).
  EXPECT_EQ(test::ListDir(dir.path()).size(), b.wrote_output ? 2u : 1u);
  return b;
}

// Eight good positions, one row each, with a little noise (the residuals
// give the sigma, so they must not be exactly zero).
std::string GoodRows() {
  std::string s;
  const Scheme e = EightPositionScheme();
  NormalRng rng(1);
  for (size_t k = 0; k < e.positions.size(); ++k) {
    Eigen::Vector3d v =
        PredictOutput(test::QuartzFlexTruth(), e.positions[k].tilt_deg, e.positions[k].rotary_deg);
    for (int i = 0; i < 3; ++i) v[i] += 2e-6 * rng.Normal();
    char line[256];
    std::snprintf(line, sizeof(line), "p%zu,%.17g,%.17g,%.17g,%.17g,%.17g\n", k + 1,
                  e.positions[k].tilt_deg, e.positions[k].rotary_deg, v[0], v[1], v[2]);
    s += line;
  }
  return s;
}

void ExpectRefused(const BadRun& b, const std::vector<std::string>& in_message) {
  EXPECT_EQ(b.run.exit_code, 2) << b.run.err;
  EXPECT_FALSE(b.wrote_output);
  EXPECT_TRUE(b.run.out.empty()) << b.run.out;
  for (const auto& s : in_message) {
    EXPECT_NE(b.run.err.find(s), std::string::npos) << "'" << s << "' not in: " << b.run.err;
  }
}

TEST(DatasetRefusal, GoodDataIsAccepted) {
  // The control for the cases below: the same rows calibrate fine.
  const BadRun b = CalibrateText(kHeader + GoodRows());
  EXPECT_EQ(b.run.exit_code, 0) << b.run.err;
  EXPECT_TRUE(b.wrote_output);
}

TEST(DatasetRefusal, MissingColumn) {
  ExpectRefused(CalibrateText("position,tilt_deg,rotary_deg,vx,vy\n1,0,0,1,2\n"),
                {"bad.csv:1:", "missing required column 'vz'"});
}

TEST(DatasetRefusal, DuplicateColumn) {
  ExpectRefused(CalibrateText("position,tilt_deg,rotary_deg,vx,vy,vz,vx\n" + GoodRows()),
                {"bad.csv:1:7:", "duplicate column 'vx'"});
}

TEST(DatasetRefusal, NonNumericFieldNamesFileLineColumnAndText) {
  ExpectRefused(CalibrateText(kHeader + GoodRows() + "p9,0,0,0.1,1.2x5,0.3\n"),
                {"bad.csv:10:5:", "column 'vy'", "'1.2x5'"});
}

TEST(DatasetRefusal, DecimalCommaIsNamed) {
  ExpectRefused(CalibrateText(kHeader + "p1,0,0,0,1,5,0.1\n"), {"bad.csv:2:", "decimal comma"});
}

TEST(DatasetRefusal, NaN) {
  ExpectRefused(CalibrateText(kHeader + GoodRows() + "p9,0,0,nan,1,0\n"),
                {"bad.csv:10:4:", "column 'vx'", "'nan'", "finite"});
}

TEST(DatasetRefusal, Inf) {
  ExpectRefused(CalibrateText(kHeader + "p1,inf,0,0,1,0\n" + GoodRows()),
                {"bad.csv:2:2:", "column 'tilt_deg'", "'inf'", "finite"});
  ExpectRefused(CalibrateText(kHeader + "p1,0,0,0,1,-Infinity\n"), {"bad.csv:2:6:", "finite"});
}

TEST(DatasetRefusal, PositionWhoseRowsDisagreeOnItsAngles) {
  ExpectRefused(CalibrateText(kHeader + GoodRows() + "p3,35.26,180,0,1,0\n"),
                {"bad.csv:10:", "position 'p3'", "must agree on its angles", "line 4"});
}

TEST(DatasetRefusal, FewerPositionsThanTheModelNeeds) {
  for (const char* model : {"full", "linear"}) {
    ExpectRefused(CalibrateText(kHeader + "a,0,0,0,1,0\nb,0,90,1,0,0\nc,90,0,0,0,-1\n",
                                std::string("--model ") + model),
                  {"bad.csv", "3 position", "at least"});
  }
}

TEST(DatasetRefusal, EmptyFile) {
  ExpectRefused(CalibrateText(""), {"bad.csv", "empty file"});
  ExpectRefused(CalibrateText("\n# only a comment\n"), {"bad.csv", "empty file"});
  ExpectRefused(CalibrateText(kHeader), {"bad.csv", "no data rows"});
}

// All positions at one tilt: the gravity directions lie on a cone, f_z is
// the same everywhere, and the z column of K cannot be told from the bias.
TEST(DatasetRefusal, RankDeficientDesignNamesTheParameters) {
  std::string rows;
  int k = 0;
  for (double psi : {0.0, 45.0, 90.0, 135.0, 180.0, 225.0, 270.0, 315.0}) {
    const Eigen::Vector3d v = PredictOutput(test::QuartzFlexTruth(), 35.0, psi);
    char line[256];
    std::snprintf(line, sizeof(line), "q%d,35,%g,%.17g,%.17g,%.17g\n", ++k, psi, v[0], v[1], v[2]);
    rows += line;
  }
  for (const char* model : {"full", "linear"}) {
    const BadRun b = CalibrateText(kHeader + rows, std::string("--model ") + model);
    ExpectRefused(b, {"bad.csv", "cannot separate"});
    for (const char* p : {"scale_z", "bias_x", "bias_y", "bias_z"}) {
      EXPECT_NE(b.run.err.find(p), std::string::npos) << model << ": " << p << " in " << b.run.err;
    }
  }
}

}  // namespace
}  // namespace abical
