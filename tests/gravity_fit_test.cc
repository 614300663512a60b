#include "estimation/gravity_fit.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>
#include <Eigen/Dense>

#include "abical/ingest.h"
#include "abical/result.h"
#include "abical/simulate.h"
#include "test_support.h"
#include "util/stats.h"

namespace abical {
namespace {

// Noiseless recovery: the quadric and Ceres both work in double precision on
// well-conditioned 9-parameter problems.
constexpr double kNoiselessTol = 1e-9;
// The test's acceptance of an estimate against the truth, in reported sigma.
constexpr double kSigmas = 4.0;
// Per-sample noise and samples per still interval of the simulated tumbles
// (output units: the quartz-flex truth has scales near 1.25 per g).
constexpr double kSampleSigma = 1e-4;
constexpr int kSamples = 100;

// The truth in the instrument's own frame: the gauge holds mis_xy, mis_xz,
// mis_yz at 0.
Calibration GaugeTruth() {
  Calibration c = test::QuartzFlexTruth();
  for (ParamId id : GravityNormHeld()) c.Set(id, 0.0);
  return c;
}

Eigen::Vector3d RandomDirection(NormalRng& rng) {
  Eigen::Vector3d d(rng.Normal(), rng.Normal(), rng.Normal());
  return d.normalized();
}

// A direction uniformly distributed on the cap within `half_deg` of +z.
Eigen::Vector3d DirectionInCone(NormalRng& rng, double half_deg) {
  const double cz = 1.0 - rng.Uniform() * (1.0 - std::cos(half_deg * kDegToRad));
  const double az = 2.0 * kPi * rng.Uniform();
  const double sz = std::sqrt(1.0 - cz * cz);
  return Eigen::Vector3d(sz * std::cos(az), sz * std::sin(az), cz);
}

// Still intervals of a tumble through the given gravity directions, through
// the model (model.h), with the interval means' noise drawn from `rng`.
Dataset Tumble(const Calibration& truth, const std::vector<Eigen::Vector3d>& dirs, double sigma,
               double gravity_g, NormalRng& rng) {
  Dataset d;
  d.source = "tumble";
  for (size_t k = 0; k < dirs.size(); ++k) {
    PositionData p;
    p.label = std::to_string(k + 1);
    p.count = kSamples;
    const Eigen::Vector3d f = gravity_g * dirs[k];
    p.mean =
        TriadOutput(truth.bias.data(), truth.scale.data(), truth.mis.data(), truth.k2.data(), f);
    for (int i = 0; i < 3; ++i) p.mean[i] += sigma / std::sqrt(double(kSamples)) * rng.Normal();
    p.stddev.setConstant(sigma > 0.0 ? sigma : 1e-12);
    d.positions.push_back(p);
    d.total_samples += kSamples;
  }
  return d;
}

std::vector<Eigen::Vector3d> RandomDirections(int n, uint64_t seed) {
  NormalRng rng(seed);
  std::vector<Eigen::Vector3d> dirs;
  for (int k = 0; k < n; ++k) dirs.push_back(RandomDirection(rng));
  return dirs;
}

TEST(GravityFit, GaugeIsTheLowerTriangularK) {
  // u_x along x and u_y in the x-y plane: K = diag(scale) U is lower triangular.
  const Eigen::Matrix3d k = KFromCalibration(GaugeTruth());
  EXPECT_EQ(k(0, 1), 0.0);
  EXPECT_EQ(k(0, 2), 0.0);
  EXPECT_EQ(k(1, 2), 0.0);
  EXPECT_EQ(GravityNormEstimated().size() + GravityNormHeld().size(), 12u);
}

TEST(GravityFit, EllipsoidFitIsExactWithoutNoise) {
  const Calibration truth = GaugeTruth();
  NormalRng rng(11);
  const Dataset d = Tumble(truth, RandomDirections(12, 7), 0.0, 1.0, rng);
  std::vector<Eigen::Vector3d> means;
  for (const auto& p : d.positions) means.push_back(p.mean);
  auto c = EllipsoidFit(means, 1.0, "tumble");
  ASSERT_TRUE(c.ok()) << c.status().message();
  for (ParamId id : GravityNormEstimated())
    EXPECT_NEAR(c->Get(id), truth.Get(id), kNoiselessTol) << ParamName(id);
  for (ParamId id : GravityNormHeld()) EXPECT_EQ(c->Get(id), 0.0) << ParamName(id);
}

TEST(GravityFit, NoiselessTumbleRecoversTheTruth) {
  const Calibration truth = GaugeTruth();
  NormalRng rng(12);
  const Dataset d = Tumble(truth, RandomDirections(12, 8), 0.0, 1.0, rng);
  GravityFitOptions o;
  o.noise.sigma_floor = 1e-7;  // the noiseless intervals have no scatter
  auto r = FitGravityNorm(d, o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->model, "gravity_norm");
  EXPECT_EQ(r->estimated, GravityNormEstimated());
  EXPECT_EQ(r->held, GravityNormHeld());
  for (ParamId id : GravityNormEstimated())
    EXPECT_NEAR(r->calibration.Get(id), truth.Get(id), kNoiselessTol) << ParamName(id);
  bool says_held = false;
  for (const auto& w : r->warnings)
    says_held |= w.find("mis_xy, mis_xz and mis_yz") != std::string::npos;
  EXPECT_TRUE(says_held);
}

// Random tumbles of 12, 18 and 30 orientations: every observable parameter
// within 4 reported sigma, and the reported sigma agrees with the prediction.
class NoisyTumble : public ::testing::TestWithParam<int> {};

TEST_P(NoisyTumble, RecoversTheObservableParametersWithinFourSigma) {
  const int n = GetParam();
  const Calibration truth = GaugeTruth();
  NormalRng rng(100 + n);
  const Dataset d = Tumble(truth, RandomDirections(n, 200 + n), kSampleSigma, 1.0, rng);
  GravityFitOptions o;
  auto r = FitGravityNorm(d, o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->cov_estimated.rows(), 9);
  for (size_t a = 0; a < r->estimated.size(); ++a) {
    const ParamId id = r->estimated[a];
    const double s = r->Sigma(id);
    ASSERT_GT(s, 0.0) << ParamName(id);
    EXPECT_LE(std::abs(r->calibration.Get(id) - truth.Get(id)), kSigmas * s)
        << ParamName(id) << " with " << n << " orientations";
  }
  // Without a robust loss, Ceres' covariance is the inverse information matrix.
  EXPECT_LT(r->sigma_rel_diff, 1e-6);
  EXPECT_EQ(r->fit.dof, n - 9);
}

INSTANTIATE_TEST_SUITE_P(Orientations, NoisyTumble, ::testing::Values(12, 18, 30));

TEST(GravityFit, ReportedSigmaMatchesTheScatterOverRepeats) {
  // The normalised errors of bias_y and scale_z over repeats are N(0, 1):
  // their mean square is within 3 standard errors of 1 (sqrt(2/repeats)).
  constexpr int kRepeats = 200;
  const Calibration truth = GaugeTruth();
  const std::vector<Eigen::Vector3d> dirs = RandomDirections(18, 5);
  NormalRng rng(6);
  double ms_b = 0.0, ms_s = 0.0;
  for (int t = 0; t < kRepeats; ++t) {
    auto r = FitGravityNorm(Tumble(truth, dirs, kSampleSigma, 1.0, rng), GravityFitOptions());
    ASSERT_TRUE(r.ok()) << r.status().message();
    const double eb =
        (r->calibration.Get(pid::kBiasY) - truth.Get(pid::kBiasY)) / r->Sigma(pid::kBiasY);
    const double es =
        (r->calibration.Get(pid::kScaleZ) - truth.Get(pid::kScaleZ)) / r->Sigma(pid::kScaleZ);
    ms_b += eb * eb / kRepeats;
    ms_s += es * es / kRepeats;
  }
  const double tol = 3.0 * std::sqrt(2.0 / kRepeats);
  EXPECT_NEAR(ms_b, 1.0, tol);
  EXPECT_NEAR(ms_s, 1.0, tol);
}

TEST(GravityFit, RotatedTruthGivesTheSameTriadUpToTheGauge) {
  // A truth with all six misalignments: |f| only sees K up to a rotation,
  // so the fit finds the same K K^T and bias, with the three held at 0.
  const Calibration truth = test::QuartzFlexTruth();
  NormalRng rng(3);
  const Dataset d = Tumble(truth, RandomDirections(15, 4), 0.0, 1.0, rng);
  GravityFitOptions o;
  o.noise.sigma_floor = 1e-7;
  auto r = FitGravityNorm(d, o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const Eigen::Matrix3d kt = KFromCalibration(truth), ke = r->K;
  EXPECT_LT(((ke * ke.transpose()) - (kt * kt.transpose())).cwiseAbs().maxCoeff(), kNoiselessTol);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(r->calibration.bias[i], truth.bias[i], kNoiselessTol);
  for (ParamId id : GravityNormHeld()) EXPECT_EQ(r->calibration.Get(id), 0.0);
}

TEST(GravityFit, LocalGravityIsACommonScale) {
  // The same readings with local gravity given as 9.81744 m/s^2: scales per
  // 9.80665 m/s^2, i.e. the scales per local g times 9.80665 / 9.81744.
  const Calibration truth = GaugeTruth();
  NormalRng rng(9);
  const Dataset d = Tumble(truth, RandomDirections(12, 10), 0.0, 1.0, rng);
  GravityFitOptions o;
  o.noise.sigma_floor = 1e-7;
  auto per_local = FitGravityNorm(d, o);
  o.gravity.local = 9.81744;
  o.gravity.unit = "m/s2";
  auto per_standard = FitGravityNorm(d, o);
  ASSERT_TRUE(per_local.ok() && per_standard.ok());
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(per_standard->calibration.scale[i],
                per_local->calibration.scale[i] * kStandardGravityMs2 / 9.81744, kNoiselessTol);
    EXPECT_NEAR(per_standard->calibration.bias[i], per_local->calibration.bias[i], kNoiselessTol);
  }
}

TEST(GravityFit, RobustLossKeepsAKnockedIntervalOut) {
  // One of 30 intervals knocked by 200 sigma of its mean: plain least squares
  // flags it, the Cauchy loss keeps the estimates within 4 sigma of the
  // truth. (With 18, 9 parameters give each interval a leverage near 0.5: the
  // fit bends to the outlier and no loss can tell it apart.)
  const Calibration truth = GaugeTruth();
  NormalRng rng(31);
  Dataset d = Tumble(truth, RandomDirections(30, 32), kSampleSigma, 1.0, rng);
  d.positions[5].mean *= 1.0 + 200.0 * kSampleSigma / std::sqrt(double(kSamples));
  auto plain = FitGravityNorm(d, GravityFitOptions());
  ASSERT_TRUE(plain.ok()) << plain.status().message();
  EXPECT_TRUE(plain->residuals[5].outlier);
  GravityFitOptions o;
  o.robust.loss = "cauchy";
  auto robust = FitGravityNorm(d, o);
  ASSERT_TRUE(robust.ok()) << robust.status().message();
  for (ParamId id : GravityNormEstimated())
    EXPECT_LE(std::abs(robust->calibration.Get(id) - truth.Get(id)), kSigmas * robust->Sigma(id))
        << ParamName(id);
}

TEST(GravityFit, SingleSampleIntervalsTakeSigmaFromTheResiduals) {
  // Averaged means only (one row each): sigma comes from the residuals.
  const Calibration truth = GaugeTruth();
  NormalRng rng(41);
  Dataset d = Tumble(truth, RandomDirections(30, 42), kSampleSigma, 1.0, rng);
  for (auto& p : d.positions) {
    p.count = 1;
    p.stddev.setZero();
  }
  auto r = FitGravityNorm(d, GravityFitOptions());
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->fit.sigma_source, "residuals");
  for (ParamId id : GravityNormEstimated())
    EXPECT_LE(std::abs(r->calibration.Get(id) - truth.Get(id)), kSigmas * r->Sigma(id))
        << ParamName(id);
  // The residual-based sigma is that of the means (kSampleSigma / sqrt(kSamples)) to
  // within the chi-square scatter of 21 dof (+-40% at 3 standard errors).
  constexpr double kResidualSigmaTol = 0.4;
  auto scatter = FitGravityNorm(Tumble(truth, RandomDirections(30, 42), kSampleSigma, 1.0, rng),
                                GravityFitOptions());
  ASSERT_TRUE(scatter.ok());
  EXPECT_NEAR(r->Sigma(pid::kScaleX) / scatter->Sigma(pid::kScaleX), 1.0, kResidualSigmaTol);
}

TEST(GravityFit, FewerThanNineIntervalsIsAnObservabilityError) {
  NormalRng rng(1);
  const Dataset d = Tumble(GaugeTruth(), RandomDirections(8, 2), kSampleSigma, 1.0, rng);
  auto r = FitGravityNorm(d, GravityFitOptions());
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kUnobservable);
  EXPECT_NE(r.status().message().find("8 still intervals"), std::string::npos)
      << r.status().message();
  EXPECT_NE(r.status().message().find("at least 9"), std::string::npos) << r.status().message();
}

