// The reported covariance checked against simulated trials.
#include "abical/calibrate.h"

#include <gtest/gtest.h>

#include <cmath>

#include "abical/simulate.h"
#include "test_support.h"

namespace abical {
namespace {

// A moderate number of trials: the empirical sigma of N trials has a
// relative standard error of 1/sqrt(2 (N - 1)) (5% at N = 200); the check
// allows 4 standard errors per parameter (~20%), so a real mis-scaling of the
// covariance by 30% or more is caught while chance passes 18 parameters. The
// mean NEES is the sharper test (+-5.5% at N = 200, p = 12).
//
// Many samples per position: the fit weights each position by its own
// sample variance, which makes the reported covariance optimistic by a few
// percent in variance for small n (measured with 2000 trials, eight scheme:
// mean NEES +4.6% at n = 100, +1.9% at n = 400, +0.3% at n = 1000); at
// n = 400 that is well inside the NEES interval. The few-sample case has its
// own test below.
constexpr int kTrials = 200;
constexpr uint64_t kSeed = 20240611;

Config BaseConfig() {
  Config c;
  c.plan.scheme = "eight";
  c.plan.samples_per_position = 400;
  c.noise.sigma = 2e-5;
  c.model.type = "full";
  return c;
}

void ExpectAgreement(const MonteCarloSummary& s) {
  EXPECT_EQ(s.succeeded, s.trials) << (s.failures.empty() ? "" : s.failures.front());
  for (const auto& q : s.params) {
    EXPECT_NEAR(q.ratio_empirical_reported, 1.0, s.sigma_ratio_tolerance)
        << ParamName(q.id) << ": empirical " << q.empirical_sigma << " reported "
        << q.reported_sigma;
    EXPECT_TRUE(q.bias_ok) << ParamName(q.id) << ": mean error z = " << q.mean_error_z;
    // The reported sigma weights by the sample scatter s^2, the predicted by
    // the configured sigma^2: at n = 400 the plug-in bias is ~0.5% and the
    // mean over 200 trials is known to ~0.2%: allow 3%.
    EXPECT_NEAR(q.ratio_reported_predicted, 1.0, 0.03) << ParamName(q.id);
  }
  EXPECT_TRUE(s.nees_ok) << "mean NEES " << s.mean_nees << " outside [" << s.nees_low << ", "
                         << s.nees_high << "]";
  EXPECT_TRUE(s.AllOk());
}

TEST(MonteCarlo, ReportedSigmaMatchesScatterEightPositions) {
  MonteCarloOptions o;
  o.trials = kTrials;
  o.seed = kSeed;
  auto s = RunMonteCarlo(BaseConfig(), test::QuartzFlexTruth(), o);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ(s->params.size(), 12u);
  ExpectAgreement(*s);
}

TEST(MonteCarlo, ReportedSigmaMatchesScatterWithAngleNoise) {
  Config c = BaseConfig();
  // 0.5 arcsec ~ 2.4e-6 g, comparable to the mean's noise 2e-5 / sqrt(400) = 1e-6.
  c.noise.angle_sigma_arcsec = 0.5;
  MonteCarloOptions o;
  o.trials = kTrials;
  o.seed = kSeed + 1;
  auto s = RunMonteCarlo(c, test::QuartzFlexTruth(), o);
  ASSERT_TRUE(s.ok()) << s.status().message();
  ExpectAgreement(*s);
}

TEST(MonteCarlo, ReportedSigmaMatchesScatterWithTurntableErrorsOnAGrid) {
  // Tilts every 45 deg, each at four rotary angles: all three turntable
  // errors become observable.
  test::TempDir dir;
  std::string yaml = "abical_scheme: 1\nname: grid\npositions:\n";
  for (int t = 0; t < 360; t += 45)
    for (int r = 0; r < 360; r += 90)
      yaml += "  - [" + std::to_string(t) + ", " + std::to_string(r) + "]\n";
  test::WriteText(dir.File("grid.yaml"), yaml);
  Config c = BaseConfig();
  c.plan.scheme = dir.File("grid.yaml");
  c.noise.angle_sigma_arcsec = 2.0;
  c.model.turntable = {pid::kTiltZero, pid::kTiltAxisLevel, pid::kRotaryNonorth};
  Calibration truth = test::QuartzFlexTruth();
  truth.table = {30 * kArcsecToRad, -20 * kArcsecToRad, 15 * kArcsecToRad};
  MonteCarloOptions o;
  o.trials = kTrials;
  o.seed = kSeed + 2;
  auto s = RunMonteCarlo(c, truth, o);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ(s->params.size(), 15u);
  ExpectAgreement(*s);
}

TEST(MonteCarlo, SameNumbersForAnyThreadCount) {
  MonteCarloOptions o;
  o.trials = 12;
  o.seed = 7;
  o.threads = 1;
  auto one = RunMonteCarlo(BaseConfig(), test::QuartzFlexTruth(), o);
  o.threads = 3;
  auto three = RunMonteCarlo(BaseConfig(), test::QuartzFlexTruth(), o);
  ASSERT_TRUE(one.ok() && three.ok());
  EXPECT_EQ(MonteCarloToYaml(*one), MonteCarloToYaml(*three));
  EXPECT_NE(TrialSeed(7, 0), TrialSeed(7, 1));
  EXPECT_NE(TrialSeed(7, 0), TrialSeed(8, 0));
}

// The file MonteCarloToYaml writes reads back (report --montecarlo) to the
// same summary: written again, the same bytes.
TEST(MonteCarlo, FileReadsBackToTheSameSummary) {
  MonteCarloOptions o;
  o.trials = 20;
  o.seed = 2;
  auto run = RunMonteCarlo(BaseConfig(), test::QuartzFlexTruth(), o);
  ASSERT_TRUE(run.ok()) << run.status().message();
  const std::string text = MonteCarloToYaml(*run);
  auto back = ParseMonteCarloYaml(text, "mc.yaml");
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(MonteCarloToYaml(*back), text);
  EXPECT_EQ(back->AllOk(), run->AllOk());
  auto bad = ParseMonteCarloYaml("abical_result: 1\n", "r.yaml");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("r.yaml: not an abical montecarlo file"),
            std::string::npos);
  bad = ParseMonteCarloYaml(text + "extra: [\n", "broken.yaml");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("broken.yaml:"), std::string::npos);
}

