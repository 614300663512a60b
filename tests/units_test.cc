// People's units (units.h) against hand-computed values for every output
// unit, the gravity-norm fit in m/s2 (readings in m/s2, people's units
// sensible), and the fitted gravity direction a tumble interval stores and
// prints instead of commanded angles it does not have.
#include "abical/model.h"
#include "abical/result.h"

#include <cmath>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Dense>

#include "abical/design.h"
#include "abical/qa.h"
#include "abical/report.h"
#include "abical/simulate.h"
#include "estimation/gravity_fit.h"
#include "test_support.h"
#include "util/stats.h"

namespace abical {
namespace {

// Hand-computed conversions are exact to a few ulps of the values involved.
constexpr double kExact = 1e-9;
// Acceptance of an estimate against the truth, in its own sigma.
constexpr double kSigmas = 4.0;

// One output unit's hand-computed case: a scale (units per g), a bias that
// reads as `bias_ug`, a scale `ppm` off the nominal, k2 reading as 10 ug/g^2.
struct UnitCase {
  const char* unit;
  double nominal;  // output units per g
  double bias_ug;
  double ppm;
};

// gtest prints the parameter in test names (ctest lists them): the unit.
void PrintTo(const UnitCase& u, std::ostream* os) { *os << u.unit; }

class PeopleUnitsPerOutputUnit : public ::testing::TestWithParam<UnitCase> {};

TEST_P(PeopleUnitsPerOutputUnit, MatchTheHandComputedValues) {
  const UnitCase u = GetParam();
  const double scale = u.nominal * (1.0 + u.ppm * 1e-6);
  Calibration c;
  c.scale = {scale, scale, scale};
  c.bias[0] = u.bias_ug * 1e-6 * scale;  // bias/scale in g
  c.k2[1] = 10e-6 * scale;               // 10 ug/g^2
  c.mis[2] = 1e-5;                       // mis_yx, rad
  c.table[1] = -2e-5;                    // tilt_axis_level, rad

  EXPECT_EQ(FileUnit(pid::kBiasX, u.unit), std::string(u.unit));
  EXPECT_EQ(FileUnit(pid::kScaleY, u.unit), std::string(u.unit) + "/g");
  EXPECT_EQ(FileUnit(pid::kK2Z, u.unit), std::string(u.unit) + "/g^2");
  EXPECT_EQ(FileUnit(pid::kMisYX, u.unit), "rad");
  EXPECT_EQ(FileUnit(pid::kTiltAxisLevel, u.unit), "rad");

  const double sigma_file = 1e-6 * scale;  // 1 ug of bias
  const PeopleValue b =
      PeopleValueOf(pid::kBiasX, c.bias[0], sigma_file, AxisScaleOf(pid::kBiasX, c), u.nominal);
  EXPECT_NEAR(b.value, u.bias_ug, kExact * std::abs(u.bias_ug));
  EXPECT_NEAR(b.sigma, 1.0, kExact);
  EXPECT_STREQ(b.unit, "ug");

  const PeopleValue s =
      PeopleValueOf(pid::kScaleX, scale, 1e-6 * u.nominal, AxisScaleOf(pid::kScaleX, c), u.nominal);
  EXPECT_NEAR(s.value, u.ppm, 1e-6);
  EXPECT_NEAR(s.sigma, 1.0, kExact);
  EXPECT_STREQ(s.unit, "ppm");

  const PeopleValue k2 =
      PeopleValueOf(pid::kK2Y, c.k2[1], 0.0, AxisScaleOf(pid::kK2Y, c), u.nominal);
  EXPECT_NEAR(k2.value, 10.0, kExact);
  EXPECT_STREQ(k2.unit, "ug/g^2");

  // 1e-5 rad = 2.0626480624709636 arcsec (180 / pi * 3600 * 1e-5).
  const PeopleValue m = PeopleValueOf(pid::kMisYX, c.mis[2], 1e-6, 1.0, u.nominal);
  EXPECT_NEAR(m.value, 2.0626480624709636, kExact);
  EXPECT_NEAR(m.sigma, 0.20626480624709636, kExact);
  EXPECT_STREQ(m.unit, "arcsec");
  const PeopleValue t = PeopleValueOf(pid::kTiltAxisLevel, c.table[1], 0.0, 1.0, u.nominal);
  EXPECT_NEAR(t.value, -4.1252961249419272, kExact);

  // A change of 1 ppm of the nominal reads 1 ppm; 1 ug of bias reads 1 ug.
  EXPECT_NEAR(PeopleChangeOf(pid::kScaleZ, 1e-6 * u.nominal, 0.0, scale, u.nominal).value, 1.0,
              kExact);
  EXPECT_NEAR(PeopleChangeOf(pid::kBiasZ, 1e-6 * scale, 0.0, scale, u.nominal).value, 1.0, kExact);

  // The summary's and the report's conversion is this one.
  CalibrationResult r;
  r.calibration = c;
  r.output_unit = u.unit;
  r.nominal_scale = u.nominal;
  EXPECT_NEAR(ToPeopleUnits(r, pid::kBiasX).value, u.bias_ug, kExact * std::abs(u.bias_ug));
  EXPECT_NEAR(ToPeopleUnits(r, pid::kScaleX).value, u.ppm, 1e-6);
  EXPECT_NEAR(ToPeopleUnitsAt(r, pid::kScaleX, u.nominal * 1.001).value, 1000.0, 1e-6);
  // The design analysis converts at the nominal scale.
  EXPECT_NEAR(PeopleFactor(pid::kBiasX, u.nominal), 1e6 / u.nominal, kExact * 1e6 / u.nominal);
  EXPECT_NEAR(PeopleFactor(pid::kScaleX, u.nominal), 1e6 / u.nominal, kExact * 1e6 / u.nominal);
}

INSTANTIATE_TEST_SUITE_P(Units, PeopleUnitsPerOutputUnit,
                         ::testing::Values(UnitCase{"g", 1.0, 2100.0, 49.0},
                                           UnitCase{"mA", 1.25, -350.0, -120.0},
                                           UnitCase{"V", 2.5, 12000.0, 800.0},
                                           UnitCase{"counts", 16384.0, 7500.0, -3000.0},
                                           UnitCase{"m/s2", kStandardGravityMs2, 1500.0, 250.0}),
                         [](const ::testing::TestParamInfo<UnitCase>& i) {
                           std::string n = i.param.unit;
                           return n == "m/s2" ? std::string("ms2") : n;
                         });

// A reversed axis (negative scale) reads against -nominal: a larger magnitude
// is a positive ppm, and so is a more negative change.
TEST(PeopleUnits, ReversedAxisReadsAgainstMinusNominal) {
  const double nominal = 1.25, scale = -1.25 * (1.0 + 100e-6);
  EXPECT_NEAR(PeopleValueOf(pid::kScaleY, scale, 0.0, scale, nominal).value, 100.0, 1e-6);
  EXPECT_NEAR(PeopleChangeOf(pid::kScaleY, -1.25e-4, 0.0, scale, nominal).value, 100.0, 1e-6);
  EXPECT_NEAR(PeopleZeroOf(pid::kScaleY, scale, nominal), -1.25, 0.0);
  // A bias on a reversed axis reads as the acceleration it is: bias / scale.
  EXPECT_NEAR(PeopleValueOf(pid::kBiasY, 2.5e-3, 0.0, scale, nominal).value, 2.5e-3 / scale * 1e6,
              kExact);
}

TEST(PeopleUnits, FormatsAndLegend) {
  EXPECT_EQ(FormatPeopleNumber(2100.0), "+2100.000");
  EXPECT_EQ(FormatPeopleNumber(-0.0004), "-0.000");
  EXPECT_EQ(FormatPeopleSigma(0.8), "0.800");
  EXPECT_EQ(FormatValueSigma({2000.0, 0.8, "ug"}), "+2000.000 +- 0.800 ug");
  EXPECT_EQ(PeopleUnitsLegend("mA", 1.25),
            "bias for people: bias/scale in ug; scale: (scale/nominal - 1) in ppm against "
            "nominal 1.25 mA/g; angles in arcsec.");
}

TEST(PeopleUnits, ReadingUnitsFollowTheGravityUnit) {
  const ReadingUnits ms2 = ResolveReadingUnits("g", 1.0, "m/s2");
  EXPECT_EQ(ms2.output_unit, "m/s2");
  EXPECT_EQ(ms2.nominal_scale, kStandardGravityMs2);
  // Anything the user gave is kept.
  const ReadingUnits counts = ResolveReadingUnits("counts", 1.0, "m/s2");
  EXPECT_EQ(counts.output_unit, "counts");
  EXPECT_EQ(counts.nominal_scale, 1.0);
  EXPECT_EQ(ResolveReadingUnits("g", 2.0, "m/s2").output_unit, "g");
  EXPECT_EQ(ResolveReadingUnits("g", 1.0, "g").output_unit, "g");
  EXPECT_EQ(ResolveReadingUnits("g", 1.0, "g").nominal_scale, 1.0);
}

// ---- gravity_norm: a simulated tumble --------------------------------------

constexpr int kSamples = 100;

// Still interval means through the model (model.h) for the given gravity
// directions, with the means' noise from `rng` (the truth holds the gauge's
// mis_xy, mis_xz, mis_yz at 0, so its body frame is the fit's).
Dataset Tumble(const Calibration& truth, const std::vector<Eigen::Vector3d>& dirs, double sigma,
               NormalRng& rng) {
  Dataset d;
  d.source = "tumble";
  for (size_t k = 0; k < dirs.size(); ++k) {
    PositionData p;
    p.label = std::to_string(k + 1);
    p.count = kSamples;
    p.mean = TriadOutput(truth.bias.data(), truth.scale.data(), truth.mis.data(), truth.k2.data(),
                         Eigen::Vector3d(dirs[k]));
    for (int i = 0; i < 3; ++i) p.mean[i] += sigma / std::sqrt(double(kSamples)) * rng.Normal();
    p.stddev.setConstant(sigma);
    d.positions.push_back(p);
    d.total_samples += kSamples;
  }
  return d;
}

std::vector<Eigen::Vector3d> RandomDirections(int n, uint64_t seed) {
  NormalRng rng(seed);
  std::vector<Eigen::Vector3d> dirs;
  for (int k = 0; k < n; ++k)
    dirs.push_back(Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal()).normalized());
  return dirs;
}

// A consumer IMU read in m/s2: scales near 9.80665 m/s2 per g, biases of
// tens of mm/s2.
Calibration Ms2Truth() {
  Calibration c;
  c.bias = {0.045, -0.031, 0.112};  // m/s2: 4589, -3161, 11421 ug
  c.scale = {kStandardGravityMs2 * (1.0 + 1800e-6), kStandardGravityMs2 * (1.0 - 950e-6),
             kStandardGravityMs2 * (1.0 + 420e-6)};
  c.mis = {0.0, 0.0, 2.1e-3, 0.0, -1.4e-3, 0.8e-3};  // the gauge: xy, xz, yz = 0
  return c;
}

constexpr double kMs2Sigma = 0.02;  // m/s2 per sample

TEST(GravityNormUnits, MetresPerSecondSquaredReadAsUgAndPpm) {
  const Calibration truth = Ms2Truth();
  NormalRng rng(31);
  const Dataset d = Tumble(truth, RandomDirections(24, 17), kMs2Sigma, rng);
  GravityFitOptions o;
  o.gravity.unit = "m/s2";
  o.gravity.local = kStandardGravityMs2;  // |f| = 1 standard g
  auto r = FitGravityNorm(d, o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->output_unit, "m/s2");
  EXPECT_EQ(r->nominal_scale, kStandardGravityMs2);
  for (int i = 0; i < 3; ++i) {
    const PeopleValue s = ToPeopleUnits(*r, pid::kScaleX + i);
    const double truth_ppm = (truth.scale[i] / kStandardGravityMs2 - 1.0) * 1e6;
    EXPECT_STREQ(s.unit, "ppm");
    EXPECT_LE(std::abs(s.value - truth_ppm), kSigmas * s.sigma) << "scale " << i;
    EXPECT_LT(s.sigma, 500.0) << "a ppm sigma of a sensible size";
    const PeopleValue b = ToPeopleUnits(*r, pid::kBiasX + i);
    const double truth_ug = truth.bias[i] / truth.scale[i] * 1e6;
    EXPECT_STREQ(b.unit, "ug");
    EXPECT_LE(std::abs(b.value - truth_ug), kSigmas * b.sigma) << "bias " << i;
  }
  // The summary says m/s2 in the file-unit column and never "g" for a bias.
  const std::string summary = FormatSummary(*r);
  std::istringstream lines(summary);
  std::string line;
  int rows = 0;
  while (std::getline(lines, line)) {
    std::istringstream row(line);
    std::string name, unit;
    double value = 0, sigma = 0, people = 0;
    if (!(row >> name >> value >> sigma >> unit >> people)) continue;
    if (name.rfind("bias_", 0) == 0) {
      EXPECT_EQ(unit, "m/s2") << line;
      ++rows;
    } else if (name.rfind("scale_", 0) == 0) {
      EXPECT_EQ(unit, "m/s2/g") << line;
      EXPECT_LT(std::abs(people), 5000.0) << line;  // hundreds of ppm, not +8761125
      ++rows;
    }
  }
  EXPECT_EQ(rows, 6) << summary;
}

// The case end to end: `--gravity-unit m/s2`, no sensor.output_unit.
TEST(GravityNormUnits, CliWithGravityUnitMs2PrintsSensibleUnits) {
  test::TempDir dir;
  const Calibration truth = Ms2Truth();
  Scheme s;
  s.name = "tumble";
  for (const auto& v : RandomDirections(14, 3))
    s.positions.push_back({-std::asin(v.z()) / kDegToRad, std::atan2(v.x(), v.y()) / kDegToRad});
  ContinuousSimulationOptions so;
  so.sigma = kMs2Sigma;
  so.dwell_s = 5.0;
  so.seed = 8;
  ASSERT_TRUE(WriteContinuousCsv(dir.File("t.csv"), truth, s, so).ok());
  test::WriteText(dir.File("c.yaml"), "");
  auto run = test::RunCli("calibrate " + dir.File("c.yaml") + " " + dir.File("t.csv") +
                          " --orientation unknown --gravity-unit m/s2 --gravity 9.80665 -o " +
                          dir.File("r.yaml"));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.out.find("m/s2/g"), std::string::npos) << run.out;
  EXPECT_EQ(run.err.find("deg from the ideal gravity direction"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("still interval 1:"), std::string::npos) << run.err;
  auto r = LoadResultFile(dir.File("r.yaml"));
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->output_unit, "m/s2");
  EXPECT_EQ(r->nominal_scale, kStandardGravityMs2);
  for (int i = 0; i < 3; ++i) {
    const PeopleValue p = ToPeopleUnits(*r, pid::kScaleX + i);
    const double truth_ppm = (truth.scale[i] / kStandardGravityMs2 - 1.0) * 1e6;
    EXPECT_LE(std::abs(p.value - truth_ppm), kSigmas * p.sigma) << "scale " << i;
  }
}

