// The edges of issue 14 where sigma or the fit statistics were wrong without
// a word: few residual dof, chi2 far below its dof, one averaged row per
// position, few samples per position, and the linear model with angle noise.
#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include <gtest/gtest.h>
#include <Eigen/Dense>

#include "abical/calibrate.h"
#include "abical/config.h"
#include "abical/simulate.h"
#include "noise/observation_noise.h"
#include "test_schemes.h"
#include "test_support.h"

namespace abical {
namespace {

// Each body axis up and down in turn (imucal's six holds, README of
// ../shared/peers/imucal).
Scheme SixFaces() {
  Scheme s;
  s.name = "six";
  s.positions = {{0, 90}, {0, 270}, {0, 0}, {0, 180}, {270, 0}, {90, 0}};
  return s;
}

// A tetrahedron of gravity directions (every other corner of the cube):
// 12 readings for the 12 parameters.
Scheme Tetrahedron() {
  Scheme s;
  const double t = kOptimalTiltDeg;
  s.positions = {{t, 0}, {t, 180}, {t + 180, 90}, {t + 180, 270}};
  return s;
}

using test::RandomScheme;

SimulationOptions Sim(int samples, uint64_t seed, double angle_arcsec = 0.0) {
  SimulationOptions so;
  so.samples_per_position = samples;
  so.sigma = 2e-5;
  so.seed = seed;
  so.angle_sigma_arcsec = angle_arcsec;
  return so;
}

// The one warning that contains `what`, or "".
std::string WarningWith(const CalibrationResult& r, const std::string& what) {
  for (const auto& w : r.warnings)
    if (w.find(what) != std::string::npos) return w;
  return "";
}

double Nees(const CalibrationResult& r, const Calibration& truth) {
  const int p = static_cast<int>(r.estimated.size());
  Eigen::VectorXd e(p);
  for (int i = 0; i < p; ++i) e[i] = r.calibration.Get(r.estimated[i]) - truth.Get(r.estimated[i]);
  return e.dot(r.cov_estimated.ldlt().solve(e));
}

TEST(FewDof, WarnsAtThreeDofAndWhenAddedParametersTakeMostOfThem) {
  const Calibration truth = test::QuartzFlexTruth();
  const Dataset six = SimulateDataset(truth, SixFaces(), Sim(100, 1));
  Config c;
  auto plain = FitWithConfig(six, c);  // 18 readings, 12 parameters: 6 dof
  ASSERT_TRUE(plain.ok()) << plain.status().message();
  EXPECT_EQ(plain->fit.dof, 6);
  EXPECT_EQ(WarningWith(*plain, "degree"), "");
  c.model.nonlinearity = true;  // 15 parameters: 3 dof
  auto k2 = FitWithConfig(six, c);
  ASSERT_TRUE(k2.ok()) << k2.status().message();
  EXPECT_EQ(k2->fit.dof, 3);
  EXPECT_NE(WarningWith(*k2, "only 3 residual degree(s) of freedom (6 positions, 15 parameters)"),
            "")
      << ::testing::PrintToString(k2->warnings);
  c.model.turntable = {pid::kTiltAxisLevel};  // 16 parameters: 4 of the 6 dof
  auto more = FitWithConfig(six, c);
  ASSERT_TRUE(more.ok()) << more.status().message();
  EXPECT_EQ(more->fit.dof, 2);
  EXPECT_NE(WarningWith(*more, "take 4 of the 6 residual degrees of freedom"), "")
      << ::testing::PrintToString(more->warnings);
  // The eight scheme's 12 dof: nothing to say.
  auto eight = FitWithConfig(SimulateDataset(truth, EightPositionScheme(), Sim(100, 1)), Config());
  ASSERT_TRUE(eight.ok());
  EXPECT_EQ(WarningWith(*eight, "degree"), "");
}

TEST(FewDof, RefusesZeroDofWithTheCount) {
  const Dataset data = SimulateDataset(test::QuartzFlexTruth(), Tetrahedron(), Sim(100, 2));
  for (const char* model : {"full", "linear"}) {
    Config c;
    c.model.type = model;
    auto r = FitWithConfig(data, c);
    ASSERT_FALSE(r.ok()) << model;
    EXPECT_EQ(r.status().code(), StatusCode::kInvalidInput);
    EXPECT_NE(r.status().message().find("4 positions give 12 readings for 12 parameters: 0 "
                                        "residual degrees of freedom"),
              std::string::npos)
        << r.status().message();
  }
}

TEST(FewDof, CliWarnsOnStderrAndRefusesZeroDofWithoutOutput) {
  test::TempDir dir;
  test::WriteText(dir.File("six.csv"),
                  SimulateCsv(test::QuartzFlexTruth(), SixFaces(), Sim(100, 3)));
  test::WriteText(dir.File("c.yaml"), "");
  auto run = test::RunCli("calibrate " + dir.File("c.yaml") + " " + dir.File("six.csv") +
                          " --nonlinearity -o " + dir.File("r.yaml"));
  EXPECT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.err.find("warning: only 3 residual degree(s) of freedom"), std::string::npos)
      << run.err;
  test::WriteText(dir.File("four.csv"),
                  SimulateCsv(test::QuartzFlexTruth(), Tetrahedron(), Sim(100, 3)));
  run = test::RunCli("calibrate " + dir.File("c.yaml") + " " + dir.File("four.csv") + " -o " +
                     dir.File("r0.yaml"));
  EXPECT_EQ(run.exit_code, 2) << run.err;
  EXPECT_NE(run.err.find("0 residual degrees of freedom"), std::string::npos) << run.err;
  EXPECT_FALSE(test::FileExists(dir.File("r0.yaml")));
}

// Angle noise overstated (simulated without, fitted with 5 arcsec): chi2 far
// below its dof must be said. With the true angle noise it must not.
TEST(Chi2Tails, WarnsWhenChi2IsFarBelowItsDof) {
  const Calibration truth = test::QuartzFlexTruth();
  const Scheme scheme = RandomScheme(32, 5);
  Config c;
  c.noise.angle_sigma_arcsec = 5.0;
  auto over = FitWithConfig(SimulateDataset(truth, scheme, Sim(100, 4)), c);
  ASSERT_TRUE(over.ok()) << over.status().message();
  EXPECT_LT(1.0 - over->fit.p_value, 1e-3) << "chi2 " << over->fit.chi2;
  EXPECT_NE(WarningWith(*over, "is far below its dof (lower-tail p = "), "")
      << ::testing::PrintToString(over->warnings);
  auto right = FitWithConfig(SimulateDataset(truth, scheme, Sim(100, 4, 5.0)), c);
  ASSERT_TRUE(right.ok());
  EXPECT_GT(1.0 - right->fit.p_value, 1e-3) << "chi2 " << right->fit.chi2;
  EXPECT_EQ(WarningWith(*right, "far below"), "");
  EXPECT_EQ(WarningWith(*right, "exceed"), "");
}

// One averaged row per position: the warning's coverage of +-1.96 sigma and
// RMS of z against the Monte Carlo of the same fit (eight scheme: 4 dof per
// axis, t-distributed errors).
TEST(ResidualSigma, StatesTheStudentTCoverageTheMonteCarloShows) {
  constexpr int kSeeds = 400;
  const Calibration truth = test::QuartzFlexTruth();
  int inside = 0, count = 0;
  double sum_z2 = 0.0;
  std::string warning;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    auto r =
        FitWithConfig(SimulateDataset(truth, EightPositionScheme(), Sim(1, 100 + seed)), Config());
    ASSERT_TRUE(r.ok()) << r.status().message();
    ASSERT_EQ(r->fit.sigma_source, "residuals");
    if (warning.empty()) warning = WarningWith(*r, "chi2 = dof by construction");
    for (ParamId id : r->estimated) {
      const double z = (r->calibration.Get(id) - truth.Get(id)) / r->Sigma(id);
      inside += std::abs(z) <= 1.96;
      sum_z2 += z * z;
      ++count;
    }
  }
  ASSERT_NE(warning, "");
  EXPECT_NE(warning.find("Student's t with 4 dof per axis"), std::string::npos) << warning;
  const size_t at = warning.find("+-1.96 sigma covers ");
  ASSERT_NE(at, std::string::npos) << warning;
  const double stated = std::stod(warning.substr(at + 20)) / 100.0;
  EXPECT_NEAR(stated, 0.878, 0.001);  // P(|t_4| <= 1.96)
  EXPECT_NE(warning.find("95% needs +-2.78 sigma"), std::string::npos) << warning;
  // The sigma of an axis share one residual variance: effectively 3 draws
  // per seed. 4 standard errors of a proportion over them.
  const double n_eff = 3.0 * kSeeds;
  const double coverage = static_cast<double>(inside) / count;
  EXPECT_NEAR(coverage, stated, 4.0 * std::sqrt(stated * (1 - stated) / n_eff));
  EXPECT_LT(coverage, 0.95 - 4.0 * std::sqrt(0.95 * 0.05 / n_eff));  // not the normal's
  const size_t rms_at = warning.find("RMS of (estimate - truth)/sigma is ");
  ASSERT_NE(rms_at, std::string::npos) << warning;
  const double rms_stated = std::stod(warning.substr(rms_at + 35));
  EXPECT_NEAR(rms_stated, std::sqrt(2.0), 0.01);
  // The RMS of a t_4 has a heavy tail: a loose check (the sample variance
  // of t_4 has no finite variance itself).
  EXPECT_NEAR(std::sqrt(sum_z2 / count), rms_stated, 0.25);
}

