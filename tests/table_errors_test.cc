// The nine turntable errors (docs/model.md: three constants and the six
// angle-dependent ones, step sizes and first harmonics): which position
// schemes observe them (by the rank of the design's Jacobian), their recovery
// by the full fit over 20 seeds against the sigma it reports, the report's
// table view and compare's table/sensor split. Synthetic truths, fixed seeds.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "abical/design.h"
#include "abical/qa.h"
#include "abical/report.h"
#include "abical/simulate.h"
#include "estimation/fit.h"
#include "report/report_table.h"
#include "test_schemes.h"
#include "test_support.h"
#include "util/stats.h"

namespace abical {
namespace {

constexpr double kAs = kArcsecToRad;
// "Within 4 sigma": the usual bound of a noisy estimate against its sigma.
constexpr double kWithinSigmas = 4.0;
// Probability that a correct sigma is rejected by the spread check (per
// parameter): chi-square quantiles at this level give the bounds.
constexpr double kSpreadFalseAlarm = 1e-4;

std::vector<ParamId> AllNine() { return {TableParams().begin(), TableParams().end()}; }

// tilt 0..315 step 45 x rotary 0..315 step 45: 64 positions.
Scheme Grid64() {
  Scheme s;
  s.name = "grid64";
  for (int t = 0; t < 8; ++t)
    for (int r = 0; r < 8; ++r) s.positions.push_back({45.0 * t, 45.0 * r});
  return s;
}

// Realistic sizes: constants of tens of arcseconds, step sizes of ~1e-5
// (a commanded 90 deg that is 90.0009 deg), harmonics of a few arcseconds.
Calibration TruthWithNineTableErrors() {
  Calibration c = test::QuartzFlexTruth();
  c.Set(pid::kTiltZero, 20 * kAs);
  c.Set(pid::kTiltAxisLevel, -15 * kAs);
  c.Set(pid::kRotaryNonorth, 25 * kAs);
  c.Set(pid::kTiltScale, 1e-5);
  c.Set(pid::kRotaryScale, -8e-6);
  c.Set(pid::kTiltH1c, 3 * kAs);
  c.Set(pid::kTiltH1s, -2 * kAs);
  c.Set(pid::kRotaryH1c, 4 * kAs);
  c.Set(pid::kRotaryH1s, 2.5 * kAs);
  return c;
}

DesignModel NineModel() {
  DesignModel m;
  m.turntable = AllNine();
  return m;
}

int RankOf(const Scheme& s, const DesignModel& m) {
  auto a = AnalyzeDesign(s.positions, m);
  EXPECT_TRUE(a.ok()) << a.status().message();
  return a.ok() ? a->rank : -1;
}

// What the issue asks, by the rank computation: the paper's eight, the
// twelve and the 32-position grid (45 deg tilt steps x rotary quarter turns)
// do not separate the nine table errors from the 12; a 64-position grid of
// 45 deg steps on both axes does. Each of the nine alone (12 + 1) is
// observable on the grid of 32; tilt_zero and rotary_nonorth are not on the
// eight (docs/table-errors.md).
TEST(TableErrors, WhichSchemesObserveTheNine) {
  const DesignModel nine = NineModel();
  const int all = kNumTriadLinear + kNumTable;
  EXPECT_LT(RankOf(EightPositionScheme(), nine), all);
  EXPECT_LT(RankOf(TwelvePositionScheme(), nine), all);
  EXPECT_EQ(RankOf(test::Grid45(), nine), all - 1);
  EXPECT_EQ(RankOf(Grid64(), nine), all);
  for (ParamId id : TableParams()) {
    DesignModel one;
    one.turntable = {id};
    EXPECT_EQ(RankOf(test::Grid45(), one), kNumTriadLinear + 1) << ParamName(id);
    const bool on_eight = id != pid::kTiltZero && id != pid::kRotaryNonorth;
    EXPECT_EQ(RankOf(EightPositionScheme(), one) == kNumTriadLinear + 1, on_eight) << ParamName(id);
  }
}

// The full fit refuses, by name, what the positions cannot separate, and
// estimates all nine on the 64-position grid.
TEST(TableErrors, FullFitHoldsWhatTheGridOf32CannotSeparate) {
  const Calibration truth = TruthWithNineTableErrors();
  SimulationOptions so;
  so.sigma = 1e-5;
  so.seed = 3;
  FullFitOptions fo;
  fo.turntable = AllNine();
  fo.hold_unobservable = true;
  auto f = FitFull(SimulateDataset(truth, test::Grid45(), so), fo);
  ASSERT_TRUE(f.ok()) << f.status().message();
  EXPECT_EQ(f->estimated.size(), static_cast<size_t>(kNumTriadLinear + kNumTable - 1));
  ASSERT_EQ(f->held.size(), 1u);
  EXPECT_EQ(BlockOf(f->held[0]), Block::kTable);
  fo.hold_unobservable = false;
  EXPECT_FALSE(FitFull(SimulateDataset(truth, test::Grid45(), so), fo).ok());
}

// Recovery over 20 seeds on the 64-position grid: every one of the 21
// parameters within 4 sigma of the truth, and the spread about the truth
// matches the reported sigma (RMS of z inside the chi-square bounds).
TEST(TableErrors, RecoveryOfAllNineOverTwentySeeds) {
  const Calibration truth = TruthWithNineTableErrors();
  const Scheme grid = Grid64();
  constexpr int kSeeds = 20;
  FullFitOptions fo;
  fo.turntable = AllNine();
  fo.noise.angle_sigma_arcsec = 1.5;
  std::vector<double> sum_z2(kNumParams, 0.0), max_z(kNumParams, 0.0), sigma(kNumParams, 0.0);
  for (int seed = 1; seed <= kSeeds; ++seed) {
    SimulationOptions so;
    so.samples_per_position = 100;
    so.sigma = 1e-5;
    so.angle_sigma_arcsec = 1.5;
    so.seed = 500 + seed;
    auto f = FitFull(SimulateDataset(truth, grid, so), fo);
    ASSERT_TRUE(f.ok()) << f.status().message();
    ASSERT_EQ(f->estimated.size(), static_cast<size_t>(kNumTriadLinear + kNumTable));
    for (ParamId id : f->estimated) {
      const double z = (f->calibration.Get(id) - truth.Get(id)) / f->Sigma(id);
      EXPECT_LE(std::abs(z), kWithinSigmas) << "seed " << seed << " " << ParamName(id);
      sum_z2[Index(id)] += z * z;
      max_z[Index(id)] = std::max(max_z[Index(id)], std::abs(z));
      sigma[Index(id)] += f->Sigma(id) / kSeeds;
    }
  }
  // The table of docs/table-errors.md (the table errors; people's units).
  std::printf("| parameter | max abs(z) | RMS z | mean sigma |\n|---|---|---|---|\n");
  for (ParamId id : TableParams()) {
    const double u = IsStepSize(id) ? 1e6 : kRadToArcsec;
    std::printf("| %s | %.2f | %.2f | %.3g %s |\n", ParamName(id), max_z[Index(id)],
                std::sqrt(sum_z2[Index(id)] / kSeeds), sigma[Index(id)] * u,
                IsStepSize(id) ? "ppm" : "arcsec");
  }
  const double lo = std::sqrt(Chi2Quantile(kSpreadFalseAlarm / 2, kSeeds) / kSeeds);
  const double hi = std::sqrt(Chi2Quantile(1.0 - kSpreadFalseAlarm / 2, kSeeds) / kSeeds);
  for (ParamId id : AllParams()) {
    if (BlockOf(id) == Block::kK2 || BlockOf(id) == Block::kDrift) continue;  // not estimated
    const double rms_z = std::sqrt(sum_z2[Index(id)] / kSeeds);
    EXPECT_GT(rms_z, lo) << ParamName(id);
    EXPECT_LT(rms_z, hi) << ParamName(id);
  }
}

// The report's table view: theta_true - theta at each commanded position is
// the formula of docs/model.md with the fitted values, its sigma that of the
// covariance (0 for a held error), and the section and its plots are there
// only when a table error was estimated.
TEST(TableErrors, ReportShowsTheTableAngleErrorsWithSigma) {
  const Calibration truth = TruthWithNineTableErrors();
  SimulationOptions so;
  so.sigma = 1e-5;
  so.seed = 9;
  FullFitOptions fo;
  fo.turntable = AllNine();
  auto f = FitFull(SimulateDataset(truth, Grid64(), so), fo);
  ASSERT_TRUE(f.ok()) << f.status().message();
  const Calibration& c = f->calibration;
  for (double t : {0.0, 135.0, 315.0}) {
    for (double q : {45.0, 270.0}) {
      const double tr = t * kDegToRad, qr = q * kDegToRad;
      const TableAngleError e = TableAngleErrorAt(*f, t, q);
      EXPECT_NEAR(e.tilt_arcsec, (TrueTiltAngle(tr, c.table.data()) - tr) * kRadToArcsec, 1e-9);
      EXPECT_NEAR(e.rotary_arcsec, (TrueRotaryAngle(qr, c.table.data()) - qr) * kRadToArcsec, 1e-9);
      // The rotary error's variance by hand: g' C g over (scale, h1c, h1s).
      const ParamId ids[3] = {pid::kRotaryScale, pid::kRotaryH1c, pid::kRotaryH1s};
      const double g[3] = {qr, std::cos(qr), std::sin(qr)};
      double var = 0.0;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
          var += g[i] * g[j] * f->cov_estimated(f->IndexOf(ids[i]), f->IndexOf(ids[j]));
      EXPECT_NEAR(e.rotary_sigma_arcsec, std::sqrt(var) * kRadToArcsec, 1e-9);
      EXPECT_GT(e.tilt_sigma_arcsec, 0.0);
    }
  }
  const Report rep = RenderReport(*f, ReportOptions());
  EXPECT_NE(rep.html.find("Turntable characterisation"), std::string::npos);
  EXPECT_NE(rep.html.find("rotary angle error"), std::string::npos);

  // The 12 alone: no table section.
  FullFitOptions twelve;
  auto t = FitFull(SimulateDataset(test::QuartzFlexTruth(), Grid64(), so), twelve);
  ASSERT_TRUE(t.ok()) << t.status().message();
  EXPECT_EQ(RenderReport(*t, ReportOptions()).html.find("Turntable characterisation"),
            std::string::npos);
  const TableAngleError none = TableAngleErrorAt(*t, 135.0, 270.0);
  EXPECT_EQ(none.tilt_sigma_arcsec, 0.0);
  EXPECT_EQ(none.rotary_sigma_arcsec, 0.0);
}

// A lab's question in one command: the smallest design for the 12 and all
// nine is 7 positions (3N = 21, no residual degree of freedom); the alias
// of an unmodelled step size is per 1 ppm, of a harmonic per 1 arcsec.
TEST(TableErrorsCli, SmallestDesignForAllNineAndAliasUnits) {
  auto r = test::RunCli("design --optimize --smallest --turntable all --grid-step 30 --starts 2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("smallest N making all 21 free parameters observable: 7"), std::string::npos)
      << r.out;
  r = test::RunCli("design --scheme eight --format yaml");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const size_t at = r.out.find("  tilt_scale:\n");
  ASSERT_NE(at, std::string::npos) << r.out;
  EXPECT_EQ(r.out.compare(at, 30, "  tilt_scale:\n      per: 1 ppm"), 0) << r.out.substr(at, 60);
  EXPECT_NE(r.out.find("  tilt_h1c:\n      per: 1 arcsec"), std::string::npos);
}

// compare: a changed table is a property of the table, not sensor drift.
TEST(TableErrors, CompareReportsATableChangeApartFromSensorDrift) {
  const Calibration truth = TruthWithNineTableErrors();
  Calibration moved = truth;
  moved.Set(pid::kRotaryScale, truth.Get(pid::kRotaryScale) + 2e-4);  // a re-fitted encoder
  SimulationOptions so;
  so.sigma = 1e-5;
  so.seed = 4;
  FullFitOptions fo;
  fo.turntable = AllNine();
  auto a = FitFull(SimulateDataset(truth, Grid64(), so), fo);
  so.seed = 5;
  auto b = FitFull(SimulateDataset(moved, Grid64(), so), fo);
  ASSERT_TRUE(a.ok() && b.ok());
  auto d = CompareResults(*a, *b, DriftOptions());
  ASSERT_TRUE(d.ok()) << d.status().message();
  EXPECT_TRUE(d->TableChanged());
  EXPECT_FALSE(d->Drift());
  EXPECT_EQ(d->chi2_dof, kNumTriadLinear);  // the joint chi2 is the sensor's
  const std::string text = FormatDrift(*d, *b);
  EXPECT_NE(text.find("TABLE:"), std::string::npos);
  EXPECT_NE(text.find("no significant drift"), std::string::npos);
}

}  // namespace
}  // namespace abical
