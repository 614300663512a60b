// The simulator (simulate.h): reproducible files, the truth YAML, and the
// simulate -> calibrate loop through the command line.
#include "abical/simulate.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "abical/ingest.h"
#include "abical/result.h"
#include "test_support.h"

namespace abical {
namespace {

TEST(Simulate, SameSeedSameBytesDifferentSeedDifferentData) {
  SimulationOptions o;
  o.samples_per_position = 20;
  o.sigma = 2e-6;
  o.angle_sigma_arcsec = 1.0;
  o.seed = 42;
  const Calibration truth = test::QuartzFlexTruth();
  const std::string a = SimulateCsv(truth, EightPositionScheme(), o);
  EXPECT_EQ(a, SimulateCsv(truth, EightPositionScheme(), o));
  o.seed = 43;
  const std::string b = SimulateCsv(truth, EightPositionScheme(), o);
  EXPECT_NE(a, b);
  // Same header and the same commanded angles: only the readings differ.
  EXPECT_EQ(a.substr(0, a.find('\n')), "position,tilt_deg,rotary_deg,time_s,vx,vy,vz");
}

TEST(Simulate, CsvAndDatasetAgree) {
  SimulationOptions o;
  o.samples_per_position = 30;
  o.sigma = 2e-6;
  o.seed = 5;
  const Calibration truth = test::QuartzFlexTruth();
  auto parsed = ParseDatasetCsv(SimulateCsv(truth, TwelvePositionScheme(), o), "sim.csv");
  ASSERT_TRUE(parsed.ok()) << parsed.status().message();
  const Dataset direct = SimulateDataset(truth, TwelvePositionScheme(), o);
  ASSERT_EQ(parsed->positions.size(), direct.positions.size());
  for (size_t k = 0; k < direct.positions.size(); ++k) {
    EXPECT_EQ(parsed->positions[k].label, direct.positions[k].label);
    EXPECT_EQ(parsed->positions[k].count, 30);
    // %.17g text round-trips exactly: the same numbers, to summation order.
    EXPECT_LT((parsed->positions[k].mean - direct.positions[k].mean).norm(), 1e-15);
  }
}

TEST(Simulate, NoiselessOutputIsTheForwardModel) {
  Calibration truth = test::QuartzFlexTruth();
  truth.k2 = {1e-4, -2e-4, 3e-4};
  truth.table = {2e-5, -1e-5, 3e-5};
  SimulationOptions o;
  o.samples_per_position = 1;
  o.sigma = 0.0;
  const Scheme s = EightPositionScheme();
  const Dataset d = SimulateDataset(truth, s, o);
  for (size_t k = 0; k < s.positions.size(); ++k) {
    const Eigen::Vector3d v =
        PredictOutput(truth, s.positions[k].tilt_deg, s.positions[k].rotary_deg);
    EXPECT_LT((d.positions[k].mean - v).norm(), 1e-15);
  }
}

// SimulateDatasetStatistics draws each position's mean and scatter from
// their sampling distribution. Both simulators, over 3,000 seeds of the eight
// positions (72,000 values per statistic), against the theory for white
// Gaussian noise: z = (mean - clean) / (sigma / sqrt(n)) is N(0, 1); q = s^2 /
// sigma^2 is chi-square(k) / k with k = n - 1, noncentral with lambda =
// drift^2 sum (t_j - t_mid)^2 / sigma^2 when the bias drifts within the dwell
// (mean 1 + lambda / k, variance 2 (k + 2 lambda) / k^2), independent of z.
// Each check at 4.5 standard errors of its estimate; n = 2 exercises the
// shape-below-one branch of the chi-square draw.
void ExpectWhiteNoiseStatistics(bool from_samples, int n, double drift) {
  SCOPED_TRACE(std::string(from_samples ? "SimulateDataset" : "SimulateDatasetStatistics") +
               ", n = " + std::to_string(n) + ", drift " + std::to_string(drift));
  Calibration truth = test::QuartzFlexTruth();
  truth.drift = {drift, -drift, drift};
  const Scheme scheme = EightPositionScheme();
  SimulationOptions o;
  o.samples_per_position = n;
  o.sigma = 3e-5;
  const double rate = o.sample_rate_hz;
  const double t_ref = 0.5 * (8.0 * n - 1.0) / rate;
  std::vector<Eigen::Vector3d> clean;
  for (size_t k = 0; k < scheme.positions.size(); ++k) {
    const Position& p = scheme.positions[k];
    const double t_mid = (static_cast<double>(k) * n + 0.5 * (n - 1)) / rate;
    clean.push_back(PredictOutput(truth, p.tilt_deg, p.rotary_deg) +
                    Eigen::Vector3d(truth.drift[0], truth.drift[1], truth.drift[2]) *
                        (t_mid - t_ref));
  }
  double sz = 0, szz = 0, sq = 0, sqq = 0, szq = 0;
  long count = 0;
  for (uint64_t seed = 1; seed <= 3000; ++seed) {
    o.seed = seed;
    const Dataset d = from_samples ? SimulateDataset(truth, scheme, o)
                                   : SimulateDatasetStatistics(truth, scheme, o);
    ASSERT_EQ(d.positions.size(), scheme.positions.size());
    for (size_t k = 0; k < d.positions.size(); ++k) {
      ASSERT_EQ(d.positions[k].count, n);
      ASSERT_NEAR(d.positions[k].time_first_s, static_cast<double>(k) * n / rate, 1e-12);
      for (int i = 0; i < 3; ++i) {
        const double z = (d.positions[k].mean[i] - clean[k][i]) / (o.sigma / std::sqrt(n));
        const double q = std::pow(d.positions[k].stddev[i] / o.sigma, 2);
        sz += z, szz += z * z, sq += q, sqq += q * q, szq += z * q;
        ++count;
      }
    }
  }
  const double m = static_cast<double>(count);
  const double k = n - 1;
  const double lambda =
      drift * drift * (std::pow(n, 3) - n) / 12.0 / (rate * rate) / (o.sigma * o.sigma);
  const double mean_z = sz / m, var_z = szz / m - mean_z * mean_z;
  const double mean_q = sq / m, var_q = sqq / m - mean_q * mean_q;
  const double cov_zq = szq / m - mean_z * mean_q;
  // Cumulants of noncentral chi-square(k, lambda), scaled by 1 / k.
  const double k2 = 2.0 * (k + 2.0 * lambda) / (k * k);
  const double k4 = 48.0 * (k + 4.0 * lambda) / std::pow(k, 4);
  EXPECT_NEAR(mean_z, 0.0, 4.5 / std::sqrt(m));
  EXPECT_NEAR(var_z, 1.0, 4.5 * std::sqrt(2.0 / m));
  EXPECT_NEAR(mean_q, 1.0 + lambda / k, 4.5 * std::sqrt(k2 / m));
  EXPECT_NEAR(var_q, k2, 4.5 * std::sqrt((k4 + 2.0 * k2 * k2) / m));
  EXPECT_NEAR(cov_zq, 0.0, 4.5 * std::sqrt(k2 / m));
}

TEST(Simulate, StatisticsDrawHasTheDistributionOfTheSamples) {
  for (int n : {2, 10, 100}) {
    for (double drift : {0.0, 4.7e-4}) {
      ExpectWhiteNoiseStatistics(true, n, drift);
      ExpectWhiteNoiseStatistics(false, n, drift);
    }
  }
}

TEST(Simulate, StatisticsDrawIsReproducibleAndExactWithoutNoise) {
  const Calibration truth = test::QuartzFlexTruth();
  SimulationOptions o;
  o.seed = 9;
  const Dataset a = SimulateDatasetStatistics(truth, TwelvePositionScheme(), o);
  const Dataset b = SimulateDatasetStatistics(truth, TwelvePositionScheme(), o);
  ASSERT_EQ(a.positions.size(), 12u);
  for (size_t k = 0; k < 12; ++k) {
    EXPECT_EQ(a.positions[k].mean, b.positions[k].mean);
    EXPECT_EQ(a.positions[k].stddev, b.positions[k].stddev);
  }
  o.sigma = 0.0;
  const Dataset exact = SimulateDatasetStatistics(truth, TwelvePositionScheme(), o);
  const Dataset samples = SimulateDataset(truth, TwelvePositionScheme(), o);
  for (size_t k = 0; k < 12; ++k) {
    EXPECT_LT((exact.positions[k].mean - samples.positions[k].mean).norm(), 1e-15);
    EXPECT_EQ(exact.positions[k].stddev, Eigen::Vector3d::Zero());
    EXPECT_EQ(exact.total_samples, samples.total_samples);
  }
}

TEST(SimulateTruth, MissingNamesDefaultAndBadOnesAreRefused) {
  auto t = ParseTruthYaml("bias_x: 0.002\nscale_y: 1.3\nmis_xz: 1e-4\ntilt_axis_level: 2e-5\n",
                          "t.yaml");
  ASSERT_TRUE(t.ok()) << t.status().message();
  EXPECT_EQ(t->bias[0], 0.002);
  EXPECT_EQ(t->bias[1], 0.0);
  EXPECT_EQ(t->scale[0], 1.0);
  EXPECT_EQ(t->scale[1], 1.3);
  EXPECT_EQ(t->mis[1], 1e-4);
  EXPECT_EQ(t->table[1], 2e-5);
  EXPECT_EQ(t->k2[2], 0.0);
  // The written form reads back to the same numbers.
  auto back = ParseTruthYaml(TruthToYaml(*t), "back.yaml");
  ASSERT_TRUE(back.ok());
  for (ParamId id : AllParams()) EXPECT_EQ(back->Get(id), t->Get(id)) << ParamName(id);

  auto bad = ParseTruthYaml("bias_w: 1\nscale_x: abc\nscale_y: 0\n", "bad.yaml");
  ASSERT_FALSE(bad.ok());
  for (const char* s : {"bad.yaml:1", "bias_w", "bad.yaml:2", "scale_x", "scale_y must not be 0"}) {
    EXPECT_NE(bad.status().message().find(s), std::string::npos) << bad.status().message();
  }
}

const char kTruth[] =
    "bias_x: 2.1e-3\nbias_y: -1.4e-3\nbias_z: 0.8e-3\n"
    "scale_x: 1.2504\nscale_y: 1.2487\nscale_z: 1.2519\n"
    "mis_xy: 1.2e-4\nmis_xz: -1.9e-4\nmis_yx: 8.7e-5\nmis_yz: 1.6e-4\nmis_zx: -1.3e-4\nmis_zy: "
    "5.8e-5\n";

TEST(SimulateCli, SameSeedSameFileAndNeverOverAnInput) {
  test::TempDir dir;
  test::WriteText(dir.File("truth.yaml"), kTruth);
  const std::string base = "simulate --truth '" + dir.File("truth.yaml") +
                           "' --scheme eight --samples 50 --sigma 2e-6 --angle-sigma-arcsec 0.5 ";
  ASSERT_EQ(test::RunCli(base + "--seed 7 -o '" + dir.File("a.csv") + "'").exit_code, 0);
  ASSERT_EQ(test::RunCli(base + "--seed 7 -o '" + dir.File("b.csv") + "'").exit_code, 0);
  ASSERT_EQ(test::RunCli(base + "--seed 8 -o '" + dir.File("c.csv") + "'").exit_code, 0);
  const std::string a = test::ReadText(dir.File("a.csv"));
  EXPECT_EQ(a.size(), test::ReadText(dir.File("b.csv")).size());
  EXPECT_TRUE(a == test::ReadText(dir.File("b.csv")));
  EXPECT_FALSE(a == test::ReadText(dir.File("c.csv")));
  // -o over the truth file is refused and the truth is untouched.
  const test::CliRun r = test::RunCli(base + "--seed 7 -o '" + dir.File("truth.yaml") + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(test::ReadText(dir.File("truth.yaml")), kTruth);
  // Missing required flags are usage errors.
  EXPECT_EQ(test::RunCli("simulate --truth '" + dir.File("truth.yaml") + "' -o x.csv").exit_code,
            2);
}

// simulate -> calibrate, with both models: the result file's parameters lie
// within 4 sigma of the truth, and the full model (a reparameterisation of
// the linear one here) agrees with the linear fit.
TEST(SimulateCli, SimulateThenCalibrateRecoversTheTruth) {
  test::TempDir dir;
  test::WriteText(dir.File("truth.yaml"), kTruth);
  auto truth = ParseTruthYaml(kTruth, "truth");
  ASSERT_TRUE(truth.ok());
  for (const char* scheme : {"eight", "twelve"}) {
    const test::CliRun sim =
        test::RunCli("simulate --truth '" + dir.File("truth.yaml") + "' --scheme " + scheme +
                     " --samples 200 --sigma 2e-6 --seed 3 -o '" + dir.File("d.csv") + "'");
    ASSERT_EQ(sim.exit_code, 0) << sim.err;
    CalibrationResult results[2];
    int m = 0;
    for (const char* model : {"linear", "full"}) {
      const std::string out = dir.File(std::string(model) + ".yaml");
      const test::CliRun cal =
          test::RunCli("calibrate '" + test::SourceDir() + "/configs/eight_position.yaml' '" +
                       dir.File("d.csv") + "' --model " + model + " -o '" + out + "'");
      ASSERT_EQ(cal.exit_code, 0) << cal.err;
      auto r = LoadResultFile(out);
      ASSERT_TRUE(r.ok()) << r.status().message();
      EXPECT_EQ(r->model, model);
      for (ParamId id : TriadLinearParams()) {
        ASSERT_GT(r->Sigma(id), 0.0) << ParamName(id);
        EXPECT_LT(std::abs(r->calibration.Get(id) - truth->Get(id)), 4.0 * r->Sigma(id))
            << scheme << " " << model << " " << ParamName(id);
      }
      results[m++] = *r;
    }
    for (ParamId id : TriadLinearParams()) {
      // The two models minimise the same cost: their optima agree far
      // inside the statistical error.
      EXPECT_NEAR(results[0].calibration.Get(id), results[1].calibration.Get(id),
                  1e-3 * results[0].Sigma(id))
          << scheme << " " << ParamName(id);
      EXPECT_NEAR(results[0].Sigma(id), results[1].Sigma(id), 1e-3 * results[0].Sigma(id))
          << scheme << " " << ParamName(id);
    }
  }
}

}  // namespace
}  // namespace abical