TEST(ResidualSigma, SaysTheSigmaAreNoStandardDeviationsBelowTwoDof) {
  // Six faces, one row each: 2 dof per axis.
  auto r = FitWithConfig(SimulateDataset(test::QuartzFlexTruth(), SixFaces(), Sim(1, 9)), Config());
  ASSERT_TRUE(r.ok()) << r.status().message();
  const std::string w = WarningWith(*r, "chi2 = dof by construction");
  EXPECT_NE(w.find("with 2 dof per axis"), std::string::npos) << w;
  EXPECT_NE(w.find("no standard deviations; 95% needs +-4.3 sigma"), std::string::npos) << w;
}

// Few samples per position (32 random positions): the pooled scatter with
// its dof weights them, and the NEES over repeats is that of 12 parameters.
void ExpectNeesOfTwelve(int samples) {
  constexpr int kSeeds = 200;
  const Calibration truth = test::QuartzFlexTruth();
  const Scheme scheme = RandomScheme(32, 5);
  double sum = 0.0, sum2 = 0.0;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    auto r = FitWithConfig(SimulateDataset(truth, scheme, Sim(samples, 7000 + seed)), Config());
    ASSERT_TRUE(r.ok()) << r.status().message();
    const double nees = Nees(*r, truth);
    sum += nees;
    sum2 += nees * nees;
    if (seed == 1) {
      EXPECT_NE(WarningWith(*r, "32 of 32 positions have fewer than 30 samples (fewest " +
                                    std::to_string(samples) + ")"),
                "")
          << ::testing::PrintToString(r->warnings);
    }
  }
  const double mean = sum / kSeeds, sd = std::sqrt(sum2 / kSeeds - mean * mean);
  std::printf("%d samples per position: mean NEES %.2f for 12 (sd %.2f, %d repeats)\n", samples,
              mean, sd, kSeeds);
  EXPECT_NEAR(mean, 12.0, 4.0 * sd / std::sqrt(kSeeds)) << samples << " samples per position";
}

