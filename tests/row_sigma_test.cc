// Averaged rows that carry their own sigma (columns sx, sy, sz, and n): read
// as declared (ingest.row_sigma mean | sample), for the known-angle and the
// gravity-norm fits, with sigma checked against a Monte Carlo spread.
#include <cmath>
#include <cstdio>
#include <random>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <Eigen/Dense>

#include "abical/calibrate.h"
#include "abical/config.h"
#include "abical/ingest.h"
#include "abical/model.h"
#include "abical/simulate.h"
#include "estimation/fit.h"
#include "estimation/gravity_fit.h"
#include "test_schemes.h"
#include "test_support.h"

namespace abical {
namespace {

using test::Grid45;

// Position k's sigma of the mean, per axis: a factor of 4 between the
// quietest and the noisiest, so that equal weights would be wrong.
Eigen::Vector3d SigmaOf(size_t k) {
  const double base = 2e-5 * (1.0 + static_cast<double>(k % 4));
  return Eigen::Vector3d(base, 1.3 * base, 0.7 * base);
}

// One averaged row per position, its mean drawn with SigmaOf(k); the sx, sy,
// sz columns give `reported` x that sigma (1: the truth).
std::string AveragedCsv(const Calibration& truth, const Scheme& scheme, uint64_t seed,
                        double reported = 1.0, bool tumble = false) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::ostringstream o;
  o.precision(17);
  o << (tumble ? "position,vx,vy,vz,sx,sy,sz\n"
               : "position,tilt_deg,rotary_deg,vx,vy,vz,sx,sy,sz\n");
  for (size_t k = 0; k < scheme.positions.size(); ++k) {
    const Position& p = scheme.positions[k];
    const Eigen::Vector3d s = SigmaOf(k);
    const Eigen::Vector3d x = PredictOutput(truth, p.tilt_deg, p.rotary_deg) +
                              Eigen::Vector3d(g(rng), g(rng), g(rng)).cwiseProduct(s);
    o << "p" << k;
    if (!tumble) o << "," << p.tilt_deg << "," << p.rotary_deg;
    o << "," << x[0] << "," << x[1] << "," << x[2] << "," << reported * s[0] << ","
      << reported * s[1] << "," << reported * s[2] << "\n";
  }
  return o.str();
}

Dataset Averaged(const std::string& csv, const std::string& kind) {
  auto d = ParseDatasetCsv(csv, "avg.csv");
  EXPECT_TRUE(d.ok()) << d.status().message();
  Status s = ApplyRowSigma(kind, &*d);
  EXPECT_TRUE(s.ok()) << s.message();
  return *d;
}

TEST(RowSigma, GivenSigmaOfTheMeanMatchesTheSpread) {
  const Calibration truth = test::QuartzFlexTruth();
  const Scheme grid = Grid45();
  constexpr int kTrials = 300;
  Eigen::VectorXd ss, sigma_sum;
  double chi2_sum = 0.0, nees_sum = 0.0;
  for (int t = 0; t < kTrials; ++t) {
    const Dataset d = Averaged(AveragedCsv(truth, grid, 500 + t), "mean");
    auto r = FitFull(d, FullFitOptions());
    ASSERT_TRUE(r.ok()) << r.status().message();
    ASSERT_EQ(r->fit.sigma_source, "given");
    const int p = static_cast<int>(r->estimated.size());
    if (t == 0) ss = sigma_sum = Eigen::VectorXd::Zero(p);
    Eigen::VectorXd e(p);
    for (int i = 0; i < p; ++i) {
      e[i] = r->calibration.Get(r->estimated[i]) - truth.Get(r->estimated[i]);
      ss[i] += e[i] * e[i];
      sigma_sum[i] += std::sqrt(r->cov_estimated(i, i));
    }
    nees_sum += e.dot(r->cov_estimated.ldlt().solve(e));
    chi2_sum += r->fit.chi2 / r->fit.dof;
  }
  const int p = static_cast<int>(ss.size());
  // RMS error over mean sigma: relative sd 1/sqrt(600) = 4.1%; 0.15 is 3.7 sd.
  for (int i = 0; i < p; ++i) {
    EXPECT_NEAR(std::sqrt(ss[i] / kTrials) / (sigma_sum[i] / kTrials), 1.0, 0.15)
        << "parameter " << i;
  }
  EXPECT_NEAR(nees_sum / kTrials, p, 4.0 * std::sqrt(2.0 * p / kTrials));
  // chi2 / dof of 96 - 12 = 84 dof: mean over 300 has sd sqrt(2 / 84 / 300).
  EXPECT_NEAR(chi2_sum / kTrials, 1.0, 4.0 * std::sqrt(2.0 / 84.0 / kTrials));
}

TEST(RowSigma, GivenSigmaIsAWeightNotAnEstimate) {
  // Reported sigma twice the truth: the estimates stay the same (weights
  // are relative), sigma doubles, chi2 drops four-fold and the low tail is
  // flagged.
  const Calibration truth = test::QuartzFlexTruth();
  const Scheme grid = Grid45();
  auto a = FitFull(Averaged(AveragedCsv(truth, grid, 77, 1.0), "mean"), FullFitOptions());
  auto b = FitFull(Averaged(AveragedCsv(truth, grid, 77, 2.0), "mean"), FullFitOptions());
  ASSERT_TRUE(a.ok() && b.ok());
  for (size_t i = 0; i < a->estimated.size(); ++i) {
    const ParamId id = a->estimated[i];
    EXPECT_NEAR(a->calibration.Get(id), b->calibration.Get(id),
                1e-6 * std::sqrt(a->cov_estimated(i, i)));
    EXPECT_NEAR(std::sqrt(b->cov_estimated(i, i) / a->cov_estimated(i, i)), 2.0, 1e-6);
  }
  EXPECT_NEAR(b->fit.chi2, a->fit.chi2 / 4.0, 1e-6 * a->fit.chi2);
}

TEST(RowSigma, SampleSigmaWithCountWeighsAsTheScatterOfNSamples) {
  // sx of one sample with n = 100 samples: the row weighs as a position of
  // 100 samples with that scatter would (s^2 / n, inflated (n-1)/(n-3) for an
  // estimated scatter, noise.h): the same estimates as the sigma of the mean
  // s / sqrt(n), sigma larger by sqrt(99 / 97).
  const Calibration truth = test::QuartzFlexTruth();
  const Scheme grid = Grid45();
  const std::string mean_csv = AveragedCsv(truth, grid, 91, 1.0);
  // The same rows with sx x 10 (one sample's sigma) and n = 100.
  std::string sample_csv = AveragedCsv(truth, grid, 91, 10.0);
  {
    std::istringstream in(sample_csv);
    std::ostringstream out;
    std::string line;
    bool header = true;
    while (std::getline(in, line)) {
      out << line << (header ? ",n\n" : ",100\n");
      header = false;
    }
    sample_csv = out.str();
  }
  auto a = FitFull(Averaged(mean_csv, "mean"), FullFitOptions());
  auto b = FitFull(Averaged(sample_csv, "sample"), FullFitOptions());
  ASSERT_TRUE(a.ok()) << a.status().message();
  ASSERT_TRUE(b.ok()) << b.status().message();
  EXPECT_EQ(b->fit.sigma_source, "scatter");
  EXPECT_EQ(b->fit.samples, 100 * static_cast<long>(grid.positions.size()));
  for (size_t i = 0; i < a->estimated.size(); ++i) {
    const ParamId id = a->estimated[i];
    EXPECT_NEAR(a->calibration.Get(id), b->calibration.Get(id),
                1e-6 * std::sqrt(a->cov_estimated(i, i)));
    EXPECT_NEAR(std::sqrt(b->cov_estimated(i, i) / a->cov_estimated(i, i)), std::sqrt(99.0 / 97.0),
                1e-6);
  }
}

TEST(RowSigma, GravityNormFitOfAPreSegmentedLogUsesTheGivenSigma) {
  test::TempDir dir;
  // The truth in the instrument's own frame (the gauge holds three
  // misalignments at 0), tumbled through 32 random orientations.
  Calibration truth = test::QuartzFlexTruth();
  for (ParamId id : GravityNormHeld()) truth.Set(id, 0.0);
  test::WriteText(dir.File("seg.csv"),
                  AveragedCsv(truth, test::RandomScheme(32, 11), 5, 1.0, /*tumble=*/true));
  Config c;
  c.ingest.orientation = "unknown";
  c.ingest.row_sigma = "mean";
  auto obs = LoadObservations(dir.File("seg.csv"), c.ingest);
  ASSERT_TRUE(obs.ok()) << obs.status().message();
  EXPECT_EQ(obs->kind, InputKind::kTumbleLog);
  auto r = Calibrate(*obs, c);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->fit.sigma_source, "given");
  // |f| residuals of a correct noise model: chi2 within 4 sd of its dof.
  EXPECT_NEAR(r->fit.chi2, r->fit.dof, 4.0 * std::sqrt(2.0 * r->fit.dof));
  for (size_t i = 0; i < r->estimated.size(); ++i) {
    const ParamId id = r->estimated[i];
    EXPECT_LT(std::abs(r->calibration.Get(id) - truth.Get(id)),
              4.0 * std::sqrt(r->cov_estimated(i, i)))
        << ParamName(id);
  }
}

