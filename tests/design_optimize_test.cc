// Optimal design (design_optimize.h): the paper's theta1, D-optimal free
// designs, the smallest N for the 15- and 18-parameter models, A and E, the
// table's ranges, and the CLI (scheme YAML out, impossible requests refused).
#include "abical/design.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "abical/model.h"
#include "abical/simulate.h"
#include "estimation/fit.h"
#include "test_support.h"

namespace abical {
namespace {

// Golden section on a quadratic maximum resolves t1 to ~sqrt(machine eps)
// of the criterion's curvature: ~5e-6 deg.
constexpr double kTiltTolDeg = 1e-4;
constexpr double kEfficiencyTol = 1e-6;  // the requirement for free 8-position designs

// Small, fixed searches: coarse grids and few starts keep the tests fast;
// the fixed seed keeps them deterministic.
DesignSearchOptions FastSearch(int n) {
  DesignSearchOptions o;
  o.num_positions = n;
  o.grid_step_deg = 30.0;
  o.starts = 3;
  o.seed = 7;
  return o;
}

DesignModel AllTable(bool k2) {
  DesignModel m;
  m.turntable = {pid::kTiltZero, pid::kTiltAxisLevel, pid::kRotaryNonorth};
  m.nonlinearity = k2;
  return m;
}

TEST(DesignOptimize, PaperStructureGivesAtanOneOverRoot2) {
  DesignSearchOptions o;
  o.structure = DesignStructure::kEight;
  o.tilt = {0.0, 90.0};
  o.grid_step_deg = 5.0;  // the paper's grid, then the continuous refinement
  const auto r = OptimizeDesign(DesignModel{}, o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->scheme.positions.size(), 8u);
  const double expected = std::atan(1.0 / std::sqrt(2.0)) / kDegToRad;
  EXPECT_NEAR(r->scheme.positions[0].tilt_deg, expected, kTiltTolDeg);
  EXPECT_NEAR(r->scheme.positions[4].tilt_deg, expected + 180.0, kTiltTolDeg);
  EXPECT_DOUBLE_EQ(r->scheme.positions[1].rotary_deg, 90.0);
  // Without refinement it stays on the grid: the paper's 35 deg.
  o.refine = false;
  const auto grid = OptimizeDesign(DesignModel{}, o);
  ASSERT_TRUE(grid.ok());
  EXPECT_DOUBLE_EQ(grid->scheme.positions[0].tilt_deg, 35.0);
}

TEST(DesignOptimize, FreeEightPositionsReachTheBound) {
  const auto r = OptimizeDesign(DesignModel{}, FastSearch(8));
  ASSERT_TRUE(r.ok()) << r.status().message();
  const auto a = AnalyzeDesign(r->scheme.positions, DesignModel{});
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(a->d_reference, "bound N^4/27");
  EXPECT_GT(a->d_efficiency, 1.0 - kEfficiencyTol);
  EXPECT_LT(a->d_efficiency, 1.0 + 1e-9);  // nothing beats the bound
  EXPECT_NEAR(LinearDEfficiency(r->scheme.positions), a->d_efficiency, 1e-9);
}

TEST(DesignOptimize, SameSeedSameDesign) {
  const auto a = OptimizeDesign(AllTable(false), FastSearch(6));
  const auto b = OptimizeDesign(AllTable(false), FastSearch(6));
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->scheme.positions.size(), b->scheme.positions.size());
  for (size_t k = 0; k < a->scheme.positions.size(); ++k) {
    EXPECT_EQ(a->scheme.positions[k].tilt_deg, b->scheme.positions[k].tilt_deg);
    EXPECT_EQ(a->scheme.positions[k].rotary_deg, b->scheme.positions[k].rotary_deg);
  }
}

TEST(DesignOptimize, FifteenParametersNeedFivePositions) {
  // 3N >= 15 allows N = 5; the search finds a full-rank design there.
  const DesignModel m = AllTable(false);
  const auto r = SmallestObservableDesign(m, FastSearch(0), 12);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->scheme.positions.size(), 5u);
  const auto a = AnalyzeDesign(r->scheme.positions, m, r->log_det);
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(a->rank, 15);
  EXPECT_TRUE(std::isfinite(a->condition_number));
  EXPECT_NEAR(a->d_efficiency, 1.0, 1e-12);  // its own reference
  // The paper's eight scheme cannot: rank 13.
  EXPECT_EQ(AnalyzeDesign(EightPositionScheme().positions, m)->rank, 13);
  // Four positions are refused before any search.
  const auto four = OptimizeDesign(m, FastSearch(4));
  ASSERT_FALSE(four.ok());
  EXPECT_EQ(four.status().code(), StatusCode::kInvalidInput);
}

