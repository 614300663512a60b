// Hostile input, numerics that mislead: a reversed axis, output scales far
// from 1 unit/g, and glog lines reaching the user. Synthetic truths with
// fixed seeds; estimates against the reported sigma.
#include <gtest/gtest.h>

#include <cmath>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "abical/model.h"
#include "abical/qa.h"
#include "abical/report.h"
#include "abical/result.h"
#include "abical/simulate.h"
#include "estimation/fit.h"
#include "estimation/gravity_fit.h"
#include "estimation/linear_fit.h"
#include "estimation/thermal.h"
#include "test_support.h"
#include "util/io_util.h"
#include "util/stats.h"

namespace abical {
namespace {

// "Within 4 sigma": the usual bound of a noisy estimate against its sigma.
constexpr double kWithinSigmas = 4.0;
// A flip of parameterisation leaves K exactly as it was, up to the round-off
// of sin/cos of angles moved by pi.
constexpr double kSameK = 1e-14;
// Two estimators on the same data where the models coincide (fit_test.cc).
constexpr double kSameFit = 1e-9;
// Scale invariance: the fit of readings scaled by c, divided by c, against
// the fit at 1 unit/g. Exact arithmetic gives 0; the contract is 1e-6.
constexpr double kScaleInvariant = 1e-6;
// Misalignments of a reversed axis stay small: tens of arcsec, not 180 deg.
constexpr double kSmallAngle = 1e-3;  // rad (200 arcsec)

constexpr double kAs = kArcsecToRad;

SimulationOptions Sim(uint64_t seed, double sigma) {
  SimulationOptions o;
  o.samples_per_position = 100;
  o.sigma = sigma;
  o.seed = seed;
  return o;
}

// tilt 0..315 step 45 x rotary 0/90/180/270: 32 positions, every turntable
// error observable.
Scheme Grid32() {
  Scheme s;
  s.name = "grid32";
  for (int t = 0; t < 8; ++t)
    for (double r : {0.0, 90.0, 180.0, 270.0}) s.positions.push_back({45.0 * t, r});
  return s;
}

Calibration Reversed(std::vector<int> axes) {
  Calibration c = test::QuartzFlexTruth();
  for (int i : axes) c.scale[i] = -c.scale[i];
  return c;
}

// The same K on the other branch: (s, a, b) -> (-s, a + pi, -b) for each of
// `axes` (what the fits reported for a reversed axis before).
Calibration OtherBranch(Calibration c, std::vector<int> axes) {
  static const int kAtan2[3] = {0, 2, 4}, kAsin[3] = {1, 3, 5};
  for (int i : axes) {
    c.scale[i] = -c.scale[i];
    c.mis[kAtan2[i]] += c.mis[kAtan2[i]] > 0.0 ? -kPi : kPi;
    c.mis[kAsin[i]] = -c.mis[kAsin[i]];
  }
  return c;
}

void ExpectWithinSigmas(const CalibrationResult& r, const Calibration& truth,
                        const std::string& what) {
  for (ParamId id : r.estimated) {
    EXPECT_LE(std::abs(r.calibration.Get(id) - truth.Get(id)), kWithinSigmas * r.Sigma(id))
        << what << " " << ParamName(id) << " = " << r.calibration.Get(id) << " +- " << r.Sigma(id)
        << ", truth " << truth.Get(id);
  }
}

TEST(ReversedAxis, KIsUnchangedAndTheBranchIsCanonical) {
  const Calibration truth = Reversed({1});
  const Calibration old = OtherBranch(truth, {1});
  EXPECT_LT((KFromCalibration(old) - KFromCalibration(truth)).norm(), kSameK);
  EXPECT_FALSE(OnCanonicalBranch(old));
  EXPECT_TRUE(OnCanonicalBranch(truth));
  Calibration moved = old;
  const auto d = CanonicalizeAxisSigns(&moved);
  for (ParamId id : AllParams()) {
    EXPECT_NEAR(moved.Get(id), truth.Get(id), kSameK) << ParamName(id);
  }
  // The returned diagonal is d(new)/d(old): check it by finite differences.
  constexpr double kStep = 1e-7;
  for (ParamId id = pid::kScaleX; id <= pid::kMisZY; id = id + 1) {
    Calibration a = old, b = old;
    a.Set(id, old.Get(id) + kStep);
    b.Set(id, old.Get(id) - kStep);
    CanonicalizeAxisSigns(&a);
    CanonicalizeAxisSigns(&b);
    EXPECT_NEAR((a.Get(id) - b.Get(id)) / (2 * kStep), d[Index(id)], 1e-6) << ParamName(id);
  }
  // Already canonical: untouched, all ones.
  Calibration same = truth;
  EXPECT_EQ(CanonicalizeAxisSigns(&same), (Eigen::Matrix<double, kNumParams, 1>::Ones()));
  EXPECT_EQ(same.ToArray(), truth.ToArray());
}

// One reversed axis, then two: both fits report negative scales within 4
// sigma of the truth and misalignments of tens of arcsec, with K as before.
TEST(ReversedAxis, LinearAndFullFitsReportANegativeScaleWithSmallAngles) {
  for (const std::vector<int>& axes : {std::vector<int>{1}, std::vector<int>{0, 2}}) {
    const Calibration truth = Reversed(axes);
    for (const Scheme& scheme : {EightPositionScheme(), Grid32()}) {
      for (uint64_t seed : {1, 2, 3}) {
        const std::string what = scheme.name + " seed " + std::to_string(seed) + " reversed " +
                                 std::to_string(axes.size());
        const Dataset d = SimulateDataset(truth, scheme, Sim(seed, 1e-5));
        auto lin = FitLinear(d, LinearFitOptions{});
        auto full = FitFull(d, FullFitOptions{});
        ASSERT_TRUE(lin.ok()) << lin.status().message();
        ASSERT_TRUE(full.ok()) << full.status().message();
        for (const CalibrationResult* r : {&*lin, &*full}) {
          ExpectWithinSigmas(*r, truth, what + " " + r->model);
          for (int i = 0; i < 3; ++i)
            EXPECT_EQ(r->calibration.scale[i] < 0.0, truth.scale[i] < 0.0);
          for (double a : r->calibration.mis) EXPECT_LT(std::abs(a), kSmallAngle) << what;
          // K as the other branch gives it: the parameterisation moved, K did not.
          const Eigen::Matrix3d k_before = KFromCalibration(OtherBranch(r->calibration, axes));
          EXPECT_LT((r->K - k_before).norm(), kSameK * r->K.norm()) << what;
          // Far beyond the noise of K (~1e-6), far below a sign error (2.5).
          EXPECT_LT((r->K - KFromCalibration(truth)).norm(), 1e-4) << what;
        }
        for (ParamId id : TriadLinearParams()) {
          EXPECT_LE(std::abs(lin->calibration.Get(id) - full->calibration.Get(id)),
                    kSameFit * std::max(std::abs(lin->calibration.Get(id)), lin->Sigma(id)))
              << what << " " << ParamName(id);
          EXPECT_NEAR(full->Sigma(id), lin->Sigma(id), kSameFit * lin->Sigma(id)) << ParamName(id);
        }
        EXPECT_EQ(full->solver.termination, "CONVERGENCE");
      }
    }
  }
}

// The full fit with turntable errors and k2 on a reversed axis: the table
// errors do not care, k2 keeps its sign (k2 p^2 is even in the axis' sign).
TEST(ReversedAxis, FullFitWithTurntableErrorsAndK2) {
  Calibration truth = Reversed({1});
  truth.table = {20 * kAs, -15 * kAs, 25 * kAs};
  truth.k2 = {2e-4, -3e-4, 1e-4};
  FullFitOptions o;
  o.turntable = {pid::kTiltZero, pid::kTiltAxisLevel, pid::kRotaryNonorth};
  o.nonlinearity = true;
  for (uint64_t seed : {1, 2}) {
    auto r = FitFull(SimulateDataset(truth, Grid32(), Sim(seed, 1e-5)), o);
    ASSERT_TRUE(r.ok()) << r.status().message();
    ASSERT_EQ(r->estimated.size(), 18u);
    ExpectWithinSigmas(*r, truth, "grid32 seed " + std::to_string(seed));
    EXPECT_LT(r->calibration.scale[1], 0.0);
  }
}

// What people read: the summary's ppm and compare's change are against the
// nominal with the axis' sign.
TEST(ReversedAxis, SummaryAndCompareShowTheNegativeScale) {
  const Calibration truth = Reversed({1});
  LinearFitOptions o;
  o.nominal_scale = 1.25;
  auto a = FitLinear(SimulateDataset(truth, EightPositionScheme(), Sim(1, 1e-5)), o);
  auto b = FitLinear(SimulateDataset(truth, EightPositionScheme(), Sim(2, 1e-5)), o);
  ASSERT_TRUE(a.ok() && b.ok());
  const PeopleValue p = ToPeopleUnits(*a, pid::kScaleY);
  const double truth_ppm = (truth.scale[1] / -1.25 - 1.0) * 1e6;  // +1040 ppm
  EXPECT_LE(std::abs(p.value - truth_ppm), kWithinSigmas * p.sigma) << p.value;
  const std::string summary = FormatSummary(*a);
  std::istringstream lines(summary);
  std::string line, scale_y, mis_yx;
  while (std::getline(lines, line)) {
    if (line.rfind("scale_y", 0) == 0) scale_y = line;
    if (line.rfind("mis_yx", 0) == 0) mis_yx = line;
  }
  EXPECT_NE(scale_y.find(" -1.24"), std::string::npos) << summary;
  std::istringstream mis(mis_yx);
  std::string name;
  double rad = 0.0;
  mis >> name >> rad;
  EXPECT_LT(std::abs(rad), kSmallAngle) << mis_yx;

  auto compared = CompareResults(*a, *b, DriftOptions{});
  ASSERT_TRUE(compared.ok()) << compared.status().message();
  const DriftReport& drift = *compared;
  double change_y = 0.0;
  for (const ParamDrift& pd : drift.params) {
    EXPECT_LT(std::abs(pd.z), 2.0 * kWithinSigmas) << ParamName(pd.id);  // same truth
    if (pd.id != pid::kScaleY) continue;
    EXPECT_LT(pd.old_value, 0.0);
    EXPECT_LT(pd.new_value, 0.0);
    change_y = pd.change;
  }
  // The change for people: relative to -1.25, so a more negative scale (a
  // larger magnitude) is a positive ppm change.
  const std::string text = FormatDrift(drift, *b);
  std::istringstream rows(text);
  double people = NAN;
  while (std::getline(rows, line)) {
    if (line.rfind("scale_y", 0) != 0) continue;
    std::istringstream row(line);
    double old_v, new_v, change, sigma, z;
    row >> name >> old_v >> new_v >> change >> sigma >> z >> people;
  }
  EXPECT_NEAR(people, -change_y / 1.25 * 1e6, 1e-3) << text;
}

// The gravity norm is sign-blind: a reversed axis reads positive (the
// gauge's convention), |K^-1 (v - b)| is right, and the warning says so.
TEST(ReversedAxis, GravityNormReportsPositiveScalesAndSaysWhy) {
  Calibration truth = Reversed({1});
  for (ParamId id : GravityNormHeld()) truth.Set(id, 0.0);
  NormalRng rng(7);
  Dataset d;
  d.source = "tumble";
  constexpr int kSamples = 100;
  constexpr double kSigma = 1e-4;
  for (int k = 0; k < 24; ++k) {
    Eigen::Vector3d f(rng.Normal(), rng.Normal(), rng.Normal());
    f.normalize();
    PositionData p;
    p.label = std::to_string(k + 1);
    p.count = kSamples;
    p.mean =
        TriadOutput(truth.bias.data(), truth.scale.data(), truth.mis.data(), truth.k2.data(), f);
    for (int i = 0; i < 3; ++i) p.mean[i] += kSigma / std::sqrt(double(kSamples)) * rng.Normal();
    p.stddev.setConstant(kSigma);
    d.positions.push_back(p);
    d.total_samples += kSamples;
  }
  auto r = FitGravityNorm(d, GravityFitOptions{});
  ASSERT_TRUE(r.ok()) << r.status().message();
  for (double s : r->calibration.scale) EXPECT_GT(s, 0.0);
  // The sign is the gauge's: the truth with y's sign flipped, as a body
  // reflection (K diag(1, -1, 1) keeps |f|), is what is estimated.
  Calibration mirrored = truth;
  mirrored.scale[1] = -truth.scale[1];
  mirrored.mis[2] = -truth.mis[2];  // u_y's x component flips with the body's y
  mirrored.mis[5] = -truth.mis[5];  // and u_z's y component
  ExpectWithinSigmas(*r, mirrored, "gravity_norm");
  bool said = false;
  for (const auto& w : r->warnings)
    said |= w.find("cannot see the sign of an axis") != std::string::npos;
  EXPECT_TRUE(said);
}

// The thermal fit starts from the linear fit: a reversed axis stays negative.
TEST(ReversedAxis, ThermalFitReportsANegativeScale) {
  ThermalTruth t;
  t.base = Reversed({1});
  t.thermal.t_ref_c = 50.0;
  t.thermal.orders = {1, 1, 0, 0};
  t.thermal.terms = ThermalTermsFor(t.thermal.orders);
  for (ThermalTerm& term : t.thermal.terms)
    term.value = BlockOf(term.param_id) == Block::kBias ? 4e-6 : 1e-5;
  ThermalFitOptions o;
  o.thermal.orders = t.thermal.orders;
  auto scheme = ResolveScheme("eight", kOptimalTiltDeg);
  auto r = FitThermal(SimulateThermalDataset(t, *scheme, {25, 75}, Sim(3, 1e-5)), o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ExpectWithinSigmas(*r, t.base, "thermal");
  EXPECT_LT(r->calibration.scale[1], 0.0);
  for (double a : r->calibration.mis) EXPECT_LT(std::abs(a), kSmallAngle);
}

// Output scales from 1e-12 to 1e12 units/g, noise scaled alike: the full fit
// converges and, divided by the scale, is the fit at 1 unit/g.
TEST(ScaleRange, FullFitIsScaleInvariant) {
  struct Case {
    Scheme scheme;
    bool table;
  };
  for (const Case& c : {Case{EightPositionScheme(), false}, Case{Grid32(), true}}) {
    Calibration truth = test::QuartzFlexTruth();
    FullFitOptions o;
    if (c.table) {
      truth.table = {20 * kAs, -15 * kAs, 25 * kAs};
      o.turntable = {pid::kTiltZero, pid::kTiltAxisLevel, pid::kRotaryNonorth};
    }
    auto at_one = FitFull(SimulateDataset(truth, c.scheme, Sim(5, 1e-5)), o);
    ASSERT_TRUE(at_one.ok()) << at_one.status().message();
    for (double unit : {1e-12, 1e-6, 1.0, 1e3, 1e9, 1e12}) {
      const std::string what = c.scheme.name + " at " + FormatDouble(unit) + " units/g";
      Calibration scaled = truth;
      for (int i = 0; i < 3; ++i) {
        scaled.bias[i] *= unit;
        scaled.scale[i] *= unit;
      }
      auto r = FitFull(SimulateDataset(scaled, c.scheme, Sim(5, 1e-5 * unit)), o);
      ASSERT_TRUE(r.ok()) << what << ": " << r.status().message();
      EXPECT_EQ(r->solver.termination, "CONVERGENCE") << what;
      ASSERT_EQ(r->estimated, at_one->estimated);
      ExpectWithinSigmas(*r, scaled, what);
      for (ParamId id : r->estimated) {
        const double per = IsAngle(id) ? 1.0 : unit;
        const double v = r->calibration.Get(id) / per, s = r->Sigma(id) / per;
        const double v1 = at_one->calibration.Get(id), s1 = at_one->Sigma(id);
        EXPECT_LE(std::abs(v - v1), kScaleInvariant * std::max(std::abs(v1), s1))
            << what << " " << ParamName(id);
        EXPECT_LE(std::abs(s - s1), kScaleInvariant * s1) << what << " sigma of " << ParamName(id);
      }
      EXPECT_NEAR(r->fit.chi2, at_one->fit.chi2, kScaleInvariant * at_one->fit.chi2) << what;
      EXPECT_NEAR(r->fit.rms[0] / unit, at_one->fit.rms[0], kScaleInvariant * at_one->fit.rms[0]);
      EXPECT_NEAR(r->residuals[0].residual[1] / unit, at_one->residuals[0].residual[1],
                  kScaleInvariant * at_one->fit.rms[1]);
      EXPECT_EQ(r->warnings.size(), at_one->warnings.size()) << what;
      // K and its inverse in the file's units.
      EXPECT_LT((r->K / unit - at_one->K).norm(), kScaleInvariant * at_one->K.norm()) << what;
    }
  }
}

// k2 is in output units per g^2 (p in g): it scales like the readings.
TEST(ScaleRange, K2ScalesLikeTheReadings) {
  Calibration truth = test::QuartzFlexTruth();
  truth.k2 = {2e-4, -3e-4, 1e-4};
  FullFitOptions o;
  o.nonlinearity = true;
  auto at_one = FitFull(SimulateDataset(truth, Grid32(), Sim(9, 1e-5)), o);
  ASSERT_TRUE(at_one.ok()) << at_one.status().message();
  for (double unit : {1e-12, 1e9}) {
    Calibration scaled = truth;
    for (ParamId id : AllParams())
      if (!IsAngle(id)) scaled.Set(id, truth.Get(id) * unit);
    auto r = FitFull(SimulateDataset(scaled, Grid32(), Sim(9, 1e-5 * unit)), o);
    ASSERT_TRUE(r.ok()) << r.status().message();
    ExpectWithinSigmas(*r, scaled, "k2 at " + FormatDouble(unit));
    for (ParamId id : {pid::kK2X, pid::kK2Y, pid::kK2Z}) {
      EXPECT_NEAR(r->calibration.Get(id) / unit, at_one->calibration.Get(id),
                  kScaleInvariant * at_one->Sigma(id));
      EXPECT_NEAR(r->Sigma(id) / unit, at_one->Sigma(id), kScaleInvariant * at_one->Sigma(id));
    }
  }
}

// glog's prefix: severity, then MMDD (glog < 0.6) or YYYYMMDD (0.6, the
// default log_year_in_prefix, e.g. "E20261215 21:06:29.611495 27927
// covariance_impl.cc:772] ..."), and its notice before initialisation.
bool HasGlogLine(const std::string& err) {
  static const std::regex kGlog("^[IWEF]([0-9]{4}|[0-9]{8}) ");
  std::istringstream in(err);
  std::string line;
  while (std::getline(in, line)) {
    if (std::regex_search(line, kGlog)) return true;
    if (line.find("Logging before InitGoogleLogging") != std::string::npos) return true;
  }
  return false;
}

TEST(GlogLines, ThePatternMatchesGlogsPrefixes) {
  EXPECT_TRUE(HasGlogLine("E20261215 21:06:29.611495 27927 covariance_impl.cc:772] Error"));
  EXPECT_TRUE(HasGlogLine("ok\nW1215 21:06:29.611495 27927 x.cc:1] w\n"));
  EXPECT_TRUE(HasGlogLine("WARNING: Logging before InitGoogleLogging() is written to STDERR"));
  EXPECT_FALSE(HasGlogLine("abical calibrate: dt.csv: Ceres could not compute the covariance"));
}

// Ceres' glog lines (raw "W1215 12:00:00.000 ... ]") never reach stderr.
// The thermal fit at 1e9 counts/g is not normalised: Ceres' covariance
// refuses it and logs an E line through glog (measured in-process without
// glog initialised: "E20261215 ... covariance_impl.cc:772] Error: Covariance
// matrix is near rank deficient ...").
TEST(GlogLines, NoCommandPrintsARawGlogLine) {
  test::TempDir dir;
  ThermalTruth t;
  t.base = test::QuartzFlexTruth();
  for (int i = 0; i < 3; ++i) {
    t.base.bias[i] *= 1e9;
    t.base.scale[i] *= 1e9;
  }
  t.thermal.t_ref_c = 50.0;
  t.thermal.orders = {1, 0, 0, 0};
  t.thermal.terms = ThermalTermsFor(t.thermal.orders);
  for (ThermalTerm& term : t.thermal.terms) term.value = 4e3;
  auto scheme = ResolveScheme("eight", kOptimalTiltDeg);
  test::WriteText(dir.File("thermal.csv"), SimulateThermalCsv(t, *scheme, {25, 75}, Sim(3, 1e4)));
  test::WriteText(dir.File("c.yaml"), "abical_config: 1\n");
  const test::CliRun run =
      test::RunCli("calibrate '" + dir.File("c.yaml") + "' '" + dir.File("thermal.csv") +
                   "' --thermal bias:1 -o '" + dir.File("r.yaml") + "'");
  // The path that logs through glog is taken (should the thermal fit be
  // normalised one day, this case needs another trigger).
  EXPECT_NE(run.err.find("could not compute the thermal covariance"), std::string::npos) << run.err;
  EXPECT_FALSE(HasGlogLine(run.err)) << run.err;
  EXPECT_FALSE(HasGlogLine(run.out)) << run.out;
  // And a rank-deficient design through every fitting path.
  test::WriteText(dir.File("eight.csv"),
                  SimulateCsv(test::QuartzFlexTruth(), EightPositionScheme(), Sim(1, 1e-5)));
  for (const std::string flags : {"--model full --turntable all --hold-unobservable",
                                  "--model full --nonlinearity", "--model linear"}) {
    const test::CliRun r =
        test::RunCli("calibrate '" + dir.File("c.yaml") + "' '" + dir.File("eight.csv") + "' " +
                     flags + " -o '" + dir.File("r2.yaml") + "'");
    EXPECT_FALSE(HasGlogLine(r.err)) << flags << ": " << r.err;
  }
}

}  // namespace
}  // namespace abical