// Each refusal names the file (and line) and what to change.
void ExpectRefused(const std::string& csv, const std::string& kind, const std::string& needle) {
  auto d = ParseDatasetCsv(csv, "avg.csv");
  Status s = d.ok() ? ApplyRowSigma(kind, &*d) : d.status();
  ASSERT_FALSE(s.ok()) << csv;
  EXPECT_NE(s.message().find("avg.csv:"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find(needle), std::string::npos) << s.message();
}

TEST(RowSigma, RefusalsSayWhatIsWrong) {
  const std::string head = "position,tilt_deg,rotary_deg,vx,vy,vz";
  const std::string row = "a,0,0,0.001,0.002,1.25";
  ExpectRefused(head + ",sx,sy,sz\n" + row + ",1e-5,1e-5,1e-5\n", "", "ingest.row_sigma");
  ExpectRefused(head + ",sx,sy,sz\n" + row + ",1e-5,1e-5,1e-5\n", "sample", "column n");
  ExpectRefused(head + ",sx,sy,sz\n" + row + ",1e-5,0,1e-5\n", "mean", "must be > 0");
  ExpectRefused(head + ",sx,sy,sz\n" + row + ",1e-5,-1,1e-5\n", "mean", "avg.csv:2");
  ExpectRefused(head + ",sx,sy\n" + row + ",1e-5,1e-5\n", "mean", "not all three");
  ExpectRefused(head + ",n\n" + row + ",10\n", "mean", "without sx, sy, sz");
  ExpectRefused(head + ",sx,sy,sz,n\n" + row + ",1e-5,1e-5,1e-5,2.5\n", "sample", "whole number");
  ExpectRefused(head + ",sx,sy,sz,n\n" + row + ",1e-5,1e-5,1e-5,1\n", "sample", "n >= 2");
  ExpectRefused(head + ",sx,sy,sz\n" + row + ",1e-5,1e-5,1e-5\n" + row + ",1e-5,1e-5,1e-5\n",
                "mean", "avg.csv:3");
  ExpectRefused(head + "\n" + row + "\n", "mean", "no sx, sy, sz");
  // Read but never declared: the fit refuses rather than guess.
  auto d = ParseDatasetCsv(AveragedCsv(test::QuartzFlexTruth(), Grid45(), 1), "avg.csv");
  ASSERT_TRUE(d.ok());
  auto r = FitFull(*d, FullFitOptions());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("not declared"), std::string::npos);
}