TEST(MonteCarlo, CatchesAFitThatIgnoresAngleNoise) {
  // Simulated with 10 arcsec of angle-setting noise, fitted as if there were
  // none: the reported sigmas are too small and the check must say so.
  MonteCarloOptions o;
  o.trials = 60;
  o.seed = kSeed + 3;
  NoiseOptions real = BaseConfig().noise;
  real.angle_sigma_arcsec = 10.0;
  o.simulation_noise = real;
  Config c = BaseConfig();
  c.noise.misfit = "none";  // not estimated (honest_sigma_test: noise.misfit estimate)
  auto s = RunMonteCarlo(c, test::QuartzFlexTruth(), o);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_FALSE(s->nees_ok);
  EXPECT_FALSE(s->AllOk());
  EXPECT_NE(FormatMonteCarlo(*s).find("CHECK FAILED"), std::string::npos);
}

TEST(MonteCarlo, ScatterWeightsWithFewSamplesAreNotOptimistic) {
  // Weighting each position by its own sample variance s^2 of n samples:
  // E[1/s^2] = (n-1)/(n-3) / sigma^2, so raw 1/s^2 weights make the reported
  // sigma too small (measured before noise.cc inflated them by (n-1)/(n-3):
  // emp/rep 1.08 to 1.12 at n = 10). With the inflation the mean ratio is
  // 0.985 over 4000 trials (`abical montecarlo` with samples_per_position 10).
  // Over 200 trials the mean of the 12 ratios is known to ~0.03: the bounds
  // reject the uncorrected weights (> 1.04) and an over-correction (< 0.9).
  Config c = BaseConfig();
  c.plan.samples_per_position = 10;
  MonteCarloOptions o;
  o.trials = kTrials;
  o.seed = kSeed + 4;
  auto s = RunMonteCarlo(c, test::QuartzFlexTruth(), o);
  ASSERT_TRUE(s.ok()) << s.status().message();
  double mean_ratio = 0.0;
  for (const auto& q : s->params) mean_ratio += q.ratio_empirical_reported / s->params.size();
  EXPECT_LT(mean_ratio, 1.04);
  EXPECT_GT(mean_ratio, 0.90);
}

TEST(MonteCarlo, RefusesTooFewTrials) {
  MonteCarloOptions o;
  o.trials = 1;
  auto s = RunMonteCarlo(BaseConfig(), test::QuartzFlexTruth(), o);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("trials"), std::string::npos);
}

TEST(MonteCarloCli, WritesStatisticsAndRefusesBadInput) {
  test::TempDir dir;
  test::WriteText(dir.File("c.yaml"), "plan: {samples_per_position: 400}\nnoise: {sigma: 1e-5}\n");
  test::WriteText(dir.File("truth.yaml"), TruthToYaml(test::QuartzFlexTruth()));
  auto run = test::RunCli("montecarlo '" + dir.File("c.yaml") + "' '" + dir.File("truth.yaml") +
                          "' --trials 40 --seed 3 --threads 2 -o '" + dir.File("mc.yaml") + "'");
  EXPECT_EQ(run.exit_code, 0) << run.out << run.err;
  EXPECT_NE(run.out.find("mean NEES"), std::string::npos);
  EXPECT_EQ(run.err.find("trials\r"), std::string::npos);  // no progress line off a terminal
  const std::string mc = test::ReadText(dir.File("mc.yaml"));
  EXPECT_NE(mc.find("empirical_over_reported"), std::string::npos);
  EXPECT_NE(mc.find("nees:"), std::string::npos);

  test::WriteText(dir.File("bad.yaml"), "bias_q: 1\n");
  run = test::RunCli("montecarlo '" + dir.File("c.yaml") + "' '" + dir.File("bad.yaml") +
                     "' --trials 10 -o '" + dir.File("mc2.yaml") + "'");
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.err.find("bad.yaml:1"), std::string::npos) << run.err;
  EXPECT_FALSE(test::FileExists(dir.File("mc2.yaml")));
}

}  // namespace
}  // namespace abical