TEST(DesignOptimize, EighteenParametersNeedSixPositions) {
  const DesignModel m = AllTable(true);
  const auto r = SmallestObservableDesign(m, FastSearch(0), 12);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->scheme.positions.size(), 6u);
  const auto a = AnalyzeDesign(r->scheme.positions, m);
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(a->rank, 18);
}

TEST(DesignOptimize, OptimisedDesignCalibratesAllFifteen) {
  // Noiseless-enough data on the 5-position design: the full fit recovers
  // every parameter, turntable errors included.
  const DesignModel m = AllTable(false);
  auto r = OptimizeDesign(m, FastSearch(5));
  ASSERT_TRUE(r.ok()) << r.status().message();
  Calibration truth = test::QuartzFlexTruth();
  truth.table = {5e-5, -3e-5, 4e-5};
  SimulationOptions so;
  so.sigma = 1e-12;
  so.samples_per_position = 4;
  FullFitOptions fo;
  fo.turntable = m.turntable;
  auto fit = FitFull(SimulateDataset(truth, r->scheme, so), fo);
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  constexpr double kRecovery = 1e-9;  // 1e-12 noise through a condition number ~30
  for (ParamId id : m.FreeParams()) {
    EXPECT_NEAR(fit->calibration.Get(id), truth.Get(id), kRecovery) << ParamName(id);
  }
}

TEST(DesignOptimize, AAndECriteriaAreNoWorseThanTheCube) {
  // The cube is A- and E-optimal for the 12-parameter model too; the search
  // must match it (within its refinement) and never claim better than the
  // analysis confirms.
  const auto cube = AnalyzeDesign(EightPositionScheme().positions, DesignModel{});
  ASSERT_TRUE(cube.ok());
  DesignSearchOptions o = FastSearch(8);
  o.criterion = DesignCriterion::kA;
  const auto ra = OptimizeDesign(DesignModel{}, o);
  ASSERT_TRUE(ra.ok()) << ra.status().message();
  const auto a = AnalyzeDesign(ra->scheme.positions, DesignModel{});
  EXPECT_LT(a->a_criterion, cube->a_criterion * (1.0 + 1e-6));
  EXPECT_GT(a->a_criterion, cube->a_criterion * (1.0 - 1e-9));
  o.criterion = DesignCriterion::kE;
  const auto re = OptimizeDesign(DesignModel{}, o);
  ASSERT_TRUE(re.ok()) << re.status().message();
  const auto e = AnalyzeDesign(re->scheme.positions, DesignModel{});
  // E is not smooth at the optimum (a multiple eigenvalue): BFGS stops near it.
  constexpr double kETol = 1e-3;
  EXPECT_GT(e->e_criterion, cube->e_criterion * (1.0 - kETol));
  EXPECT_LT(e->e_criterion, cube->e_criterion * (1.0 + 1e-9));
}

