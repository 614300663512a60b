// The paper's comparison, reproduced on the bundled datasets: the eight- and
// twelve-position methods agree on K^-1's diagonal and on the biases to
// about 1e-5 relative and on the misalignments to within 2 arcsec, and both
// are within 4 sigma of the truth. Prints the table of docs/design.md's section
// "The paper's comparison, reproduced".
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include <Eigen/Dense>

#include "abical/config.h"
#include "abical/ingest.h"
#include "abical/report.h"
#include "abical/result.h"
#include "abical/simulate.h"
#include "estimation/linear_fit.h"
#include "test_support.h"

namespace abical {
namespace {

// The paper's statements.
constexpr double kKinvDiagRel = 1e-5;
constexpr double kBiasRel = 1e-5;
constexpr double kMisArcsec = 2.0;
constexpr double kTruthSigmas = 4.0;

std::string Src(const std::string& rel) { return test::SourceDir() + "/" + rel; }

struct Fits {
  CalibrationResult linear;
  CalibrationResult full;  // the product default (configs' model.type)
};

Fits Calibrate(const std::string& config, const std::string& data) {
  Fits run;
  auto c = LoadConfigFile(Src(config));
  EXPECT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(c->model.type, "full");
  auto d = ReadDatasetCsv(Src(data));
  EXPECT_TRUE(d.ok()) << d.status().message();
  if (!c.ok() || !d.ok()) return run;
  LinearFitOptions o;
  o.noise = c->noise;
  o.outlier_threshold = c->robust.outlier_threshold;
  o.output_unit = c->sensor.output_unit;
  o.nominal_scale = c->sensor.nominal_scale;
  auto r = FitLinear(*d, o);
  EXPECT_TRUE(r.ok()) << r.status().message();
  if (r.ok()) run.linear = *r;
  // The full model through the CLI with the config as shipped.
  test::TempDir dir;
  const test::CliRun cli = test::RunCli("calibrate '" + Src(config) + "' '" + Src(data) + "' -o '" +
                                        dir.File("r.yaml") + "'");
  EXPECT_EQ(cli.exit_code, 0) << cli.err;
  auto f = LoadResultFile(dir.File("r.yaml"));
  EXPECT_TRUE(f.ok()) << f.status().message();
  if (f.ok()) run.full = *f;
  return run;
}

// docs/design.md's table (people's units), printed by the agreement test.
void PrintTable(const Calibration& truth, const Fits& eight, const Fits& twelve) {
  std::printf("| parameter | truth | eight ± 1σ | twelve ± 1σ |\n|---|---|---|---|\n");
  CalibrationResult truth_result = eight.linear;
  truth_result.calibration = truth;
  for (ParamId id : TriadLinearParams()) {
    const PeopleValue t = ToPeopleUnits(truth_result, id);
    const PeopleValue e = ToPeopleUnits(eight.linear, id);
    const PeopleValue w = ToPeopleUnits(twelve.linear, id);
    std::printf("| %s, %s | %+.3f | %+.3f ± %.3f | %+.3f ± %.3f |\n", ParamName(id), t.unit,
                t.value, e.value, e.sigma, w.value, w.sigma);
  }
  for (int i = 0; i < 3; ++i) {
    const Eigen::Matrix3d kinv_truth = KFromCalibration(truth).inverse();
    std::printf("| K_inv(%d,%d), g/mA | %.9f | %.9f | %.9f |\n", i + 1, i + 1, kinv_truth(i, i),
                eight.linear.K_inv(i, i), twelve.linear.K_inv(i, i));
  }
  for (int i = 0; i < 3; ++i) {
    const ParamId id = pid::kBiasX + i;
    std::printf("%s: |eight - twelve| / |twelve| = %.2g\n", ParamName(id),
                std::abs(eight.linear.calibration.Get(id) - twelve.linear.calibration.Get(id)) /
                    std::abs(twelve.linear.calibration.Get(id)));
    std::printf("K_inv(%d,%d): relative difference %.2g\n", i + 1, i + 1,
                std::abs(eight.linear.K_inv(i, i) - twelve.linear.K_inv(i, i)) /
                    std::abs(twelve.linear.K_inv(i, i)));
  }
  double max_mis = 0;
  for (ParamId id = pid::kMisXY; id <= pid::kMisZY; id = id + 1)
    max_mis = std::max(
        max_mis, std::abs(eight.linear.calibration.Get(id) - twelve.linear.calibration.Get(id)) *
                     kRadToArcsec);
  std::printf("largest misalignment difference: %.4f arcsec\n", max_mis);
}

class PaperComparison : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto t = LoadTruthFile(Src("datasets/abi_truth.yaml"));
    ASSERT_TRUE(t.ok()) << t.status().message();
    truth_ = *t;
    eight_ = Calibrate("configs/eight_position.yaml", "datasets/abi_eight.csv");
    twelve_ = Calibrate("configs/twelve_position.yaml", "datasets/abi_twelve.csv");
  }
  static Calibration truth_;
  static Fits eight_, twelve_;
};
Calibration PaperComparison::truth_;
Fits PaperComparison::eight_, PaperComparison::twelve_;

