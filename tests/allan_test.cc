// The streaming Allan deviation and the noise-term fit (allan.h) against
// brute force and against simulated logs of known noise.
#include "abical/noise.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>

#include "test_support.h"
#include "util/stats.h"

namespace abical {
namespace {

// The overlapping Allan variance of y at averaging factor m, from its definition.
double BruteAvar(const std::vector<double>& y, long m) {
  const long n = static_cast<long>(y.size());
  double sum = 0.0;
  long terms = 0;
  for (long i = 0; i + 2 * m <= n; ++i) {
    double a = 0, b = 0;
    for (long j = 0; j < m; ++j) a += y[i + j], b += y[i + m + j];
    sum += (b / m - a / m) * (b / m - a / m);
    ++terms;
  }
  return sum / (2.0 * terms);
}

AllanAccumulator Accumulate(const std::vector<double>& x, const std::vector<double>& y,
                            const std::vector<double>& z, int overlap) {
  AllanAccumulator acc(overlap);
  for (size_t k = 0; k < x.size(); ++k) {
    const double v[3] = {x[k], y[k], z[k]};
    acc.Add(v);
  }
  return acc;
}

NoiseTerm Term(double v) { return {true, v, 0.0}; }

// The expected Allan variance of SimulateNoise's discrete log at factor m
// (tau0 = 1 sample): white N^2 / (m tau0); the random walk exactly
// K^2 tau0 (2 m^2 + 1) / (6 m) (the block sums' triangular weights); flicker
// from its PSD sigma^2 / (2 sin(pi nu)) (two-sided, cycles per sample) through
// the Allan transfer function:
//   AVAR = 2 B^2 / m^2 integral_0^1/2 sin^4(pi nu m) / sin^3(pi nu) d nu,
// 1.44 x the floor at m = 1 (the floor (2 ln 2 / pi) B^2 is its limit).
double ExpectedAvar(const AxisNoise& t, double tau0, long m) {
  const double pi = 3.14159265358979323846;
  const double n2 = t.white.value * t.white.value,
               b2 = t.bias_instability.value * t.bias_instability.value;
  const double k2 = t.random_walk.value * t.random_walk.value;
  double flicker = 0.0;
  if (m <= 512) {
    const long steps = 4000 * m;  // midpoint rule, ~4000 points per oscillation
    for (long i = 0; i < steps; ++i) {
      const double nu = 0.5 * (i + 0.5) / steps;
      const double s = std::sin(pi * nu * m);
      flicker += s * s * s * s / std::pow(std::sin(pi * nu), 3);
    }
    flicker *= 2.0 * b2 / (double(m) * m) * 0.5 / steps;
  } else {
    flicker = 2.0 * std::log(2.0) / pi * b2;  // within 1e-3 of it above m = 512
  }
  return n2 / (m * tau0) + flicker + k2 * tau0 * (2.0 * m * m + 1.0) / (6.0 * m);
}

TEST(Allan, FullyOverlappingEqualsTheDefinition) {
  const long n = 3000;
  NormalRng rng(7);
  std::vector<double> x(n), y(n), z(n);
  double walk = 0.0;
  for (long k = 0; k < n; ++k) {
    walk += 0.1 * rng.Normal();
    x[k] = 5.0 + rng.Normal();  // an offset: the sums are taken about the first sample
    y[k] = walk;
    z[k] = -2.0 + 1e-3 * rng.Normal() + walk;
  }
  const auto octaves = Accumulate(x, y, z, 1024).Octaves();
  ASSERT_EQ(octaves.size(), 10u);  // m = 1 .. 512 <= 3000 / 4
  for (const auto& o : octaves) {
    EXPECT_EQ(o.stride, 1);
    EXPECT_EQ(o.terms, n - 2 * o.m + 1);
    EXPECT_NEAR(o.avar[0], BruteAvar(x, o.m), 1e-10 * BruteAvar(x, o.m)) << o.m;
    EXPECT_NEAR(o.avar[1], BruteAvar(y, o.m), 1e-10 * BruteAvar(y, o.m)) << o.m;
    EXPECT_NEAR(o.avar[2], BruteAvar(z, o.m), 1e-10 * BruteAvar(z, o.m)) << o.m;
  }
}

// The accumulator as first written (one ring per octave, every octave visited
// per sample): the faster one must give the same octaves to the bit.
std::vector<AllanAccumulator::Octave> ReferenceOctaves(const std::vector<double>& x, int overlap) {
  struct Level {
    long m, stride, mq, pushes = 0, terms = 0;
    size_t mask;
    std::vector<double> ring;
    double sum[3] = {0, 0, 0};
    Level(long m_in, long s_in) : m(m_in), stride(s_in), mq(m_in / s_in) {
      size_t size = 1;
      while (size < static_cast<size_t>(2 * mq + 1)) size <<= 1;
      mask = size - 1;
      ring.assign(3 * size, 0.0);
    }
    void Push(const double s[3]) {
      const size_t p = static_cast<size_t>(pushes);
      for (int k = 0; k < 3; ++k) ring[3 * (p & mask) + k] = s[k];
      if (++pushes <= 2 * mq) return;
      for (int k = 0; k < 3; ++k) {
        const double d =
            s[k] - 2.0 * ring[3 * ((p - mq) & mask) + k] + ring[3 * ((p - 2 * mq) & mask) + k];
        sum[k] += d * d;
      }
      ++terms;
    }
  };
  std::vector<Level> levels{Level(1, 1)};
  const double zero[3] = {0, 0, 0};
  levels[0].Push(zero);
  double sum[3] = {0, 0, 0};
  const long n = static_cast<long>(x.size());
  for (long i = 0; i < n; ++i) {
    const double y[3] = {x[i], -0.5 * x[i] + 1e-3 * i, 2.0 * x[(i * 7) % n]};
    for (int k = 0; k < 3; ++k)
      sum[k] += y[k] - (k == 0 ? x[0] : k == 1 ? -0.5 * x[0] : 2.0 * x[0]);
    for (auto& l : levels)
      if (((i + 1) & (l.stride - 1)) == 0) l.Push(sum);
    if (levels.back().pushes == 2 * levels.back().mq + 1) {
      const Level last = levels.back();
      Level next(2 * last.m, std::max(1L, 2 * last.m / overlap));
      for (long p = 0; p < last.pushes; p += next.stride / last.stride)
        next.Push(&last.ring[3 * (static_cast<size_t>(p) & last.mask)]);
      levels.push_back(next);
    }
  }
  std::vector<AllanAccumulator::Octave> out;
  for (const auto& l : levels) {
    if (l.terms < 1 || l.m > n / 4) continue;
    AllanAccumulator::Octave o;
    o.m = l.m, o.stride = l.stride, o.terms = l.terms;
    const double norm = 2.0 * double(l.m) * double(l.m) * double(l.terms);
    for (int k = 0; k < 3; ++k) o.avar[k] = l.sum[k] / norm;
    out.push_back(o);
  }
  return out;
}

TEST(Allan, SharedRingAccumulatorEqualsTheReferenceToTheBit) {
  NormalRng rng(21);
  std::vector<double> x(200000);
  for (auto& v : x) v = 0.3 + rng.Normal();
  for (int overlap : {1, 4, 1024}) {
    AllanAccumulator acc(overlap);
    for (size_t i = 0; i < x.size(); ++i) {
      const double y[3] = {x[i], -0.5 * x[i] + 1e-3 * double(i), 2.0 * x[(i * 7) % x.size()]};
      acc.Add(y);
    }
    const auto got = acc.Octaves(), want = ReferenceOctaves(x, overlap);
    ASSERT_EQ(got.size(), want.size()) << overlap;
    for (size_t j = 0; j < got.size(); ++j) {
      EXPECT_EQ(got[j].m, want[j].m);
      EXPECT_EQ(got[j].stride, want[j].stride);
      EXPECT_EQ(got[j].terms, want[j].terms);
      for (int k = 0; k < 3; ++k)
        EXPECT_EQ(got[j].avar[k], want[j].avar[k]) << "overlap " << overlap << " m " << got[j].m;
    }
  }
}

// Above overlap_points the starts are strided: the estimator is then the fully
// overlapping one of the log block-averaged by the stride.
TEST(Allan, StridedOctavesEqualTheDecimatedLogs) {
  const long n = 5000;
  NormalRng rng(11);
  std::vector<double> x(n);
  for (auto& v : x) v = rng.Normal();
  const auto octaves = Accumulate(x, x, x, 4).Octaves();
  ASSERT_FALSE(octaves.empty());
  int strided = 0;
  for (const auto& o : octaves) {
    EXPECT_EQ(o.stride, std::max(1L, o.m / 4));
    std::vector<double> dec;
    for (long i = 0; i + o.stride <= n; i += o.stride) {
      double s = 0;
      for (long j = 0; j < o.stride; ++j) s += x[i + j];
      dec.push_back(s / o.stride);
    }
    const double want = BruteAvar(dec, o.m / o.stride);
    EXPECT_NEAR(o.avar[0], want, 1e-10 * want) << o.m;
    strided += o.stride > 1;
  }
  EXPECT_GE(strided, 5);
}

// White noise alone: sigma_A = N / sqrt(tau) and N recovered within its sigma.
TEST(Allan, WhiteNoiseDensity) {
  AxisNoise truth;
  truth.white = Term(2e-5);
  const double tau0 = 0.01;
  const long n = 1 << 17;
  const auto x = SimulateNoise(truth, tau0, n, 1);
  AllanAccumulator acc = Accumulate(x, x, x, 1024);
  const AllanAnalysis a = AnalyzeAllan(acc, tau0, AllanOptions{});
  const AxisNoise& f = a.axis[0];
  ASSERT_TRUE(f.white.present);
  EXPECT_FALSE(f.random_walk.present);
  EXPECT_LT(std::abs(f.white.value - 2e-5), 3 * f.white.sigma);
  EXPECT_LT(f.white.sigma, 0.02 * 2e-5);
  for (const auto& p : a.points) {
    // Every point's interval is sane around the truth (68 %: most, not all).
    EXPECT_LT(p.lo[0], p.adev[0]);
    EXPECT_GT(p.hi[0], p.adev[0]);
  }
}

// The quartz-flex case of issue 17: white, flicker and random walk together,
// over 20 seeds: each fitted term within 3 of its stated sigma, the z-scores'
// RMS in [0.5, 1.25] (the RMS of 20 standard normals is 1 +- 0.16) and their
// spread (sd) in [0.6, 1.4]: the GLS sigmas are honest, neither optimistic nor
// the old fit's up to 1.8x too wide.
TEST(Allan, ThreeTermsWithinTheirSigmaOver20Seeds) {
  AxisNoise truth;
  // White meets the flicker floor (1.33e-6) near 1.3 s, the random walk near 33 s:
  // each term rules over two decades of the 0.01-655 s range.
  truth.white = Term(1.5e-6);           // output units / sqrt(Hz)
  truth.bias_instability = Term(2e-6);  // output units
  truth.random_walk = Term(4e-7);       // output units sqrt(Hz)
  const double tau0 = 0.01;
  const long n = 1 << 18;
  // What the fit converges to on this discrete log: the model fitted to the
  // exact expected curve (the flicker's excess at small m reads as a little
  // white noise, the random walk's K^2 tau0 / (6 m) too).
  double sq[3] = {0, 0, 0}, sum[3] = {0, 0, 0};
  AxisNoise projected;
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    const auto x = SimulateNoise(truth, tau0, n, 1000 + seed);
    AllanAccumulator acc;
    for (double v : x) {
      const double s[3] = {v, v, v};
      acc.Add(s);
    }
    const AllanAnalysis a = AnalyzeAllan(acc, tau0, AllanOptions{});
    const AxisNoise& f = a.axis[0];
    if (seed == 1) {
      std::vector<AllanPoint> expected = a.points;
      for (auto& p : expected) p.adev[0] = std::sqrt(ExpectedAvar(truth, tau0, p.m));
      projected = FitNoiseTerms(expected, 0);
      std::printf("projected truth: N %.5g  B %.5g  K %.5g\n", projected.white.value,
                  projected.bias_instability.value, projected.random_walk.value);
      // The projection moves the terms by little: the model is the right one.
      EXPECT_NEAR(projected.white.value, 1.5e-6, 0.01 * 1.5e-6);
      EXPECT_NEAR(projected.bias_instability.value, 2e-6, 0.02 * 2e-6);
      EXPECT_NEAR(projected.random_walk.value, 4e-7, 0.02 * 4e-7);
    }
    const double z[3] = {
        (f.white.value - projected.white.value) / f.white.sigma,
        (f.bias_instability.value - projected.bias_instability.value) / f.bias_instability.sigma,
        (f.random_walk.value - projected.random_walk.value) / f.random_walk.sigma};
    std::printf("seed %2d  N %.4g+-%.2g  B %.4g+-%.2g  K %.4g+-%.2g  z %+.2f %+.2f %+.2f\n",
                int(seed), f.white.value, f.white.sigma, f.bias_instability.value,
                f.bias_instability.sigma, f.random_walk.value, f.random_walk.sigma, z[0], z[1],
                z[2]);
    ASSERT_TRUE(f.white.present && f.bias_instability.present && f.random_walk.present)
        << "seed " << seed;
    for (int t = 0; t < 3; ++t) {
      EXPECT_LT(std::abs(z[t]), 3.0) << "seed " << seed << " term " << t;
      sq[t] += z[t] * z[t];
      sum[t] += z[t];
    }
  }
  for (int t = 0; t < 3; ++t) {
    const double rms = std::sqrt(sq[t] / 20);
    const double sd = std::sqrt((sq[t] - sum[t] * sum[t] / 20) / 19);
    std::printf("term %d: z RMS %.2f sd %.2f\n", t, rms, sd);
    EXPECT_GT(rms, 0.5) << t;
    EXPECT_LT(rms, 1.25) << t;
    EXPECT_GT(sd, 0.6) << t;
    EXPECT_LT(sd, 1.4) << t;
  }
}

// The generalised covariance of S (sample units) per unit squared term, naive
// (small lags only): the definitions of allan_cov.cc written again.
double NaiveK(int type, double t, double tau0) {
  const double pi = 3.14159265358979323846;
  switch (type) {
    case 0:
      return t == 0.0 ? 1.0 / (tau0 * tau0) : 0.0;
    case 1:
      return -std::abs(t) / (2.0 * tau0);
    case 2:
      return t == 0.0 ? 0.0 : t * t * std::log(std::abs(t)) / (2.0 * pi);
    default:
      return tau0 * std::pow(std::abs(t), 3) / 12.0;
  }
}

// Cov(AVAR_a, AVAR_b) by the double sum over every pair of second differences.
double NaiveCov(int type, const AllanPoint& a, const AllanPoint& b, double tau0) {
  const double c[3] = {1, -2, 1};
  double sum = 0.0;
  for (long k = 0; k < a.terms; ++k) {
    for (long l = 0; l < b.terms; ++l) {
      const double lag = double(k * a.stride - l * b.stride);
      double f = 0.0;
      for (int p = 0; p < 3; ++p)
        for (int q = 0; q < 3; ++q) f += c[p] * c[q] * NaiveK(type, lag + p * a.m - q * b.m, tau0);
      sum += f * f;
    }
  }
  const double na = 2.0 * a.m * a.m * a.terms, nb = 2.0 * b.m * b.m * b.terms;
  return 2.0 * sum / (na * nb);
}

// AllanCovariance's lag sums (exact near the break points, quadrature between)
// against the plain double sum, every noise type, strided octaves included.
TEST(Allan, CovarianceEqualsTheExactDoubleSum) {
  const long n = 2048;
  const double tau0 = 0.01;
  AllanAccumulator acc(16);  // strides from m = 32 on
  NormalRng rng(3);
  for (long k = 0; k < n; ++k) {
    const double v[3] = {rng.Normal(), rng.Normal(), rng.Normal()};
    acc.Add(v);
  }
  const AllanAnalysis a = AnalyzeAllan(acc, tau0, AllanOptions{});
  const AllanCovariance cov(a.points);
  ASSERT_EQ(cov.size(), static_cast<int>(a.points.size()));
  const std::vector<long> ms = {1, 64, 128, 512};
  for (int type = 0; type < 4; ++type) {
    Eigen::Vector4d unit = Eigen::Vector4d::Zero();
    unit[type] = 1.0;
    const Eigen::MatrixXd c = cov.At(unit);
    for (size_t i = 0; i < a.points.size(); ++i) {
      for (size_t j = i; j < a.points.size(); ++j) {
        const AllanPoint &pi = a.points[i], &pj = a.points[j];
        if (std::find(ms.begin(), ms.end(), pi.m) == ms.end() ||
            std::find(ms.begin(), ms.end(), pj.m) == ms.end())
          continue;
        const double want = NaiveCov(type, pi, pj, tau0);
        EXPECT_NEAR(c(i, j), want, 1e-5 * std::sqrt(c(i, i) * c(j, j)))
            << "type " << type << " m " << pi.m << " x " << pj.m;
      }
    }
  }
}

// The covariance of the estimates against a Monte Carlo of simulated logs,
// each noise type alone: the variance of one octave's AVAR and the correlation
// of adjacent octaves, within 3.5 standard errors of the 1200 draws.
TEST(Allan, CovarianceMatchesMonteCarloPerNoiseType) {
  const long n = 8192;
  const double tau0 = 0.01;
  const int runs = 400;  // x 3 axes
  for (int type = 0; type < 4; ++type) {
    AxisNoise model;
    NoiseTerm* t[4] = {&model.quantization, &model.white, &model.bias_instability,
                       &model.random_walk};
    *t[type] = Term(1.0);
    std::vector<std::vector<double>> avar;  // per octave, the draws
    std::vector<AllanPoint> points;
    for (int run = 0; run < runs; ++run) {
      std::vector<double> y[3];
      for (int k = 0; k < 3; ++k) y[k] = SimulateNoise(model, tau0, n, 7000 + 3 * run + k);
      const AllanAccumulator acc = Accumulate(y[0], y[1], y[2], 16);
      if (run == 0) {
        points = AnalyzeAllan(acc, tau0, AllanOptions{}).points;
        avar.resize(points.size());
      }
      const auto oct = acc.Octaves();
      for (size_t j = 0; j < oct.size(); ++j)
        for (int k = 0; k < 3; ++k) avar[j].push_back(oct[j].avar[k]);
    }
    const Eigen::MatrixXd c = AllanCovariance(points).At(model);
    // m = 64 and 128 (strides 4 and 8): the discrete flicker's excess over the
    // model (1.44 x at m = 1) is gone there.
    for (size_t j = 0; j < points.size(); ++j) {
      if (points[j].m != 64) continue;
      const std::vector<double>&u = avar[j], &v = avar[j + 1];
      const double r = double(u.size());
      double mu = 0, mv = 0;
      for (size_t i = 0; i < u.size(); ++i) mu += u[i] / r, mv += v[i] / r;
      double suu = 0, svv = 0, suv = 0, m4 = 0;
      for (size_t i = 0; i < u.size(); ++i) {
        suu += (u[i] - mu) * (u[i] - mu) / (r - 1);
        svv += (v[i] - mv) * (v[i] - mv) / (r - 1);
        suv += (u[i] - mu) * (v[i] - mv) / (r - 1);
        m4 += std::pow(u[i] - mu, 4) / r;
      }
      const double var_se = std::sqrt((m4 - suu * suu) / r);
      const double rho = suv / std::sqrt(suu * svv);
      const double rho_model = c(j, j + 1) / std::sqrt(c(j, j) * c(j + 1, j + 1));
      const double rho_se = (1 - rho * rho) / std::sqrt(r);
      std::printf(
          "type %d m %ld: var MC %.4g +- %.2g model %.4g; corr MC %.3f +- %.3f model %.3f\n", type,
          points[j].m, suu, var_se, c(j, j), rho, rho_se, rho_model);
      EXPECT_NEAR(suu, c(j, j), 3.5 * var_se) << "type " << type;
      EXPECT_NEAR(rho, rho_model, 3.5 * rho_se) << "type " << type;
    }
  }
}

// The fitted terms over 24 seeds against the projection of the truth (the
// model fitted to the exact expected Allan variance of the discrete log):
// |z| below `z_max` on every seed and the spread (sd) of z in [0.6, 1.4] for
// every present term: the sigmas are neither optimistic nor too wide.
void CheckFitOverSeeds(const AxisNoise& truth, long n, uint64_t seed0, double z_max) {
  const double tau0 = 0.01;
  const int seeds = 24;
  AxisNoise projected;
  std::vector<double> z[4];
  for (int seed = 0; seed < seeds; ++seed) {
    const auto x = SimulateNoise(truth, tau0, n, seed0 + seed);
    const AllanAnalysis a = AnalyzeAllan(Accumulate(x, x, x, 1024), tau0, AllanOptions{});
    if (seed == 0) {
      std::vector<AllanPoint> expected = a.points;
      for (auto& p : expected) p.adev[0] = std::sqrt(ExpectedAvar(truth, tau0, p.m));
      projected = FitNoiseTerms(expected, 0);
    }
    const AxisNoise& f = a.axis[0];
    const NoiseTerm* got[4] = {&f.quantization, &f.white, &f.bias_instability, &f.random_walk};
    const NoiseTerm* want[4] = {&truth.quantization, &truth.white, &truth.bias_instability,
                                &truth.random_walk};
    const NoiseTerm* proj[4] = {&projected.quantization, &projected.white,
                                &projected.bias_instability, &projected.random_walk};
    for (int t = 0; t < 4; ++t) {
      if (!want[t]->present) continue;
      ASSERT_TRUE(got[t]->present && proj[t]->present) << "seed " << seed << " term " << t;
      z[t].push_back((got[t]->value - proj[t]->value) / got[t]->sigma);
      EXPECT_LT(std::abs(z[t].back()), z_max) << "seed " << seed << " term " << t;
    }
  }
  for (int t = 0; t < 4; ++t) {
    if (z[t].empty()) continue;
    double mean = 0, sd = 0;
    for (double v : z[t]) mean += v / z[t].size();
    for (double v : z[t]) sd += (v - mean) * (v - mean) / (z[t].size() - 1);
    sd = std::sqrt(sd);
    std::printf("term %d: z mean %+.2f sd %.2f\n", t, mean, sd);
    EXPECT_GT(sd, 0.6) << "term " << t;
    EXPECT_LT(sd, 1.4) << "term " << t;
  }
}

TEST(Allan, GlsSigmasHonestWhiteAlone) {
  AxisNoise truth;
  truth.white = Term(2e-5);
  CheckFitOverSeeds(truth, 1 << 16, 100, 3.5);
}

TEST(Allan, GlsSigmasHonestWhiteAndFlicker) {
  AxisNoise truth;
  truth.white = Term(1.5e-6);
  truth.bias_instability = Term(2e-6);
  CheckFitOverSeeds(truth, 1 << 16, 200, 3.5);
}

TEST(Allan, GlsSigmasHonestWhiteAndRandomWalk) {
  AxisNoise truth;
  truth.white = Term(1.5e-6);
  truth.random_walk = Term(4e-7);
  CheckFitOverSeeds(truth, 1 << 16, 300, 3.5);
}

}  // namespace
}  // namespace abical