TEST(DesignOptimize, PositionsStayWithinTheTablesRanges) {
  DesignSearchOptions o = FastSearch(8);
  o.tilt = {0.0, 60.0};
  o.rotary = {-90.0, 90.0};
  o.grid_step_deg = 15.0;
  const auto r = OptimizeDesign(DesignModel{}, o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  for (const Position& p : r->scheme.positions) {
    EXPECT_GE(p.tilt_deg, 0.0);
    EXPECT_LE(p.tilt_deg, 60.0);
    EXPECT_GE(p.rotary_deg, -90.0);
    EXPECT_LE(p.rotary_deg, 90.0);
  }
  // Gravity cannot be reversed on every axis within those limits: below 1.
  const auto a = AnalyzeDesign(r->scheme.positions, DesignModel{});
  EXPECT_LT(a->d_efficiency, 1.0 - 1e-3);
  EXPECT_EQ(a->rank, 12);
}

TEST(DesignOptimize, BadOptionsAreRefused) {
  DesignSearchOptions o = FastSearch(8);
  o.grid_step_deg = 0.0;
  EXPECT_FALSE(OptimizeDesign(DesignModel{}, o).ok());
  o = FastSearch(8);
  o.tilt = {50.0, 10.0};
  EXPECT_FALSE(OptimizeDesign(DesignModel{}, o).ok());
  o = FastSearch(8);
  o.structure = DesignStructure::kEight;
  o.num_positions = 10;
  EXPECT_FALSE(OptimizeDesign(DesignModel{}, o).ok());
  EXPECT_FALSE(ParseDesignCriterion("G").ok());
}

TEST(DesignOptimizeCli, WritesASchemeThatSimulateReads) {
  test::TempDir dir;
  const std::string scheme = dir.File("best.yaml");
  const auto r = test::RunCli(
      "design --optimize --positions 5 --turntable tilt_zero,tilt_axis_level,rotary_nonorth "
      "--grid-step 30 --starts 2 --seed 3 -o '" +
      scheme + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("rank 15 of 15"), std::string::npos) << r.out;
  const std::string yaml = test::ReadText(scheme);
  for (const char* key : {"abical_scheme: 1", "design:", "criterion: D", "rank: 15",
                          "d_efficiency: ", "predicted_sigma:", "tilt_zero: {sigma:"}) {
    EXPECT_NE(yaml.find(key), std::string::npos) << key << "\n" << yaml;
  }
  // Its own reference (the best the optimiser found): 1 up to the rounding
  // of two log-determinants (LLT against SVD).
  const size_t at = yaml.find("d_efficiency: ");
  ASSERT_NE(at, std::string::npos);
  EXPECT_NEAR(std::stod(yaml.substr(at + 14)), 1.0, 1e-12);
  const auto loaded = LoadSchemeFile(scheme);
  ASSERT_TRUE(loaded.ok()) << loaded.status().message();
  EXPECT_EQ(loaded->positions.size(), 5u);
  test::WriteText(dir.File("truth.yaml"), "tilt_zero: 1e-5\nrotary_nonorth: 2e-5\n");
  const auto sim =
      test::RunCli("simulate --truth '" + dir.File("truth.yaml") + "' --scheme '" + scheme +
                   "' --samples 3 --sigma 1e-5 --seed 1 -o '" + dir.File("d.csv") + "'");
  EXPECT_EQ(sim.exit_code, 0) << sim.err;
}

TEST(DesignOptimizeCli, StructureEightAndSmallest) {
  auto r = test::RunCli("design --optimize --structure eight --format yaml");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("- [35.26439"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("structure: eight"), std::string::npos);
  r = test::RunCli(
      "design --optimize --smallest --turntable tilt_zero,tilt_axis_level,rotary_nonorth "
      "--nonlinearity --grid-step 30 --starts 2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("smallest N making all 18 free parameters observable: 6"), std::string::npos)
      << r.out;
}

TEST(DesignOptimizeCli, ImpossibleRequestExitsWith2AndWritesNothing) {
  test::TempDir dir;
  const auto r = test::RunCli(
      "design --optimize --positions 5 --turntable tilt_zero,tilt_axis_level,rotary_nonorth "
      "--nonlinearity -o '" +
      dir.File("x.yaml") + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("5 positions give 15 readings, fewer than the 18 free parameters"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("at least 6 positions"), std::string::npos) << r.err;
  EXPECT_FALSE(test::FileExists(dir.File("x.yaml")));
  const auto usage = test::RunCli("design --optimize");
  EXPECT_EQ(usage.exit_code, 2);
  EXPECT_NE(usage.err.find("--positions"), std::string::npos) << usage.err;
}

}  // namespace
}  // namespace abical
