// Analysis of a given design (design.h): rank, condition, predicted sigma,
// criteria, D-efficiency, the alias of unmodelled errors, and the CLI.
#include "abical/design.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "abical/model.h"
#include "abical/simulate.h"
#include "estimation/fit.h"
#include "test_support.h"

namespace abical {
namespace {

constexpr double kExact = 1e-9;  // closed forms through an SVD of O(1) entries, people's units
constexpr double kPaperDigits = 5e-3;  // the issue quotes two decimals (-3.43 ppm, 0.71")

const double kTheta = kOptimalTiltDeg * kDegToRad;

double SigmaOf(const DesignAnalysis& a, ParamId id) {
  for (const ParamSigma& s : a.sigma)
    if (s.id == id) return s.sigma;
  ADD_FAILURE() << "no sigma for " << ParamName(id);
  return 0.0;
}

const ParamSigma* SigmaEntry(const DesignAnalysis& a, ParamId id) {
  for (const ParamSigma& s : a.sigma)
    if (s.id == id) return &s;
  return nullptr;
}

const AliasColumn& AliasOf(const DesignAnalysis& a, ParamId error_id) {
  for (const AliasColumn& c : a.alias)
    if (c.error_id == error_id) return c;
  ADD_FAILURE() << "no alias column for " << ParamName(error_id);
  static AliasColumn none;
  return none;
}

double BiasIn(const DesignAnalysis& a, const AliasColumn& c, ParamId id) {
  for (size_t k = 0; k < a.free.size(); ++k)
    if (a.free[k] == id) return c.bias_people[k];
  ADD_FAILURE() << ParamName(id) << " is not free";
  return 0.0;
}

TEST(DesignAnalysis, EightSchemeIsTheCubeDesign) {
  // The cube design: sum h h^T = diag(N/3, N/3, N/3, N), so per axis
  // sigma(bias) = s / sqrt(N) and sigma(scale) = sigma(mis) / scale = s sqrt(3 / N),
  // s = sigma / sqrt(samples); M is diagonal, so the condition number is 1.
  DesignModel m;
  m.sigma = 2e-5;
  m.samples = 50;
  const auto a = AnalyzeDesign(EightPositionScheme().positions, m);
  ASSERT_TRUE(a.ok()) << a.status().message();
  EXPECT_EQ(a->rank, 12);
  EXPECT_TRUE(a->FullRank());
  EXPECT_NEAR(a->condition_number, 1.0, 1e-12);
  EXPECT_TRUE(a->unobservable.empty());
  const double s = m.sigma / std::sqrt(m.samples);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(SigmaOf(*a, pid::kBiasX + i), s / std::sqrt(8.0), kExact * s);
    EXPECT_NEAR(SigmaOf(*a, pid::kScaleX + i), s * std::sqrt(3.0 / 8.0), kExact * s);
  }
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(SigmaOf(*a, pid::kMisXY + i), s * std::sqrt(3.0 / 8.0), kExact * s);
  }
  // People's units: ug and ppm at nominal scale 1 g/g, arcsec.
  const ParamSigma* mis = SigmaEntry(*a, pid::kMisXY);
  ASSERT_NE(mis, nullptr);
  EXPECT_NEAR(mis->sigma_people, mis->sigma * kRadToArcsec, kExact);
  EXPECT_EQ(std::string(PeopleUnit(pid::kBiasX)), "ug");
  EXPECT_EQ(std::string(PeopleUnit(pid::kScaleX)), "ppm");
  EXPECT_EQ(std::string(PeopleUnit(pid::kMisXY)), "arcsec");
  EXPECT_EQ(a->d_reference, "bound N^4/27");
  EXPECT_NEAR(a->d_efficiency, 1.0, 1e-12);
  // Relative units: M_r = diag(8, 8/3, ...)/s^2 per axis: E = 8/(3 s^2), A = sum of variances.
  EXPECT_NEAR(a->e_criterion * s * s, 8.0 / 3.0, 1e-9);
  EXPECT_NEAR(a->a_criterion / (s * s), 3.0 / 8.0 + 9.0 * 3.0 / 8.0, 1e-9);
}