// d(direction) / d(x) by central differences, for the direction's 1 sigma.
template <typename F>
Eigen::MatrixXd NumericJacobian(const F& f, const Eigen::VectorXd& x, double step) {
  const Eigen::Vector3d f0 = f(x);
  Eigen::MatrixXd j(3, x.size());
  for (int c = 0; c < x.size(); ++c) {
    Eigen::VectorXd a = x, b = x;
    a[c] += step;
    b[c] -= step;
    j.col(c) = (f(a) - f(b)) / (2.0 * step);
  }
  (void)f0;
  return j;
}

Eigen::Vector3d DirectionOf(const Calibration& c, const Eigen::Vector3d& mean) {
  return CorrectReading(c, mean).normalized();
}

// Each interval's stored direction against the simulated truth, within 4 of
// its own sigma (from the interval mean's noise and the fitted parameters'
// covariance, first order; the two are treated as independent).
TEST(GravityNormDirection, StoredDirectionMatchesTheTruthWithinItsSigma) {
  const Calibration truth = test::QuartzFlexTruth();
  Calibration gauge = truth;
  for (ParamId id : GravityNormHeld()) gauge.Set(id, 0.0);
  constexpr double kSigma = 1e-4;  // mA per sample
  const std::vector<Eigen::Vector3d> dirs = RandomDirections(18, 41);
  NormalRng rng(42);
  const Dataset d = Tumble(gauge, dirs, kSigma, rng);
  auto r = FitGravityNorm(d, GravityFitOptions{});
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->residuals.size(), dirs.size());
  const int p = static_cast<int>(r->estimated.size());
  Eigen::VectorXd x(p);
  for (int a = 0; a < p; ++a) x[a] = r->calibration.Get(r->estimated[a]);
  double worst = 0.0;
  for (size_t k = 0; k < dirs.size(); ++k) {
    const PositionResidual& pr = r->residuals[k];
    ASSERT_TRUE(pr.gravity_direction.has_value()) << pr.label;
    const Eigen::Vector3d mean = d.positions[k].mean;
    EXPECT_NEAR(pr.gravity_direction->norm(), 1.0, kExact);
    EXPECT_LT((*pr.gravity_direction - DirectionOf(r->calibration, mean)).norm(), kExact);
    auto by_params = [&](const Eigen::VectorXd& v) {
      Calibration c = r->calibration;
      for (int a = 0; a < p; ++a) c.Set(r->estimated[a], v[a]);
      return DirectionOf(c, mean);
    };
    auto by_mean = [&](const Eigen::VectorXd& v) {
      return DirectionOf(r->calibration, Eigen::Vector3d(v));
    };
    const Eigen::MatrixXd jp = NumericJacobian(by_params, x, 1e-7);
    const Eigen::MatrixXd jm = NumericJacobian(by_mean, Eigen::VectorXd(mean), 1e-7);
    const double var_mean = kSigma * kSigma / kSamples;
    const Eigen::Matrix3d cov =
        jp * r->cov_estimated * jp.transpose() + var_mean * jm * jm.transpose();
    const Eigen::Vector3d err = *pr.gravity_direction - dirs[k];
    for (int i = 0; i < 3; ++i) {
      const double s = std::sqrt(cov(i, i));
      ASSERT_GT(s, 0.0);
      EXPECT_LE(std::abs(err[i]), kSigmas * s) << "interval " << pr.label << " axis " << i;
      worst = std::max(worst, std::abs(err[i]) / s);
    }
    // No commanded angles for a still interval of a tumble.
    EXPECT_EQ(pr.tilt_deg, 0.0);
    EXPECT_EQ(pr.rotary_deg, 0.0);
  }
  std::printf("fitted gravity directions: worst |error| / sigma %.2f over %zu intervals\n", worst,
              dirs.size());

  // The result file: gravity_direction instead of tilt_deg / rotary_deg, and back.
  const std::string yaml = ResultToYaml(*r);
  const size_t res = yaml.find("residuals:");
  ASSERT_NE(res, std::string::npos);
  const std::string residuals = yaml.substr(res, yaml.find("outliers:") - res);
  EXPECT_EQ(residuals.find("tilt_deg"), std::string::npos) << residuals;
  EXPECT_NE(residuals.find("gravity_direction: ["), std::string::npos) << residuals;
  auto back = ParseResultYaml(yaml, "r.yaml");
  ASSERT_TRUE(back.ok()) << back.status().message();
  ASSERT_EQ(back->residuals.size(), r->residuals.size());
  for (size_t k = 0; k < dirs.size(); ++k) {
    ASSERT_TRUE(back->residuals[k].gravity_direction.has_value());
    EXPECT_EQ(*back->residuals[k].gravity_direction, *r->residuals[k].gravity_direction);
  }

  // The summary and the report print the directions, not tilt and rotary.
  const std::string summary = FormatSummary(*r);
  EXPECT_NE(summary.find("fitted gravity direction"), std::string::npos) << summary;
  for (const auto& pr : r->residuals)
    EXPECT_NE(summary.find(FormatDirection(*pr.gravity_direction)), std::string::npos) << summary;
  ReportOptions ro;
  ro.plots = false;
  const std::string html = RenderReport(*r, ro).html;
  EXPECT_NE(html.find("fitted gravity direction"), std::string::npos);
  EXPECT_EQ(html.find("tilt [deg]"), std::string::npos);
  char first[32];
  std::snprintf(first, sizeof(first), "<td>%+.5f</td>", (*r->residuals[0].gravity_direction)[0]);
  EXPECT_NE(html.find(first), std::string::npos) << first;
}