TEST(RowSigma, CommandLineFlagAndConfigKey) {
  test::TempDir dir;
  const Calibration truth = test::QuartzFlexTruth();
  test::WriteText(dir.File("avg.csv"), AveragedCsv(truth, Grid45(), 3));
  test::WriteText(dir.File("c.yaml"), "ingest: {row_sigma: mean}\n");
  test::WriteText(dir.File("empty.yaml"), "{}\n");
  const test::CliRun refused =
      test::RunCli("calibrate '" + dir.File("empty.yaml") + "' '" + dir.File("avg.csv") + "'");
  EXPECT_NE(refused.exit_code, 0);
  EXPECT_NE(refused.err.find("--row-sigma"), std::string::npos) << refused.err;
  for (const std::string& args :
       {"calibrate '" + dir.File("c.yaml") + "' '" + dir.File("avg.csv") + "' -o '" +
            dir.File("a.yaml") + "'",
        "calibrate '" + dir.File("empty.yaml") + "' '" + dir.File("avg.csv") +
            "' --row-sigma mean -o '" + dir.File("a.yaml") + "'"}) {
    const test::CliRun run = test::RunCli(args);
    EXPECT_EQ(run.exit_code, 0) << run.err;
    EXPECT_NE(test::ReadText(dir.File("a.yaml")).find("sigma_source: given"), std::string::npos);
  }
  const test::CliRun bad = test::RunCli("calibrate '" + dir.File("empty.yaml") + "' '" +
                                        dir.File("avg.csv") + "' --row-sigma typo");
  // A bad word on the command line is blamed on the flag (at parse time), in
  // the config on its key.
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("flag '--row-sigma': expected mean or sample, found 'typo'"),
            std::string::npos)
      << bad.err;
  test::WriteText(dir.File("typo.yaml"), "ingest:\n  row_sigma: typo\n");
  const test::CliRun bad_key =
      test::RunCli("calibrate '" + dir.File("typo.yaml") + "' '" + dir.File("avg.csv") + "'");
  EXPECT_EQ(bad_key.exit_code, 2);
  EXPECT_NE(bad_key.err.find("ingest.row_sigma must be mean or sample"), std::string::npos)
      << bad_key.err;
}

}  // namespace
}  // namespace abical
