// The covariance of the position means under a noise model
// (noise/mean_covariance.h): its Allan variance is the model's, and it
// matches simulated noise (SimulateNoise) by Monte Carlo, flicker and random
// walk apart.
#include "noise/mean_covariance.h"

#include <cmath>
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Dense>

#include "abical/design.h"
#include "abical/model.h"
#include "abical/noise.h"
#include "model/jacobian.h"

namespace abical {
namespace {

AxisNoise Flicker(double b) {
  AxisNoise a;
  a.bias_instability = {true, b, 0.0};
  return a;
}
AxisNoise RandomWalk(double k) {
  AxisNoise a;
  a.random_walk = {true, k, 0.0};
  return a;
}

// Half the variance of the difference of two adjacent means of tau: the
// model's Allan variance, term by term (the constants of G).
TEST(MeanCovariance, AllanVarianceOfAdjacentMeansIsTheModels) {
  AxisNoise all;
  all.white = {true, 2e-5, 0.0};
  all.bias_instability = {true, 2e-6, 0.0};
  all.random_walk = {true, 3e-8, 0.0};
  for (const AxisNoise& a : {Flicker(2e-6), RandomWalk(3e-8), all}) {
    for (double tau : {0.5, 10.0, 300.0, 1e4}) {
      const std::vector<TimeSpan> s = {{0.0, tau}, {tau, 2 * tau}};
      const Eigen::MatrixXd c = MeanErrorCovariance(a, s);
      const double avar = 0.5 * (c(0, 0) + c(1, 1) - 2 * c(0, 1));
      EXPECT_NEAR(avar / a.Avar(tau), 1.0, 1e-9) << tau;
      // The run-referenced errors' contrast is the plain means' contrast.
      const double plain = ColouredMeanCovariance(a, s[0], s[0]) +
                           ColouredMeanCovariance(a, s[1], s[1]) -
                           2 * ColouredMeanCovariance(a, s[0], s[1]);
      if (!a.white.present) EXPECT_NEAR(0.5 * plain / a.Avar(tau), 1.0, 1e-9);
    }
  }
  // White noise alone: N^2 / L on the diagonal, nothing across positions.
  AxisNoise w;
  w.white = {true, 2e-5, 0.0};
  const Eigen::MatrixXd c = MeanErrorCovariance(w, {{0, 40}, {50, 90}, {100, 200}});
  EXPECT_NEAR(c(0, 0), 4e-10 / 40, 1e-24);
  EXPECT_NEAR(c(2, 2), 4e-10 / 100, 1e-24);
  EXPECT_EQ(c(0, 1), 0.0);
  EXPECT_EQ(SampleSpan(10.0, 19.0, 10).Length(), 10.0);
}

struct Sampled {
  double var_contrast = 0, var_a = 0, var_b = 0, corr = 0;
};

// Means of samples [a0, a0 + la) and [b0, b0 + lb) of a simulated log at
// tau0 = 1 s, over `trials` logs: the contrast m_a - m_b, and the errors
// referenced to the mean over [a0, b0 + lb) (the run).
Sampled MonteCarlo(const AxisNoise& model, long n, long a0, long la, long b0, long lb, int trials) {
  double sd = 0, sdd = 0, sa = 0, saa = 0, sb = 0, sbb = 0, sab = 0;
  for (int t = 0; t < trials; ++t) {
    const std::vector<double> y = SimulateNoise(model, 1.0, n, 7000 + t);
    auto mean = [&](long s, long l) {
      double m = 0;
      for (long j = s; j < s + l; ++j) m += y[j];
      return m / double(l);
    };
    const double ma = mean(a0, la), mb = mean(b0, lb), mr = mean(a0, b0 + lb - a0);
    const double d = ma - mb, ea = ma - mr, eb = mb - mr;
    sd += d, sdd += d * d, sa += ea, saa += ea * ea, sb += eb, sbb += eb * eb, sab += ea * eb;
  }
  const double k = trials;
  Sampled s;
  s.var_contrast = (sdd - sd * sd / k) / (k - 1);
  s.var_a = (saa - sa * sa / k) / (k - 1);
  s.var_b = (sbb - sb * sb / k) / (k - 1);
  s.corr = (sab - sa * sb / k) / (k - 1) / std::sqrt(s.var_a * s.var_b);
  return s;
}

// Two dwells (200 and 400 samples, 600 apart) late in a log of 4096 (the
// simulated flicker starts at the log's start): the variance of their
// contrast, each one's variance about the run's mean and their correlation
// against the closed form, within 3 of the Monte Carlo's sampling errors
// (1200 logs: 4.1 % on a variance; (1 - rho^2) / sqrt(1200) on rho).
void CheckAgainstSimulation(const AxisNoise& model, const char* what) {
  const int trials = 1200;
  const long n = 4096, a0 = 2500, la = 200, b0 = 3300, lb = 400;
  const Sampled mc = MonteCarlo(model, n, a0, la, b0, lb, trials);
  const TimeSpan a{double(a0), double(a0 + la)}, b{double(b0), double(b0 + lb)};
  const double contrast = ColouredMeanCovariance(model, a, a) +
                          ColouredMeanCovariance(model, b, b) -
                          2 * ColouredMeanCovariance(model, a, b);
  const Eigen::MatrixXd c = MeanErrorCovariance(model, {a, b});
  const double rho = c(0, 1) / std::sqrt(c(0, 0) * c(1, 1));
  std::printf(
      "%s: contrast var MC/formula %.4f; var_a %.4f; var_b %.4f; corr MC %.4f formula %.4f\n", what,
      mc.var_contrast / contrast, mc.var_a / c(0, 0), mc.var_b / c(1, 1), mc.corr, rho);
  const double tol_var = 3.0 * std::sqrt(2.0 / (trials - 1));
  EXPECT_NEAR(mc.var_contrast / contrast, 1.0, tol_var) << what;
  EXPECT_NEAR(mc.var_a / c(0, 0), 1.0, tol_var) << what;
  EXPECT_NEAR(mc.var_b / c(1, 1), 1.0, tol_var) << what;
  EXPECT_NEAR(mc.corr, rho, 3.0 * (1 - rho * rho) / std::sqrt(double(trials))) << what;
  EXPECT_LT(rho, -0.3) << what;  // referenced to the run, the two errors are far from independent
}

TEST(MeanCovariance, FlickerAgainstSimulatedNoise) {
  CheckAgainstSimulation(Flicker(2e-6), "flicker");
}

TEST(MeanCovariance, RandomWalkAgainstSimulatedNoise) {
  CheckAgainstSimulation(RandomWalk(3e-8), "random walk");
}

// Why calibrate keeps its weighted fit (with the correlated sandwich) rather
// than a GLS fit whitened by the full covariance: on the eight scheme with
// white 20 ug/sqrt(Hz), B = 2 ug and 10 s moves, GLS would lower no sigma by
// more than 7 % up to 3000 s of dwell (the scale's by 2.5-4.6 % at 383 s,
// docs/noise-model.md), each axis' four parameters of the linear model.
TEST(MeanCovariance, GlsWouldGainLittleOverTheWeightedFit) {
  AxisNoise a;
  a.white = {true, 2e-5, 0.0};
  a.bias_instability = {true, 2e-6, 0.0};
  const auto positions = EightPositionScheme(kOptimalTiltDeg).positions;
  const int n = static_cast<int>(positions.size());
  double worst = 1.0;
  for (double dwell : {35.0, 383.1, 3000.0}) {
    std::vector<TimeSpan> spans;
    for (int k = 0; k < n; ++k) spans.push_back({k * (dwell + 10), k * (dwell + 10) + dwell});
    const Eigen::MatrixXd s = MeanErrorCovariance(a, spans);
    const double w = 1.0 / a.Avar(dwell);
    for (int i = 0; i < 3; ++i) {
      Eigen::MatrixXd h(n, 4);
      const ParamId ids[4] = {pid::kBiasX + i, pid::kScaleX + i, pid::kMisXY + 2 * i,
                              pid::kMisXY + 2 * i + 1};
      for (int k = 0; k < n; ++k) {
        const ModelJacobian mj = EvaluateModelJacobian(Calibration(), positions[k]);
        for (int c = 0; c < 4; ++c) h(k, c) = mj.params(i, Index(ids[c]));
      }
      const Eigen::MatrixXd hinv = (w * h.transpose() * h).inverse();
      const Eigen::MatrixXd wls = hinv * (w * h.transpose()) * s * (w * h) * hinv;
      const Eigen::MatrixXd gls = (h.transpose() * s.inverse() * h).inverse();
      for (int c = 0; c < 4; ++c) {
        const double r = std::sqrt(gls(c, c) / wls(c, c));
        EXPECT_LE(r, 1.0 + 1e-9);  // GLS is never worse
        worst = std::min(worst, r);
        if (dwell == 383.1 && c == 1) std::printf("axis %d at 383.1 s: scale GLS/WLS %.4f\n", i, r);
      }
    }
  }
  std::printf("smallest sigma GLS / weighted over the dwells and parameters: %.4f\n", worst);
  EXPECT_GT(worst, 0.92);
}

}  // namespace
}  // namespace abical