namespace abical {
namespace {

// The imu_tk Xsens log's longest still interval (its first ~52 s), through the
// command line: the terms docs/noise.md quotes.
TEST(AllanPeers, XsensLongestStill) {
  const std::string log = test::SharedDir() + "/peers/imu_tk/xsens_acc.mat";
  if (!test::FileExists(log)) GTEST_SKIP() << log << " is absent";
  AllanOptions o;
  o.longest_still = true;
  auto a = AnalyzeAllanLog(log, o);
  ASSERT_TRUE(a.ok()) << a.status().message();
  EXPECT_NEAR(a->sample_interval_s, 0.01, 1e-4);
  EXPECT_GT(a->end_s - a->start_s, 40.0);
  for (int k = 0; k < 3; ++k) {
    ASSERT_TRUE(a->axis[k].white.present) << k;
    // Raw counts: N = 0.31-0.36 counts/sqrt(Hz) (sigma_A 2.9-3.6 counts at 10 ms).
    EXPECT_GT(a->axis[k].white.value, 0.25) << k;
    EXPECT_LT(a->axis[k].white.value, 0.45) << k;
    EXPECT_LT(a->axis[k].white.sigma, 0.1 * a->axis[k].white.value) << k;
  }
}

TEST(AllanCli, WritesTheNoiseFileAndReport) {
  test::TempDir dir;
  AxisNoise n;
  n.white = {true, 1e-4, 0.0};
  const auto y = SimulateNoise(n, 0.01, 20000, 5);
  std::string csv = "vx,vy,vz\n";
  char b[96];
  for (double v : y) {
    std::snprintf(b, sizeof b, "%.9f,%.9f,%.9f\n", v, -v, 1.0 + 0.5 * v);
    csv += b;
  }
  test::WriteText(dir.File("log.csv"), csv);
  auto r = test::RunCli("noise " + dir.File("log.csv") + " --rate 100 -o " + dir.File("n.yaml") +
                        " --report " + dir.File("n.html"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("white (VRW)"), std::string::npos);
  auto model = LoadNoiseModelFile(dir.File("n.yaml"));
  ASSERT_TRUE(model.ok()) << model.status().message();
  EXPECT_NEAR(model->axis[0].white.value, 1e-4, 4 * model->axis[0].white.sigma);
  EXPECT_NEAR(model->axis[2].white.value, 0.5e-4, 4 * model->axis[2].white.sigma);
  // The fit's note: generalised least squares, its widening and the terms' correlation.
  const std::string yaml = test::ReadText(dir.File("n.yaml"));
  EXPECT_NE(yaml.find("fit: {method: gls, converged: true, chi2: "), std::string::npos);
  EXPECT_NE(yaml.find(", widened: "), std::string::npos);
  EXPECT_NE(yaml.find(", correlation: [[0, 0, 0, 0], [0, 1, 0, 0], "), std::string::npos);
  const std::string html = test::ReadText(dir.File("n.html"));
  EXPECT_NE(html.find("<svg"), std::string::npos);
  // No rate and no time column: refused, exit 2.
  EXPECT_EQ(test::RunCli("noise " + dir.File("log.csv")).exit_code, 2);
  // Hostile name in the report: escaped.
  test::WriteText(dir.File("<b>x.csv"), csv);
  r = test::RunCli("noise '" + dir.File("<b>x.csv") + "' --rate 100 --report " +
                   dir.File("h.html"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(test::ReadText(dir.File("h.html")).find("<b>x"), std::string::npos);
  // JSON through --out-format.
  r = test::RunCli("noise " + dir.File("log.csv") + " --rate 100 --out-format json -o " +
                   dir.File("n.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(test::ReadText(dir.File("n.json")).substr(0, 1), "{");
}

}  // namespace
}  // namespace abical
