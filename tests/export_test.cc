// Export to imu_tk's .calib and imucal's JSON (abical/result.h): what the peer
// computes from the exported file is abical's specific force, times the unit
// per g, to rounding (imucal: in abical's frame; imu_tk: in its own gauge, a
// rotation of it, so norms and inner products agree).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "abical/calibrate.h"
#include "abical/config.h"
#include "abical/ingest.h"
#include "abical/result.h"
#include "test_support.h"

namespace abical {
namespace {

constexpr double kMs2PerG = 9.80665;
constexpr double kRoundoff = 1e-12;  // relative: a few products of well-conditioned 3x3s

CalibrationResult FitExample() {
  auto c = LoadConfigFile(test::SourceDir() + "/configs/eight_position.yaml");
  EXPECT_TRUE(c.ok());
  auto obs = LoadObservations(test::SourceDir() + "/datasets/abi_eight.csv", c->ingest);
  EXPECT_TRUE(obs.ok());
  auto r = Calibrate(*obs, *c);
  EXPECT_TRUE(r.ok()) << r.status().message();
  return *r;
}

std::vector<Eigen::Vector3d> Readings(const CalibrationResult& r) {
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<Eigen::Vector3d> v;
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector3d f(n(rng), n(rng), n(rng));
    v.push_back(r.K * f + Eigen::Map<const Eigen::Vector3d>(r.calibration.bias.data()));
  }
  return v;
}

TEST(Export, ImuTkGivesTheSpecificForceInItsGauge) {
  const CalibrationResult r = FitExample();
  auto text = ToImuTkCalib(r, kMs2PerG);
  ASSERT_TRUE(text.ok()) << text.status().message();
  std::istringstream in(*text);
  Eigen::Matrix3d T, S;
  Eigen::Vector3d b;
  for (int i = 0; i < 9; ++i) in >> T(i / 3, i % 3);
  for (int i = 0; i < 9; ++i) in >> S(i / 3, i % 3);
  for (int i = 0; i < 3; ++i) in >> b(i);
  ASSERT_FALSE(in.fail());
  // imu_tk's accelerometer form: T unit upper triangular, S diagonal positive.
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(T(i, i), 1.0);
    EXPECT_GT(S(i, i), 0.0);
    for (int j = 0; j < 3; ++j) {
      if (j < i) EXPECT_EQ(T(i, j), 0.0);
      if (j != i) EXPECT_EQ(S(i, j), 0.0);
    }
    EXPECT_EQ(b(i), r.calibration.bias[i]);
  }
  const auto v = Readings(r);
  for (size_t i = 0; i + 1 < v.size(); ++i) {
    const Eigen::Vector3d a1 = T * S * (v[i] - b), a2 = T * S * (v[i + 1] - b);
    const Eigen::Vector3d f1 = kMs2PerG * r.K_inv * (v[i] - b);
    const Eigen::Vector3d f2 = kMs2PerG * r.K_inv * (v[i + 1] - b);
    EXPECT_NEAR(a1.dot(a2), f1.dot(f2), kRoundoff * f1.norm() * f2.norm());
    EXPECT_NEAR(a1.norm(), f1.norm(), kRoundoff * f1.norm());
  }
  // A rotation, not a reflection: the same handedness.
  const Eigen::Matrix3d A = T * S, F = kMs2PerG * r.K_inv;
  EXPECT_GT(A.determinant() * F.determinant(), 0.0);
}

TEST(Export, ImucalGivesTheSpecificForceInAbicalsFrame) {
  const CalibrationResult r = FitExample();
  auto text = ToImucalJson(r, kMs2PerG, "m/s^2");
  ASSERT_TRUE(text.ok()) << text.status().message();
  const nlohmann::json j = nlohmann::json::parse(*text);
  EXPECT_EQ(j["cal_type"], "Ferraris");
  EXPECT_EQ(j["_format_version"], "2.0.0");
  EXPECT_EQ(j["from_acc_unit"], r.output_unit);
  Eigen::Matrix3d K_a, R_a;
  Eigen::Vector3d b_a;
  for (int i = 0; i < 3; ++i) {
    b_a(i) = j["b_a"][i];
    for (int k = 0; k < 3; ++k) {
      K_a(i, k) = j["K_a"][i][k];
      R_a(i, k) = j["R_a"][i][k];
    }
    EXPECT_NEAR(R_a.row(i).norm(), 1.0, kRoundoff);
  }
  EXPECT_TRUE(K_a.isDiagonal());
  for (const Eigen::Vector3d& v : Readings(r)) {
    const Eigen::Vector3d acc = R_a.inverse() * K_a.inverse() * (v - b_a);
    const Eigen::Vector3d f = kMs2PerG * r.K_inv * (v - b_a);
    EXPECT_LT((acc - f).norm(), kRoundoff * f.norm());
  }
}

TEST(Export, ANonlinearCalibrationIsRefused) {
  CalibrationResult r = FitExample();
  r.calibration.k2[1] = 1e-6;
  auto a = ToImuTkCalib(r, kMs2PerG);
  ASSERT_FALSE(a.ok());
  EXPECT_NE(a.status().message().find("nonlinearity"), std::string::npos);
  EXPECT_FALSE(ToImucalJson(r, kMs2PerG, "m/s^2").ok());
}

TEST(Export, CliWritesBothAndBlamesABadFlag) {
  test::TempDir dir;
  const std::string cfg = test::SourceDir() + "/configs/eight_position.yaml";
  const std::string csv = test::SourceDir() + "/datasets/abi_eight.csv";
  ASSERT_EQ(test::RunCli("calibrate " + cfg + " " + csv + " -o " + dir.File("r.yaml")).exit_code,
            0);
  test::CliRun run =
      test::RunCli("export " + dir.File("r.yaml") + " --to imu_tk -o " + dir.File("a.calib"));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(test::ReadText(dir.File("a.calib")), *ToImuTkCalib(FitExample(), kMs2PerG));
  run = test::RunCli("export " + dir.File("r.yaml") + " --to imucal -o " + dir.File("a.json"));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  run = test::RunCli("export " + dir.File("r.yaml") + " --to kalibr -o " + dir.File("b"));
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.err.find("flag '--to': expected imu_tk or imucal, found 'kalibr'"),
            std::string::npos)
      << run.err;
}

}  // namespace
}  // namespace abical