TEST(DesignAnalysis, DEfficiencyFollowsTheLinearBound) {
  DesignModel m;
  for (double t : {20.0, 35.0, 50.0}) {
    const auto pos = EightPositionScheme(t).positions;
    const auto a = AnalyzeDesign(pos, m);
    ASSERT_TRUE(a.ok());
    EXPECT_NEAR(a->d_efficiency, LinearDEfficiency(pos), 1e-10) << t;
  }
  const auto twelve = AnalyzeDesign(TwelvePositionScheme().positions, m);
  ASSERT_TRUE(twelve.ok());
  EXPECT_NEAR(twelve->d_efficiency, 1.0, 1e-12);
}

TEST(DesignAnalysis, TiltZeroAliasesIntoTheScalesWithoutResidual) {
  // docs/model.md: tilt_zero d adds d to theta, so at (theta1, psi) and
  // (theta1 + 180, psi) the horizontal components of f scale by (1 - tan(theta1) d)
  // and the vertical one by (1 + cot(theta1) d): exactly a scale error.
  const auto a = AnalyzeDesign(EightPositionScheme().positions, DesignModel{});
  ASSERT_TRUE(a.ok());
  const AliasColumn& c = AliasOf(*a, pid::kTiltZero);
  const double per_arcsec_ppm = kArcsecToRad * 1e6;
  EXPECT_NEAR(BiasIn(*a, c, pid::kScaleX), -std::tan(kTheta) * per_arcsec_ppm, kExact);
  EXPECT_NEAR(BiasIn(*a, c, pid::kScaleY), -std::tan(kTheta) * per_arcsec_ppm, kExact);
  EXPECT_NEAR(BiasIn(*a, c, pid::kScaleZ), per_arcsec_ppm / std::tan(kTheta), kExact);
  EXPECT_NEAR(BiasIn(*a, c, pid::kScaleX), -3.43, kPaperDigits);
  EXPECT_NEAR(BiasIn(*a, c, pid::kScaleY), -3.43, kPaperDigits);
  EXPECT_NEAR(BiasIn(*a, c, pid::kScaleZ), +6.86, kPaperDigits);
  for (ParamId id : {pid::kBiasX, pid::kBiasY, pid::kBiasZ, pid::kMisXY, pid::kMisYX, pid::kMisZX})
    EXPECT_NEAR(BiasIn(*a, c, id), 0.0, kExact) << ParamName(id);
  EXPECT_LT(c.residual_rms_people, kExact);
  EXPECT_LT(c.residual_chi, kExact);
}

TEST(DesignAnalysis, RotaryNonorthAliasesIntoTheXYMisalignments) {
  // Ry(e)^T after the tilt gives f_x += e tan(theta1) f_y and
  // f_y -= e tan(theta1) f_x on both tilts: mis_xy = +e tan(theta1),
  // mis_yx = -e tan(theta1) under docs/model.md's u_x, u_y.
  const auto a = AnalyzeDesign(EightPositionScheme().positions, DesignModel{});
  ASSERT_TRUE(a.ok());
  const AliasColumn& c = AliasOf(*a, pid::kRotaryNonorth);
  EXPECT_NEAR(BiasIn(*a, c, pid::kMisXY), std::tan(kTheta), kExact);
  EXPECT_NEAR(BiasIn(*a, c, pid::kMisYX), -std::tan(kTheta), kExact);
  EXPECT_NEAR(BiasIn(*a, c, pid::kMisXY), 0.71, kPaperDigits);
  EXPECT_NEAR(BiasIn(*a, c, pid::kMisYX), -0.71, kPaperDigits);
  EXPECT_NEAR(BiasIn(*a, c, pid::kScaleX), 0.0, kExact);
  EXPECT_LT(c.residual_rms_people, kExact);
}

TEST(DesignAnalysis, ObservableErrorsLeaveAResidual) {
  // tilt_axis_level is observable with the eight scheme: left out, it shows.
  const auto a = AnalyzeDesign(EightPositionScheme().positions, DesignModel{});
  ASSERT_TRUE(a.ok());
  EXPECT_GT(AliasOf(*a, pid::kTiltAxisLevel).residual_chi, 1.0);
  // k2_z: the eight scheme puts z at only two levels (+-sin theta1), so
  // k2_z s^2 is a pure bias: 1/3 ug per ug/g^2, no residual.
  const AliasColumn& k2z = AliasOf(*a, pid::kK2Z);
  EXPECT_NEAR(BiasIn(*a, k2z, pid::kBiasZ), std::pow(std::sin(kTheta), 2), kExact);
  EXPECT_LT(k2z.residual_rms_people, kExact);
  EXPECT_GT(AliasOf(*a, pid::kK2X).residual_rms_people, 0.1);
}