TEST_F(PaperComparison, DatasetsAreWhatTheReadmeCommandsWrite) {
  test::TempDir dir;
  for (const auto& [scheme, seed] : {std::pair{"eight", 8}, std::pair{"twelve", 12}}) {
    const std::string out = dir.File(std::string(scheme) + ".csv");
    const test::CliRun r =
        test::RunCli("simulate --truth '" + Src("datasets/abi_truth.yaml") + "' --scheme " +
                     scheme + " --samples 1000 --sigma 4e-7 --seed " + std::to_string(seed) +
                     " --rate 1 -o '" + out + "'");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const std::string committed =
        test::ReadText(Src(std::string("datasets/abi_") + scheme + ".csv"));
    EXPECT_LT(committed.size(), 2u << 20);
    EXPECT_TRUE(test::ReadText(out) == committed) << scheme << ": regenerated file differs";
  }
}

TEST_F(PaperComparison, BothMethodsAreWithin4SigmaOfTheTruth) {
  for (const Fits* run : {&eight_, &twelve_}) {
    ASSERT_EQ(run->linear.estimated.size(), 12u);
    EXPECT_GT(run->linear.fit.p_value, 1e-3) << "the residuals do not fit the scatter";
    for (ParamId id : TriadLinearParams()) {
      EXPECT_LT(std::abs(run->linear.calibration.Get(id) - truth_.Get(id)),
                kTruthSigmas * run->linear.Sigma(id))
          << run->linear.fit.positions << " positions, " << ParamName(id);
    }
  }
}

TEST_F(PaperComparison, EightAndTwelveAgreeAsThePaperReports) {
  const CalibrationResult& a = eight_.linear;
  const CalibrationResult& b = twelve_.linear;
  ASSERT_EQ(a.fit.positions, 8);
  ASSERT_EQ(b.fit.positions, 12);
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(std::abs(a.K_inv(i, i) - b.K_inv(i, i)) / std::abs(b.K_inv(i, i)), kKinvDiagRel)
        << "K_inv(" << i << "," << i << ")";
    const ParamId bias = pid::kBiasX + i;
    const double db = std::abs(a.calibration.Get(bias) - b.calibration.Get(bias));
    EXPECT_LT(db / std::abs(b.calibration.Get(bias)), kBiasRel) << ParamName(bias);
    // Fair, not lucky: with these datasets' noise the expected difference is
    // 4 sigma inside the statement.
    const double sd = std::hypot(a.Sigma(bias), b.Sigma(bias));
    EXPECT_LT(4.0 * sd / std::abs(truth_.Get(bias)), kBiasRel) << ParamName(bias);
  }
  for (ParamId id = pid::kMisXY; id <= pid::kMisZY; id = id + 1) {
    EXPECT_LT(std::abs(a.calibration.Get(id) - b.calibration.Get(id)) * kRadToArcsec, kMisArcsec)
        << ParamName(id);
  }
  PrintTable(truth_, eight_, twelve_);
}

// The configs ship model.type: full; without turntable errors and k2 it is
// a reparameterisation of the linear model and must give the same fit.
TEST_F(PaperComparison, FullModelOfTheConfigsEqualsTheLinearFit) {
  for (const Fits* run : {&eight_, &twelve_}) {
    EXPECT_EQ(run->full.model, "full");
    ASSERT_EQ(run->full.estimated.size(), 12u);
    for (ParamId id : TriadLinearParams()) {
      EXPECT_NEAR(run->full.calibration.Get(id), run->linear.calibration.Get(id),
                  1e-3 * run->linear.Sigma(id))
          << ParamName(id);
      EXPECT_NEAR(run->full.Sigma(id), run->linear.Sigma(id), 1e-3 * run->linear.Sigma(id))
          << ParamName(id);
    }
  }
}

}  // namespace
}  // namespace abical