// A position with commanded angles keeps tilt_deg / rotary_deg and has no
// gravity_direction; a bad gravity_direction names the file and line.
TEST(GravityNormDirection, ResultFileKeysAndTheirChecks) {
  CalibrationResult r;
  r.estimated = {pid::kBiasX};
  r.cov_estimated = Eigen::MatrixXd::Constant(1, 1, 1e-12);
  r.cov_predicted = r.cov_estimated;
  PositionResidual known;
  known.label = "1";
  known.tilt_deg = 35.0;
  known.rotary_deg = 90.0;
  r.residuals.push_back(known);
  std::string yaml = ResultToYaml(r);
  EXPECT_NE(yaml.find("tilt_deg: 35"), std::string::npos);
  EXPECT_EQ(yaml.find("gravity_direction"), std::string::npos);
  auto back = ParseResultYaml(yaml, "r.yaml");
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_FALSE(back->residuals[0].gravity_direction.has_value());
  EXPECT_EQ(back->residuals[0].rotary_deg, 90.0);

  const size_t at = yaml.find("tilt_deg: 35, rotary_deg: 90");
  ASSERT_NE(at, std::string::npos);
  std::string two = yaml, long_vector = yaml;
  two.replace(at, std::string("tilt_deg: 35, rotary_deg: 90").size(), "gravity_direction: [1, 0]");
  auto bad = ParseResultYaml(two, "r.yaml");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("r.yaml:"), std::string::npos) << bad.status().message();
  EXPECT_NE(bad.status().message().find("gravity_direction"), std::string::npos);
  long_vector.replace(at, std::string("tilt_deg: 35, rotary_deg: 90").size(),
                      "gravity_direction: [1, 1, 0]");
  auto not_unit = ParseResultYaml(long_vector, "r.yaml");
  ASSERT_FALSE(not_unit.ok());
  EXPECT_NE(not_unit.status().message().find("not a unit vector"), std::string::npos)
      << not_unit.status().message();
}

}  // namespace
}  // namespace abical