TEST(DesignAnalysis, AliasMatchesARefitOfSimulatedData) {
  // Nearly noiseless data with 1" of tilt_zero and 1" of rotary_nonorth,
  // fitted without them: the estimates move by the sum of the two alias
  // columns (to first order; both leave no residual, so the fit's weights
  // do not matter).
  Calibration truth;
  truth.table[0] = 1.0 * kArcsecToRad;
  truth.table[2] = 1.0 * kArcsecToRad;
  SimulationOptions so;
  so.sigma = 1e-9;  // the fit needs a scatter; tiny against the 1" effects (~5 ug)
  so.samples_per_position = 16;
  const Scheme eight = EightPositionScheme();
  FullFitOptions fo;
  auto fit = FitFull(SimulateDataset(truth, eight, so), fo);
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  const auto a = AnalyzeDesign(eight.positions, DesignModel{});
  ASSERT_TRUE(a.ok());
  const AliasColumn& tz = AliasOf(*a, pid::kTiltZero);
  const AliasColumn& rn = AliasOf(*a, pid::kRotaryNonorth);
  // People's units: the 1e-9 g noise gives ~2e-4 ug (ppm, arcsec); O(e^2) terms ~1e-5.
  constexpr double kFirstOrder = 2e-3;
  for (size_t k = 0; k < a->free.size(); ++k) {
    const ParamId id = a->free[k];
    const double moved = (fit->calibration.Get(id) - Calibration{}.Get(id)) * PeopleFactor(id, 1.0);
    EXPECT_NEAR(moved, tz.bias_people[k] + rn.bias_people[k], kFirstOrder) << ParamName(id);
  }
}

TEST(DesignAnalysis, UnobservableDirectionsAreNamed) {
  DesignModel m;
  m.turntable = {pid::kTiltZero, pid::kTiltAxisLevel, pid::kRotaryNonorth};
  const auto a = AnalyzeDesign(EightPositionScheme().positions, m);
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(a->rank, 13);
  EXPECT_FALSE(a->FullRank());
  EXPECT_TRUE(std::isinf(a->condition_number));
  ASSERT_EQ(a->unobservable.size(), 2u);
  const std::string both = a->unobservable[0] + " | " + a->unobservable[1];
  EXPECT_NE(both.find("tilt_zero"), std::string::npos) << both;
  EXPECT_NE(both.find("rotary_nonorth"), std::string::npos) << both;
  EXPECT_NE(both.find("scale_z"), std::string::npos) << both;
  EXPECT_NE(both.find("mis_xy"), std::string::npos) << both;
  EXPECT_FALSE(SigmaEntry(*a, pid::kTiltZero)->estimable);
  EXPECT_FALSE(SigmaEntry(*a, pid::kScaleX)->estimable);
  // tilt_axis_level is separable and keeps a finite sigma.
  EXPECT_TRUE(SigmaEntry(*a, pid::kTiltAxisLevel)->estimable);
  EXPECT_TRUE(std::isfinite(SigmaOf(*a, pid::kTiltAxisLevel)));
  EXPECT_EQ(a->d_efficiency, 0.0);
  EXPECT_TRUE(a->alias.empty());
}

