// Honest sigma (issue 14): the variance of a position mean from correlated
// samples (batch means), the misfit variance component (REML in the
// estimation core) and the robust losses' sandwich covariance, each checked
// against a Monte Carlo spread with fixed seeds.
#include <cmath>
#include <cstdio>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Dense>

#include "abical/ingest.h"
#include "abical/model.h"
#include "abical/result.h"
#include "abical/simulate.h"
#include "estimation/fit.h"
#include "noise/observation_noise.h"
#include "test_schemes.h"
#include "test_support.h"

namespace abical {
namespace {

using test::Grid45;

// The Monte Carlo of one fit configuration: per parameter the spread of the
// estimates about the truth and the mean reported sigma; NEES per trial.
struct MonteCarlo {
  std::vector<Eigen::VectorXd> errors;
  Eigen::VectorXd sigma_sum, predicted_sum;
  double nees_sum = 0.0, chi2_per_dof_sum = 0.0;
  int trials = 0;

  void Add(const CalibrationResult& r, const Calibration& truth) {
    const int p = static_cast<int>(r.estimated.size());
    if (trials == 0) {
      sigma_sum = Eigen::VectorXd::Zero(p);
      predicted_sum = Eigen::VectorXd::Zero(p);
    }
    Eigen::VectorXd e(p);
    for (int i = 0; i < p; ++i) {
      e[i] = r.calibration.Get(r.estimated[i]) - truth.Get(r.estimated[i]);
      sigma_sum[i] += std::sqrt(r.cov_estimated(i, i));
      predicted_sum[i] += std::sqrt(r.cov_predicted(i, i));
    }
    nees_sum += e.dot(r.cov_estimated.ldlt().solve(e));
    chi2_per_dof_sum += r.fit.chi2 / r.fit.dof;
    errors.push_back(e);
    ++trials;
  }
  double Nees() const { return nees_sum / trials; }
  double Chi2PerDof() const { return chi2_per_dof_sum / trials; }
  // RMS error over mean reported sigma, parameter i.
  double SpreadOverSigma(int i) const {
    double ss = 0.0;
    for (const Eigen::VectorXd& e : errors) ss += e[i] * e[i];
    return std::sqrt(ss / trials) / (sigma_sum[i] / trials);
  }
  double SigmaOverPredicted(int i) const { return sigma_sum[i] / predicted_sum[i]; }
};

// Every parameter's RMS error / mean sigma within `tol` of 1 (the RMS of N
// Gaussian errors has a relative sd of 1/sqrt(2N): 4.1% at 300 trials, so
// 0.15 is 3.7 sd), and the mean NEES within 4 sd of p (sd sqrt(2p/N)).
void ExpectHonest(const MonteCarlo& mc, const std::string& what, double tol = 0.15) {
  const int p = static_cast<int>(mc.sigma_sum.size());
  for (int i = 0; i < p; ++i) {
    EXPECT_NEAR(mc.SpreadOverSigma(i), 1.0, tol) << what << " parameter " << i;
  }
  EXPECT_NEAR(mc.Nees(), p, 4.0 * std::sqrt(2.0 * p / mc.trials)) << what;
}

// A raw positions CSV of `scheme` with AR(1) noise of lag-1 correlation
// `rho` and marginal sigma `sigma` on every axis, `n` rows per position.
std::string Ar1Csv(const Calibration& truth, const Scheme& scheme, int n, double sigma, double rho,
                   uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::ostringstream o;
  o.precision(17);
  o << "position,tilt_deg,rotary_deg,vx,vy,vz\n";
  const double innovation = sigma * std::sqrt(1.0 - rho * rho);
  for (size_t k = 0; k < scheme.positions.size(); ++k) {
    const Position& p = scheme.positions[k];
    const Eigen::Vector3d v = PredictOutput(truth, p.tilt_deg, p.rotary_deg);
    Eigen::Vector3d e(g(rng), g(rng), g(rng));
    e *= sigma;
    for (int j = 0; j < n; ++j) {
      if (j > 0) e = rho * e + innovation * Eigen::Vector3d(g(rng), g(rng), g(rng));
      const Eigen::Vector3d x = v + e;
      o << "p" << k << "," << p.tilt_deg << "," << p.rotary_deg << "," << x[0] << "," << x[1] << ","
        << x[2] << "\n";
    }
  }
  return o.str();
}

TEST(BatchMeans, VarianceOfTheMeanOfAr1Samples) {
  // AR(1): var(mean) -> sigma^2 / n (1 + rho) / (1 - rho) for n >> 1/(1 - rho).
  const double rho = 0.8, sigma = 1e-4;
  const int n = 4000;
  const Calibration truth = test::QuartzFlexTruth();
  const Scheme eight = EightPositionScheme();
  double ratio_sum = 0.0;
  int count = 0;
  for (uint64_t seed = 1; seed <= 10; ++seed) {
    auto d = ParseDatasetCsv(Ar1Csv(truth, eight, n, sigma, rho, seed), "ar1.csv");
    ASSERT_TRUE(d.ok()) << d.status().message();
    for (const PositionData& p : d->positions) {
      for (int i = 0; i < 3; ++i) {
        ASSERT_GT(p.mean_var[i], 0.0);
        ratio_sum += p.mean_var[i] / (p.stddev[i] * p.stddev[i] / n);
        ++count;
      }
    }
  }
  // 240 ratios, each from 16..31 batches (relative sd ~0.3): sd of the mean
  // ~0.02; batches of 128 rows underestimate by 2 rho / (b (1 - rho)^2) / 9 = 3.5%.
  const double expected = (1.0 + rho) / (1.0 - rho);
  EXPECT_NEAR(ratio_sum / count / expected, 1.0, 0.08);
}

TEST(BatchMeans, UnknownForShortPositionsAndNearOneForIndependentSamples) {
  const Calibration truth = test::QuartzFlexTruth();
  auto short_run = ParseDatasetCsv(Ar1Csv(truth, EightPositionScheme(), 50, 1e-4, 0.0, 3), "s");
  ASSERT_TRUE(short_run.ok());
  for (const PositionData& p : short_run->positions) EXPECT_EQ(p.mean_var, Eigen::Vector3d::Zero());
  auto iid = ParseDatasetCsv(Ar1Csv(truth, Grid45(), 2000, 1e-4, 0.0, 4), "iid");
  ASSERT_TRUE(iid.ok());
  FullFitOptions o;
  auto r = FitFull(*iid, o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  // 32 positions of 16..31 batches: the pooled ratio is known to ~0.06.
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(r->fit.correlation_ratio[i], 1.0, 0.2);
  for (const std::string& w : r->warnings) EXPECT_EQ(w.find("batch means"), std::string::npos) << w;
}

TEST(HonestSigma, CorrelatedSamplesSigmaMatchesTheSpread) {
  const double rho = 0.7, sigma = 1e-4;
  const Calibration truth = test::QuartzFlexTruth();
  const Scheme eight = EightPositionScheme();
  MonteCarlo mc, naive;
  bool warned = false;
  for (uint64_t seed = 100; seed < 400; ++seed) {
    auto d = ParseDatasetCsv(Ar1Csv(truth, eight, 2000, sigma, rho, seed), "ar1.csv");
    ASSERT_TRUE(d.ok()) << d.status().message();
    FullFitOptions o;
    auto r = FitFull(*d, o);
    ASSERT_TRUE(r.ok()) << r.status().message();
    mc.Add(*r, truth);
    for (const std::string& w : r->warnings) warned |= w.find("correlated") != std::string::npos;
    o.noise.correlation_ratio = 1e9;  // the old s^2/n
    auto old = FitFull(*d, o);
    ASSERT_TRUE(old.ok());
    naive.Add(*old, truth);
  }
  EXPECT_TRUE(warned);
  ExpectHonest(mc, "AR(1) rho 0.7");
  // The test can fail: s^2/n alone is (1 + rho)/(1 - rho) = 5.7 x too small.
  EXPECT_GT(naive.Nees(), 3.0 * 12);
  std::printf("AR(1) rho 0.7, 300 trials: NEES %.2f (s^2/n: %.2f) for 12\n", mc.Nees(),
              naive.Nees());
}

SimulationOptions Sim(uint64_t seed, double angle_arcsec) {
  SimulationOptions s;
  s.samples_per_position = 100;
  s.sigma = 1e-5;
  s.angle_sigma_arcsec = angle_arcsec;
  s.seed = seed;
  return s;
}

TEST(HonestSigma, PlacementErrorIsEstimatedWithItsSigma) {
  const Calibration truth = test::QuartzFlexTruth();
  const Scheme grid = Grid45();
  const double angle = 20.0;
  MonteCarlo mc;
  double est_sum = 0.0, est_ss = 0.0, sig_sum = 0.0;
  int within = 0;
  const int trials = 300;
  for (int t = 0; t < trials; ++t) {
    const Dataset d = SimulateDataset(truth, grid, Sim(1000 + t, angle));
    FullFitOptions o;  // noise.misfit: estimate (the default)
    auto r = FitFull(d, o);
    ASSERT_TRUE(r.ok()) << r.status().message();
    ASSERT_EQ(r->fit.misfit, "estimate");
    ASSERT_TRUE(r->fit.misfit_applied) << "chi2 " << r->fit.chi2_given;
    const double a = r->fit.misfit_value, s = r->fit.misfit_value_sigma;
    est_sum += a;
    est_ss += (a - angle) * (a - angle);
    sig_sum += s;
    within += std::abs(a - angle) <= 2.0 * s;
    mc.Add(*r, truth);
  }
  // The component: unbiased to its standard error and its sigma honest.
  const double mean = est_sum / trials, rms = std::sqrt(est_ss / trials);
  const double mean_sigma = sig_sum / trials;
  EXPECT_NEAR(mean, angle, 4.0 * rms / std::sqrt(trials) + 0.02 * angle);
  EXPECT_NEAR(rms / mean_sigma, 1.0, 0.15);
  EXPECT_GE(within, 0.90 * trials);
  EXPECT_NEAR(mc.Chi2PerDof(), 1.0, 0.05);
  ExpectHonest(mc, "20 arcsec placement, misfit estimate");
  std::printf(
      "20 arcsec: estimated %.2f +- %.2f (rms error %.2f), chi2/dof after %.3f, NEES "
      "%.2f for 12\n",
      mean, mean_sigma, rms, mc.Chi2PerDof(), mc.Nees());
}

TEST(HonestSigma, PlacementErrorAutoMatchesAGivenTrueAngleSigma) {
  // angle_sigma_arcsec: auto gives what the true angle sigma, given, gives.
  const Calibration truth = test::QuartzFlexTruth();
  const Dataset d = SimulateDataset(truth, Grid45(), Sim(77, 20.0));
  FullFitOptions o;
  o.noise.angle_sigma_auto = true;
  auto r = FitFull(d, o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->fit.misfit, "auto");
  EXPECT_NEAR(r->fit.misfit_value, 20.0, 4.0 * r->fit.misfit_value_sigma);
  FullFitOptions given;
  given.noise.angle_sigma_arcsec = r->fit.misfit_value;
  given.noise.misfit = "none";
  auto g = FitFull(d, given);
  ASSERT_TRUE(g.ok());
  for (size_t i = 0; i < r->estimated.size(); ++i) {
    EXPECT_NEAR(std::sqrt(r->cov_estimated(i, i)) / std::sqrt(g->cov_estimated(i, i)), 1.0, 1e-6);
  }
}

TEST(HonestSigma, NoMisfitStaysAtTheCramerRaoBound) {
  const Calibration truth = test::QuartzFlexTruth();
  const Scheme grid = Grid45();
  MonteCarlo def, autod;
  double auto_sum = 0.0;
  int applied = 0;
  const int trials = 300;
  for (int t = 0; t < trials; ++t) {
    const Dataset d = SimulateDataset(truth, grid, Sim(5000 + t, 0.0));
    FullFitOptions o;
    auto r = FitFull(d, o);
    ASSERT_TRUE(r.ok()) << r.status().message();
    applied += r->fit.misfit_applied;
    def.Add(*r, truth);
    o.noise.angle_sigma_auto = true;
    auto a = FitFull(d, o);
    ASSERT_TRUE(a.ok()) << a.status().message();
    auto_sum += a->fit.misfit_value;
    autod.Add(*a, truth);
  }
  // The default only estimates when chi2 rejects at p < 0.01: ~1% of fits.
  EXPECT_LE(applied, 0.03 * trials);
  ExpectHonest(def, "no misfit, default");
  ExpectHonest(autod, "no misfit, auto");
  EXPECT_NEAR(def.Chi2PerDof(), 1.0, 0.04);
  // At the CRLB of the true noise (1e-5 per sample, 100 samples, no angle
  // error): the mean reported sigma within 2.5% (the weights' (n-1)/(n-3)
  // inflation is +1%; the mean of 300 sigma is known to ~0.3%).
  const std::vector<Eigen::Matrix3d> sqrt_info(grid.positions.size(),
                                               Eigen::Matrix3d::Identity() / 1e-6);
  const Eigen::MatrixXd jall = WhitenedModelJacobian(grid.positions, sqrt_info, truth);
  Eigen::MatrixXd j(jall.rows(), 12);
  for (int c = 0; c < 12; ++c) j.col(c) = jall.col(c);
  const Eigen::MatrixXd crlb = (j.transpose() * j).inverse();
  for (int i = 0; i < 12; ++i) {
    EXPECT_NEAR(def.sigma_sum[i] / trials / std::sqrt(crlb(i, i)), 1.0, 0.025) << i;
    // auto estimates the component on every fit: v > 0 in about half of them,
    // of the order of its sigma, which costs a few % on the misalignments.
    EXPECT_NEAR(autod.sigma_sum[i] / trials / std::sqrt(crlb(i, i)), 1.0, 0.05) << i;
  }
  std::printf("sigma/CRLB bias_x: default %.4f, auto %.4f\n",
              def.sigma_sum[0] / trials / std::sqrt(crlb(0, 0)),
              autod.sigma_sum[0] / trials / std::sqrt(crlb(0, 0)));
  std::printf(
      "no misfit: auto angle estimate %.3f arcsec on average; default applied in %d of "
      "%d; NEES %.2f (auto %.2f) for 12\n",
      auto_sum / trials, applied, trials, def.Nees(), autod.Nees());
}

TEST(HonestSigma, MisfitScaleAndNoneSayWhatTheyDid) {
  const Dataset d = SimulateDataset(test::QuartzFlexTruth(), Grid45(), Sim(9, 20.0));
  FullFitOptions o;
  o.noise.misfit = "scale";
  auto s = FitFull(d, o);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->fit.misfit, "scale");
  EXPECT_FALSE(s->fit.misfit_applied);
  EXPECT_NEAR(s->fit.misfit_scale, s->fit.chi2 / s->fit.dof, 1e-9);
  o.noise.misfit = "none";
  auto n = FitFull(d, o);
  ASSERT_TRUE(n.ok());
  EXPECT_EQ(n->fit.misfit_scale, 1.0);
  for (size_t i = 0; i < n->estimated.size(); ++i) {
    EXPECT_NEAR(s->cov_estimated(i, i), n->cov_estimated(i, i) * s->fit.misfit_scale,
                1e-9 * s->cov_estimated(i, i));
  }
  const std::string yaml = ResultToYaml(*s);
  EXPECT_NE(yaml.find("misfit: {mode: scale"), std::string::npos);
  auto back = ParseResultYaml(yaml, "r.yaml");
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->fit.misfit, "scale");
}

TEST(HonestSigma, RobustLossesSandwichMatchesTheSpread) {
  const Calibration truth = test::QuartzFlexTruth();
  const Scheme grid = Grid45();
  for (const std::string loss : {"huber", "cauchy"}) {
    MonteCarlo mc;
    for (int t = 0; t < 300; ++t) {
      const Dataset d = SimulateDataset(truth, grid, Sim(9000 + t, 0.0));
      FullFitOptions o;
      o.robust.loss = loss;
      auto r = FitFull(d, o);
      ASSERT_TRUE(r.ok()) << r.status().message();
      mc.Add(*r, truth);
    }
    ExpectHonest(mc, loss, 0.12);
    for (int i = 0; i < static_cast<int>(mc.sigma_sum.size()); ++i) {
      // Clean data: the M-estimator is nearly efficient (within 5% of the CRLB).
      EXPECT_NEAR(mc.SigmaOverPredicted(i), 1.0, 0.05) << loss << " " << i;
    }
    std::printf("%s: NEES %.2f for 12; sigma/CRLB %.3f, spread/sigma %.3f (bias_x)\n", loss.c_str(),
                mc.Nees(), mc.SigmaOverPredicted(0), mc.SpreadOverSigma(0));
  }
}

}  // namespace
}  // namespace abical