TEST(GravityFit, OrientationsWithinAConeAreAnObservabilityError) {
  NormalRng dir_rng(21), rng(22);
  std::vector<Eigen::Vector3d> dirs;
  for (int k = 0; k < 18; ++k) dirs.push_back(DirectionInCone(dir_rng, 30.0));
  auto r = FitGravityNorm(Tumble(GaugeTruth(), dirs, kSampleSigma, 1.0, rng), GravityFitOptions());
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kUnobservable);
  EXPECT_NE(r.status().message().find("lie within"), std::string::npos) << r.status().message();
  EXPECT_NE(r.status().message().find("cannot separate"), std::string::npos)
      << r.status().message();
}

TEST(GravityFit, TurnsAboutOneAxisAreAnObservabilityError) {
  // Gravity directions on one great circle: a second quadric (the plane)
  // passes through every reading.
  std::vector<Eigen::Vector3d> dirs;
  for (int k = 0; k < 12; ++k)
    dirs.push_back(Eigen::Vector3d(std::cos(0.5 * k), std::sin(0.5 * k), 0.0));
  NormalRng rng(5);
  auto r = FitGravityNorm(Tumble(GaugeTruth(), dirs, 0.0, 1.0, rng), GravityFitOptions());
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kUnobservable);
}

TEST(ImuTkText, ReadsTimeAndThreeAxes) {
  test::TempDir dir;
  test::WriteText(dir.File("log.txt"),
                  "   2.98e-02   3.3108e+04   3.3329e+04   3.6429e+04\n"
                  "\n# comment\n"
                  "\t3.98e-02 33096 33336 36437\r\n");
  std::vector<std::array<double, 5>> rows;
  std::vector<long> lines;
  Status s = ReadImuTkText(dir.File("log.txt"), [&](const CsvRow& r) {
    rows.push_back({r.values[0], r.values[1], r.values[2], r.values[3], r.values[4]});
    lines.push_back(r.line);
    return Status::Ok();
  });
  ASSERT_TRUE(s.ok()) << s.message();
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0][1], 33108.0);
  EXPECT_EQ(rows[1][3], 36437.0);
  EXPECT_TRUE(std::isnan(rows[1][4]));
  EXPECT_EQ(lines[1], 4);
  auto fmt = SniffLogFormat(dir.File("log.txt"));
  ASSERT_TRUE(fmt.ok());
  EXPECT_EQ(*fmt, "imu_tk");
}