TEST(DesignAnalysis, PredictedSigmaMatchesMonteCarloFits) {
  // The eight scheme with tilt_axis_level estimated (13 parameters):
  // the scatter of fitted values over trials against the predicted sigma.
  DesignModel m;
  m.turntable = {pid::kTiltAxisLevel};
  m.sigma = 1e-5;
  m.samples = 20;
  const Scheme eight = EightPositionScheme();
  const auto a = AnalyzeDesign(eight.positions, m);
  ASSERT_TRUE(a.ok());
  // Near the linearisation point (nominal scale 1): the predicted sigma of
  // the linearised model then holds to O(1e-4), far inside the test's 4 sigma.
  Calibration truth;
  truth.bias = {2e-3, -1e-3, 3e-3};
  truth.scale = {1.0002, 0.9997, 1.0001};
  truth.mis = {20e-6, -15e-6, 30e-6, 10e-6, -25e-6, 5e-6};
  truth.table[1] = 8e-6;
  FullFitOptions fo;
  fo.turntable = m.turntable;
  constexpr int kTrials = 150;
  std::vector<double> sum(a->free.size(), 0.0), sum2(a->free.size(), 0.0);
  for (int t = 0; t < kTrials; ++t) {
    SimulationOptions so;
    so.sigma = m.sigma;
    so.samples_per_position = m.samples;
    so.seed = 1000 + t;
    auto fit = FitFull(SimulateDataset(truth, eight, so), fo);
    ASSERT_TRUE(fit.ok()) << fit.status().message();
    for (size_t k = 0; k < a->free.size(); ++k) {
      const double d = fit->calibration.Get(a->free[k]) - truth.Get(a->free[k]);
      sum[k] += d;
      sum2[k] += d * d;
    }
  }
  for (size_t k = 0; k < a->free.size(); ++k) {
    const ParamId id = a->free[k];
    const double predicted = a->sigma[k].sigma;
    const double mean = sum[k] / kTrials;
    const double sd = std::sqrt(sum2[k] / kTrials - mean * mean);
    // Sample sd of kTrials normal draws: relative standard error 1/sqrt(2 (T - 1)).
    EXPECT_NEAR(sd / predicted, 1.0, 4.0 / std::sqrt(2.0 * (kTrials - 1))) << ParamName(id);
    EXPECT_NEAR(mean, 0.0, 4.0 * predicted / std::sqrt(kTrials)) << ParamName(id);
  }
}

TEST(DesignAnalysis, AngleNoiseRaisesSigmaAndLowersEfficiency) {
  DesignModel quiet, noisy;
  noisy.angle_sigma_arcsec = 2.0;
  const auto pos = EightPositionScheme().positions;
  const auto a = AnalyzeDesign(pos, quiet), b = AnalyzeDesign(pos, noisy);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_GT(SigmaOf(*b, pid::kMisXY), SigmaOf(*a, pid::kMisXY));
  EXPECT_LT(b->d_efficiency, 1.0);  // the bound assumes white noise: an upper bound
}

TEST(DesignAnalysis, BadModelsAreRefused) {
  DesignModel m;
  m.sigma = 0.0;
  auto a = AnalyzeDesign(EightPositionScheme().positions, m);
  ASSERT_FALSE(a.ok());
  EXPECT_NE(a.status().message().find("sigma"), std::string::npos);
  EXPECT_FALSE(AnalyzeDesign({}, DesignModel{}).ok());
}

TEST(DesignAnalysisCli, TextKeepsTheLegacyLinesAndAddsTheAnalysis) {
  const auto r = test::RunCli("design --scheme eight");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("D-efficiency = 1.000000"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("rank 12 of 12"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("tilt_zero"), std::string::npos) << r.out;
  const auto sweep = test::RunCli("design --sweep-tilt 30:40:5");
  ASSERT_EQ(sweep.exit_code, 0) << sweep.err;
  EXPECT_NE(sweep.out.find("continuous maximum"), std::string::npos);
}

TEST(DesignAnalysisCli, YamlIsASchemeWithTheDesignKeys) {
  test::TempDir dir;
  const auto r = test::RunCli("design --scheme twelve --turntable tilt_zero --format yaml -o '" +
                              dir.File("a.yaml") + "' --starts 2 --grid-step 30");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* key : {"rank: 13", "d_efficiency:", "condition_number:", "predicted_sigma:",
                          "alias:", "d_efficiency_reference: \"optimiser\""}) {
    EXPECT_NE(r.out.find(key), std::string::npos) << key << "\n" << r.out;
  }
  EXPECT_EQ(test::ReadText(dir.File("a.yaml")), r.out);
  const auto loaded = LoadSchemeFile(dir.File("a.yaml"));
  ASSERT_TRUE(loaded.ok()) << loaded.status().message();
  EXPECT_EQ(loaded->positions.size(), 12u);
}

TEST(DesignAnalysisCli, BadFlagsExitWith2) {
  auto r = test::RunCli("design --scheme eight --turntable tilt_zro");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("tilt_zro"), std::string::npos) << r.err;
  r = test::RunCli("design --scheme eight --sigma 0");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("sigma"), std::string::npos) << r.err;
  r = test::RunCli("design --scheme eight --format xml");
  EXPECT_EQ(r.exit_code, 2);
  r = test::RunCli("design --scheme eight --positions 8");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--optimize"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace abical
