// The noise-term GLS fit converges on short logs (issue 26 class 4): white
// logs of 4000 samples at 100 Hz over many seeds, and a non-converged fit
// written to the noise file and refused by design and calibrate.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "abical/noise.h"
#include "test_support.h"

namespace abical {
namespace {

AllanAnalysis AnalyzeWhite(long n, double tau0, uint64_t seed) {
  AxisNoise truth;
  truth.white = {true, 1.0, 0.0};
  std::vector<double> y[3];
  for (int k = 0; k < 3; ++k) y[k] = SimulateNoise(truth, tau0, n, seed * 3 + k);
  AllanAccumulator acc;
  for (long i = 0; i < n; ++i) {
    const double v[3] = {y[0][i], y[1][i], y[2][i]};
    acc.Add(v);
  }
  return AnalyzeAllan(acc, tau0, AllanOptions{});
}

// 50 seeds x 3 axes of 4000 white samples at 100 Hz (N = 1): every axis's
// fit converges, N is present, and (N - 1) / sigma has a spread near 1 (the
// sigma is neither the unweighted start's, ~12x too wide, nor optimistic).
TEST(NoiseFitConverges, ShortWhiteLogsOverFiftySeeds) {
  std::vector<double> z;
  for (uint64_t seed = 0; seed < 50; ++seed) {
    const AllanAnalysis a = AnalyzeWhite(4000, 0.01, 2600 + seed);
    for (int k = 0; k < 3; ++k) {
      const AxisNoise& f = a.axis[k];
      EXPECT_TRUE(f.converged) << "seed " << seed << " axis " << k << ": " << f.fit_failure;
      ASSERT_TRUE(f.white.present) << "seed " << seed << " axis " << k;
      z.push_back((f.white.value - 1.0) / f.white.sigma);
      EXPECT_LT(std::abs(z.back()), 4.0) << "seed " << seed << " axis " << k;
    }
  }
  double mean = 0, sd = 0;
  for (double v : z) mean += v / z.size();
  for (double v : z) sd += (v - mean) * (v - mean) / (z.size() - 1);
  sd = std::sqrt(sd);
  std::printf("N: z mean %+.3f sd %.3f over %zu axes\n", mean, sd, z.size());
  // The mean: -0.27 measured (3 standard errors: the GLS's weights come from
  // the estimate itself, a known small downward bias of ~0.3 % in N here).
  EXPECT_LT(std::abs(mean), 0.4);
  EXPECT_GT(sd, 0.8);
  EXPECT_LT(sd, 1.2);
}

// A fit that did not converge is written so (fit.converged: false with the
// reason) and the file reads back refused, naming the axis.
TEST(NoiseFitConverges, ANonConvergedFitIsWrittenSoAndRefusedOnRead) {
  AllanAnalysis a = AnalyzeWhite(4000, 0.01, 7);
  ASSERT_TRUE(a.axis[1].converged);
  EXPECT_NE(AllanToYaml(a).find("fit: {method: gls, converged: true, chi2: "), std::string::npos);
  ASSERT_TRUE(ParseNoiseModelYaml(AllanToYaml(a), "n.yaml").ok());
  a.axis[1].converged = false;
  a.axis[1].fit_failure = "the GLS iteration did not converge in 200 steps (last step 0.3 sigma)";
  const std::string text = AllanToYaml(a);
  EXPECT_NE(text.find("converged: false, reason: \"the GLS iteration did not converge"),
            std::string::npos)
      << text;
  auto parsed = ParseNoiseModelYaml(text, "n.yaml");
  ASSERT_FALSE(parsed.ok());
  EXPECT_NE(parsed.status().message().find("n.yaml: noise.y: the noise fit did not converge"),
            std::string::npos)
      << parsed.status().message();
}

// design --noise and calibrate --noise refuse a file with a non-converged
// term: exit 2, the message names the file and the axis, no output.
TEST(NoiseFitConverges, DesignAndCalibrateRefuseANonConvergedTerm) {
  test::TempDir dir;
  const std::string config = test::SourceDir() + "/configs/eight_position.yaml";
  const std::string data = test::SourceDir() + "/datasets/abi_eight.csv";
  const std::string ok =
      "{white: {value: 1.0e-5, sigma: 1.0e-7}, fit: {method: gls, converged: true}}";
  const std::string bad =
      "{white: {value: 1.0e-5, sigma: 1.2e-6}, fit: {method: gls, converged: false, reason: "
      "\"the GLS iteration did not converge in 200 steps (last step 0.3 sigma)\"}}";
  const std::string model = dir.File("noise.yaml");
  test::WriteText(model,
                  "abical_noise: 1\nnoise:\n  x: " + ok + "\n  y: " + ok + "\n  z: " + bad + "\n");
  const std::string says = model + ": noise.z: the noise fit did not converge";
  const std::string out = dir.File("out.yaml");
  auto d = test::RunCli("design --scheme eight --noise " + model +
                        " --target bias:5ug --move-s 10 -o " + out);
  EXPECT_EQ(d.exit_code, 2) << d.out << d.err;
  EXPECT_NE(d.err.find(says), std::string::npos) << d.err;
  EXPECT_FALSE(test::FileExists(out));
  auto k = test::RunCli("calibrate " + config + " " + data + " --noise " + model + " -o " + out);
  EXPECT_EQ(k.exit_code, 2) << k.out << k.err;
  EXPECT_NE(k.err.find(says), std::string::npos) << k.err;
  EXPECT_FALSE(test::FileExists(out));
  // The same file with the term converged is taken.
  test::WriteText(model, "noise:\n  x: " + ok + "\n  y: " + ok + "\n  z: " + ok + "\n");
  auto g = test::RunCli("calibrate " + config + " " + data + " --noise " + model + " -o " + out);
  EXPECT_EQ(g.exit_code, 0) << g.out << g.err;
}

}  // namespace
}  // namespace abical