TEST(ImuTkText, BadFieldNamesFileLineAndColumn) {
  test::TempDir dir;
  test::WriteText(dir.File("log.txt"), "0.1 1 2 3\n0.2 1 x2 3\n");
  Status s = ReadImuTkText(dir.File("log.txt"), [](const CsvRow&) { return Status::Ok(); });
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.code(), StatusCode::kInvalidInput);
  EXPECT_NE(s.message().find("log.txt:2:7:"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("'x2'"), std::string::npos) << s.message();
  test::WriteText(dir.File("short.txt"), "0.1 1 2\n");
  s = ReadImuTkText(dir.File("short.txt"), [](const CsvRow&) { return Status::Ok(); });
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("short.txt:1: 3 fields"), std::string::npos) << s.message();
}

// A continuous tumble log: the scheme's (tilt, rotary) reach any direction,
// f = (sin r cos t, cos r cos t, -sin t).
Scheme TumbleScheme(const std::vector<Eigen::Vector3d>& dirs) {
  Scheme s;
  s.name = "tumble";
  for (const auto& d : dirs)
    s.positions.push_back({-std::asin(d.z()) / kDegToRad, std::atan2(d.x(), d.y()) / kDegToRad});
  return s;
}

TEST(GravityFitCli, CalibratesAContinuousTumbleLog) {
  test::TempDir dir;
  const Calibration truth = GaugeTruth();
  ContinuousSimulationOptions so;
  so.sigma = 2e-4;
  so.dwell_s = 5.0;
  so.seed = 4;
  Status s =
      WriteContinuousCsv(dir.File("tumble.csv"), truth, TumbleScheme(RandomDirections(14, 3)), so);
  ASSERT_TRUE(s.ok()) << s.message();
  test::WriteText(dir.File("c.yaml"), "sensor: {output_unit: mA, nominal_scale: 1.25}\n");
  auto run = test::RunCli("calibrate " + dir.File("c.yaml") + " " + dir.File("tumble.csv") +
                          " --orientation unknown -o " + dir.File("r.yaml"));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  auto r = LoadResultFile(dir.File("r.yaml"));
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->model, "gravity_norm");
  EXPECT_EQ(r->fit.positions, 14);
  EXPECT_EQ(r->held, GravityNormHeld());
  for (ParamId id : GravityNormEstimated())
    EXPECT_LE(std::abs(r->calibration.Get(id) - truth.Get(id)), kSigmas * r->Sigma(id))
        << ParamName(id);
}