TEST(SmallSamples, TwoSamplesPerPositionGiveTheNeesOfTwelve) { ExpectNeesOfTwelve(2); }
TEST(SmallSamples, ThreeSamplesPerPositionGiveTheNeesOfTwelve) { ExpectNeesOfTwelve(3); }
TEST(SmallSamples, TenSamplesPerPositionGiveTheNeesOfTwelve) { ExpectNeesOfTwelve(10); }

TEST(SmallSamples, ThirtySamplesUseTheirOwnScatterWithoutAWarning) {
  const SimulationOptions so = Sim(kMinSamplesForOwnScatter, 1);
  auto r =
      FitWithConfig(SimulateDataset(test::QuartzFlexTruth(), RandomScheme(32, 5), so), Config());
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(WarningWith(*r, "fewer than"), "");
}

TEST(LinearWithAngleNoise, WarnsAndRecommendsTheFullModel) {
  const Dataset data =
      SimulateDataset(test::QuartzFlexTruth(), EightPositionScheme(), Sim(100, 8, 5.0));
  Config c;
  c.noise.angle_sigma_arcsec = 5.0;
  c.model.type = "linear";
  auto linear = FitWithConfig(data, c);
  ASSERT_TRUE(linear.ok());
  EXPECT_NE(WarningWith(*linear, "Cramer-Rao bound"), "");
  EXPECT_NE(WarningWith(*linear, "use model.type full"), "");
  c.model.type = "full";
  auto full = FitWithConfig(data, c);
  ASSERT_TRUE(full.ok());
  EXPECT_EQ(WarningWith(*full, "Cramer-Rao"), "");
  c.model.type = "linear";
  c.noise.angle_sigma_arcsec = 0.0;
  auto plain = FitWithConfig(data, c);
  ASSERT_TRUE(plain.ok());
  EXPECT_EQ(WarningWith(*plain, "Cramer-Rao"), "");
}

}  // namespace
}  // namespace abical