TEST(GravityFitCli, RefusesTooFewIntervalsWithExitCodeTwoAndNoOutput) {
  test::TempDir dir;
  ContinuousSimulationOptions so;
  so.dwell_s = 5.0;
  ASSERT_TRUE(
      WriteContinuousCsv(dir.File("t.csv"), GaugeTruth(), TumbleScheme(RandomDirections(6, 3)), so)
          .ok());
  test::WriteText(dir.File("c.yaml"), "");
  auto run = test::RunCli("calibrate " + dir.File("c.yaml") + " " + dir.File("t.csv") +
                          " --orientation unknown -o " + dir.File("r.yaml"));
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.err.find("6 still intervals"), std::string::npos) << run.err;
  EXPECT_FALSE(test::FileExists(dir.File("r.yaml")));
}

// imu_tk's published log (../shared/peers/imu_tk): what can honestly be
// checked without its truth. The intervals found, a converged fit whose
// per-sample |a| - g is at the level of the sensor's noise, scales of the
// Xsens' magnitude, and the fit's own sigma small against the estimates.
TEST(ImuTkLog, CalibratesThePublishedXsensLog) {
  const std::string path = test::SharedDir() + "/peers/imu_tk/xsens_acc.mat";
  if (!test::FileExists(path)) GTEST_SKIP() << path << " is absent";
  StaticDetectOptions so;
  Scheme scheme;
  auto det = DetectStaticIntervals(
      path, so, [&](const CsvRowFn& fn, CsvHeaderInfo*) { return ReadImuTkText(path, fn); },
      &scheme);
  ASSERT_TRUE(det.ok()) << det.status().message();
  // The used intervals only (the rejected still runs follow them).
  det->intervals.resize(det->data.positions.size());
  const int n = static_cast<int>(det->intervals.size());
  // imu_tk finds 38 (its init period included); ours must find a tumble's worth.
  EXPECT_GE(n, 30);
  EXPECT_LE(n, 45);
  GravityFitOptions o;
  o.gravity.local = 9.81744;  // the authors' local gravity
  o.gravity.unit = "m/s2";
  o.output_unit = "counts";
  auto r = FitGravityNorm(det->data, o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  // Without a truth, the data's own check: each axis is pointed near up and
  // down by some interval, so half the range of the still means is its scale
  // (times the local g, 1.0011 standard g) to within the tumble's tilt.
  constexpr double kHalfRangeTol = 0.05;  // cos(18 deg): hand-placed orientations
  for (int i = 0; i < 3; ++i) {
    double lo = 1e300, hi = -1e300;
    for (const auto& p : det->data.positions) {
      lo = std::min(lo, p.mean[i]);
      hi = std::max(hi, p.mean[i]);
    }
    const double half_range = 0.5 * (hi - lo) / (9.81744 / kStandardGravityMs2);
    EXPECT_NEAR(r->calibration.scale[i] / half_range, 1.0, kHalfRangeTol) << "axis " << i;
    // The bias is the ellipsoid's centre: inside the range of the readings.
    EXPECT_GT(r->calibration.bias[i], lo);
    EXPECT_LT(r->calibration.bias[i], hi);
  }
  // Every averaged sample, and (imu_tk's choice) the first 100 of each interval.
  constexpr long kImuTkSamplesPerInterval = 100;
  std::vector<Eigen::Vector3d> used, first100;
  size_t k = 0;
  Status s = ReadImuTkText(path, [&](const CsvRow& row) {
    while (k < det->intervals.size() && row.line > det->intervals[k].last_line) ++k;
    if (k < det->intervals.size() && row.line >= det->intervals[k].first_line) {
      used.emplace_back(row.values[1], row.values[2], row.values[3]);
      if (row.line < det->intervals[k].first_line + kImuTkSamplesPerInterval)
        first100.push_back(used.back());
    }
    return Status::Ok();
  });
  ASSERT_TRUE(s.ok()) << s.message();
  const NormCheck check = CheckGravityNorm(r->calibration, used, o.gravity);
  // imu_tk reaches an RMS of 0.00795 m/s^2 (max 0.031) on 3,800 samples: the
  // sensor's noise. Ours, on every still sample, must be of that order.
  EXPECT_LT(check.rms_ms2, 0.02);
  std::vector<Eigen::Vector3d> means;
  for (const auto& p : det->data.positions) means.push_back(p.mean);
  const NormCheck per_interval = CheckGravityNorm(r->calibration, means, o.gravity);
  const NormCheck like_imu_tk = CheckGravityNorm(r->calibration, first100, o.gravity);
  std::printf(
      "imu_tk log, first %ld samples of each interval: %ld samples, |a| - g RMS %.5f "
      "m/s^2, max %.4f m/s^2\n",
      kImuTkSamplesPerInterval, like_imu_tk.samples, like_imu_tk.rms_ms2, like_imu_tk.max_abs_ms2);
  std::printf(
      "imu_tk log: %d still intervals, %ld samples, |a| - g RMS %.5f m/s^2, max %.4f "
      "m/s^2; interval means: RMS %.5f m/s^2, max %.4f m/s^2; scales %.2f %.2f %.2f "
      "counts per 9.80665 m/s^2\n",
      n, check.samples, check.rms_ms2, check.max_abs_ms2, per_interval.rms_ms2,
      per_interval.max_abs_ms2, r->calibration.scale[0], r->calibration.scale[1],
      r->calibration.scale[2]);
}

}  // namespace
}  // namespace abical
