// The QA verdict (qa.h), the provenance of a result, the uncertainty budget
// and the table-error notices: in the library and through calibrate --report,
// report and compare with their exit codes.
#include "abical/qa.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <map>
#include <sstream>

#include "abical/apply.h"
#include "abical/calibrate.h"
#include "abical/config.h"
#include "abical/report.h"
#include "abical/result.h"
#include "abical/simulate.h"
#include "abical/version.h"
#include "test_support.h"
#include "util/io_util.h"
#include "util/sha256.h"

namespace abical {
namespace {

const QaItem& Item(const QaVerdict& v, const std::string& name) {
  for (const auto& it : v.items)
    if (it.name == name) return it;
  static const QaItem kNone{"none", QaState::kNotApplicable, ""};
  ADD_FAILURE() << "no item " << name;
  return kNone;
}

SimulationOptions Sim(uint64_t seed, double angle_sigma_arcsec = 0.0) {
  SimulationOptions so;
  so.samples_per_position = 100;
  so.sigma = 2e-5;
  so.seed = seed;
  so.angle_sigma_arcsec = angle_sigma_arcsec;
  return so;
}

CalibrationResult FitOf(const Dataset& d, const Config& c = Config()) {
  auto r = FitWithConfig(d, c);
  EXPECT_TRUE(r.ok()) << r.status().message();
  return *r;
}

// The CSV with `offset` added to vx of every row of position `label`.
std::string WithOffset(const std::string& csv, const std::string& label, double offset) {
  std::istringstream in(csv);
  std::string line, out;
  std::getline(in, line);
  out = line + "\n";
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ls(line);
    for (std::string x; std::getline(ls, x, ',');) f.push_back(x);
    if (f.size() == 7 && f[0] == label) f[4] = FormatDouble(std::stod(f[4]) + offset);
    std::string joined;
    for (size_t i = 0; i < f.size(); ++i) joined += (i ? "," : "") + f[i];
    out += joined + "\n";
  }
  return out;
}

// --- SHA-256: the FIPS 180-4 examples (NIST CSRC "SHA256.pdf") -----------------

TEST(Sha256, FipsTestVectors) {
  EXPECT_EQ(Sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(Sha256Hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(Sha256Hex("abcdefghbcdefghicdefghijdefghijkefghijklfghijklmghijklmnhijklmnoijklmnopjk"
                      "lmnopqklmnopqrlmnopqrsmnopqrstnopqrstu"),
            "cf5b16a778af8380036ce59e7b0492370b249b11e8f07a51afac45037afee9d1");
  // One million 'a', fed in uneven pieces (the block boundary inside a piece).
  Sha256 h;
  const std::string piece(997, 'a');
  size_t left = 1000000;
  while (left > 0) {
    const size_t n = std::min(left, piece.size());
    h.Update(piece.data(), n);
    left -= n;
  }
  EXPECT_EQ(h.HexDigest(), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

// --- The verdict in the library -------------------------------------------------

TEST(QaVerdict, AGoodFitPassesEveryCheckThatApplies) {
  const CalibrationResult r =
      FitOf(SimulateDataset(test::QuartzFlexTruth(), EightPositionScheme(), Sim(4)));
  const QaVerdict v = EvaluateQa(r, QaInputs());
  EXPECT_TRUE(v.Passed()) << FormatVerdict(v);
  EXPECT_EQ(Item(v, "convergence").state, QaState::kPass);
  EXPECT_EQ(Item(v, "chi2").state, QaState::kPass);
  EXPECT_EQ(Item(v, "outliers").state, QaState::kPass);
  EXPECT_EQ(Item(v, "observability").state, QaState::kPass);
  EXPECT_EQ(Item(v, "units").state, QaState::kNotApplicable);  // no config
  EXPECT_EQ(Item(v, "limits").state, QaState::kNotApplicable);
}

// 10 arcsec of angle-setting noise the config does not know: chi2 rejects
// the noise model; misfit: estimate puts a component in every sigma, but the
// verdict judges the chi2 before that and fails unless qa.max_misfit accepts it.
TEST(QaVerdict, ChiSquareIsJudgedBeforeTheMisfitComponent) {
  const CalibrationResult r = FitOf(SimulateDataset(
      test::QuartzFlexTruth(), *ResolveScheme("twelve", kOptimalTiltDeg), Sim(5, 10.0)));
  ASSERT_TRUE(r.fit.misfit_applied) << r.fit.misfit_component;
  ASSERT_GT(r.fit.p_value, 1e-3);  // after the misfit component: a normal chi2
  QaInputs in;
  QaVerdict v = EvaluateQa(r, in);
  EXPECT_FALSE(v.Passed());
  EXPECT_EQ(Item(v, "chi2").state, QaState::kFail) << Item(v, "chi2").detail;
  EXPECT_NE(Item(v, "chi2").detail.find("qa.max_misfit not set"), std::string::npos);
  in.policy.max_misfit = 30.0;  // arcsec: accepted
  v = EvaluateQa(r, in);
  EXPECT_EQ(Item(v, "chi2").state, QaState::kPass) << Item(v, "chi2").detail;
  in.policy.max_misfit = 0.5 * r.fit.misfit_value;  // below the estimate: refused
  EXPECT_EQ(Item(EvaluateQa(r, in), "chi2").state, QaState::kFail);
}

TEST(QaVerdict, OutliersFailUnlessAllowed) {
  CalibrationResult r =
      FitOf(SimulateDataset(test::QuartzFlexTruth(), EightPositionScheme(), Sim(4)));
  r.residuals[2].outlier = true;
  QaInputs in;
  EXPECT_EQ(Item(EvaluateQa(r, in), "outliers").state, QaState::kFail);
  in.policy.max_outliers = 1;
  EXPECT_EQ(Item(EvaluateQa(r, in), "outliers").state, QaState::kPass);
}

TEST(QaVerdict, LimitsOfOtherUnitsAreRefused) {
  const CalibrationResult r =
      FitOf(SimulateDataset(test::QuartzFlexTruth(), EightPositionScheme(), Sim(4)));
  Config c;
  c.qa[pid::kBiasX] = {-5e-3, 5e-3, 0.0};
  QaVerdict v = EvaluateQa(r, QaInputsFromConfig(c));
  EXPECT_TRUE(v.Passed()) << FormatVerdict(v);
  ASSERT_EQ(v.limits.size(), 1u);
  // 2.1e-3 in [-5e-3, 5e-3]: 2.9e-3 to the upper limit, 58 % of the half-width.
  EXPECT_NEAR(v.limits[0].margin_percent, 100.0 * (5e-3 - r.calibration.bias[0]) / 5e-3, 1e-9);
  EXPECT_NEAR(v.limits[0].margin_sigma, (5e-3 - r.calibration.bias[0]) / r.Sigma(pid::kBiasX),
              1e-6);
  c.sensor.output_unit = "mA";
  v = EvaluateQa(r, QaInputsFromConfig(c));
  EXPECT_FALSE(v.Passed());
  EXPECT_EQ(Item(v, "units").state, QaState::kFail);
  EXPECT_NE(Item(v, "units").detail.find("refused"), std::string::npos);
  EXPECT_EQ(Item(v, "limits").state, QaState::kFail);
  EXPECT_TRUE(v.limits.empty());
  c.sensor.output_unit = "g";
  c.gravity.unit = "m/s2";
  EXPECT_EQ(Item(EvaluateQa(r, QaInputsFromConfig(c)), "units").state, QaState::kFail);
}

TEST(QaVerdict, AParameterHeldBecauseUnobservableFails) {
  Config c;
  c.model.turntable = {pid::kTiltZero, pid::kTiltAxisLevel, pid::kRotaryNonorth};
  c.model.hold_unobservable = true;
  const CalibrationResult r =
      FitOf(SimulateDataset(test::QuartzFlexTruth(), EightPositionScheme(), Sim(4)), c);
  ASSERT_FALSE(r.held_unobservable.empty());
  const QaVerdict v = EvaluateQa(r, QaInputs());
  EXPECT_EQ(Item(v, "observability").state, QaState::kFail);
  // The key reads back; an older file (without it) is read from the warnings.
  const std::string yaml = ResultToYaml(r);
  auto back = ParseResultYaml(yaml, "r.yaml");
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->held_unobservable, r.held_unobservable);
  std::string old;
  std::istringstream in(yaml);
  for (std::string line; std::getline(in, line);)
    if (line.rfind("held_unobservable:", 0) != 0) old += line + "\n";
  auto older = ParseResultYaml(old, "old.yaml");
  ASSERT_TRUE(older.ok()) << older.status().message();
  EXPECT_EQ(older->held_unobservable, r.held_unobservable);
}

TEST(QaLimitValidate, RefusesAnInvertedRange) {
  EXPECT_FALSE((QaLimit{1.0, 0.0, 0.0}).Validate().ok());
  EXPECT_FALSE((QaLimit{0.0, 1.0, -1.0}).Validate().ok());
  EXPECT_TRUE((QaLimit{0.0, 1.0, 0.1}).Validate().ok());
  auto c = ParseConfigYaml("qa:\n  bias_x: {min: 1, max: 0}\n", "c.yaml");
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.status().message().find("qa.bias_x"), std::string::npos) << c.status().message();
  c = ParseConfigYaml("qa:\n  min_p: 2\n", "c.yaml");
  EXPECT_FALSE(c.ok());
  c = ParseConfigYaml(
      "qa:\n  min_p: 0.01\n  max_outliers: 2\n  max_misfit: 3\n  coverage_factor: 3\n"
      "unit: {serial: SN-1, operator: A. N. Other, local_gravity: 9.80}\n",
      "c.yaml");
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(c->qa_policy.max_outliers, 2);
  EXPECT_EQ(c->qa_policy.coverage_factor, 3.0);
  EXPECT_EQ(c->unit.serial, "SN-1");
  EXPECT_EQ(c->unit.operator_name, "A. N. Other");
}

// --- The alias of what the eight positions cannot see -----------------------------

// The eight-position scheme cannot see tilt_zero: 1 arcsec of it in the truth
// moves the fitted scales with a normal chi2. The notice's alias per arcsec
// is that movement (linearised): compared with two noiseless fits.
TEST(TableNotices, EightPositionsCannotSeeTiltZeroAndTheAliasIsTheFitsShift) {
  SimulationOptions so = Sim(4);
  so.sigma = 1e-9;
  Calibration truth = test::QuartzFlexTruth();
  const CalibrationResult base = FitOf(SimulateDataset(truth, EightPositionScheme(), so));
  truth.table[0] = 20.0 * kArcsecToRad;  // tilt_zero
  const CalibrationResult moved = FitOf(SimulateDataset(truth, EightPositionScheme(), so));
  const std::vector<TableAlias> aliases = UnobservedTableErrors(base);
  const TableAlias* tz = nullptr;
  for (const auto& a : aliases)
    if (a.error == pid::kTiltZero) tz = &a;
  ASSERT_NE(tz, nullptr);
  EXPECT_TRUE(tz->invisible);
  int checked = 0;
  for (const auto& [id, per_arcsec] : tz->per_arcsec) {
    const double shift = (moved.calibration.Get(id) - base.calibration.Get(id)) / 20.0;
    EXPECT_NEAR(per_arcsec, shift, 0.02 * std::abs(shift) + 1e-12) << ParamName(id);
    checked += BlockOf(id) == Block::kScale;
  }
  EXPECT_EQ(checked, 3);
  // The summary and the verdict say so.
  const std::string summary = FormatSummary(base);
  EXPECT_NE(summary.find("cannot see turntable error tilt_zero"), std::string::npos) << summary;
  EXPECT_NE(summary.find("cannot see turntable error rotary_nonorth"), std::string::npos);
  EXPECT_FALSE(EvaluateQa(base, QaInputs()).notices.empty());
}

// --- The uncertainty budget --------------------------------------------------------

TEST(UncertaintyBudget, TypeBPartsFollowTheHandCalculation) {
  SimulationOptions so = Sim(4);
  so.sigma = 1e-9;
  // One averaged row per position: equal weights, as the design's alias has
  // them (the errors chi2 can see leave residuals, and the fit's shift then
  // depends on the weights; each position's own scatter would vary them by
  // ~10%).
  so.samples_per_position = 1;
  // An ideal sensor at its nominal scale: the budget's alias is the design's
  // first-order one (design.h), taken there; at a real sensor's tens of
  // arcsec of misalignment the fit's shift has cross terms of ~5% of it.
  Calibration truth;
  for (ParamId id : AllParams()) truth.Set(id, BlockOf(id) == Block::kScale ? 1.0 : 0.0);
  CalibrationResult r = FitOf(SimulateDataset(truth, EightPositionScheme(), so));
  QaPolicy p;
  p.table_angle_uncertainty_arcsec = 5.0;
  p.table_step_uncertainty_ppm = 3.0;
  p.gravity_uncertainty_ppm = 10.0;
  p.coverage_factor = 2.0;
  // By hand: the fit's shift under 1 arcsec (1 ppm of a step size) of each
  // table error the fit does not estimate, times what the lab declared.
  std::map<ParamId, double> table_sq;
  for (ParamId t : TableParams()) {
    if (r.IndexOf(t) >= 0) continue;
    Calibration shifted = truth;
    shifted.Set(t, IsStepSize(t) ? 1e-6 : kArcsecToRad);
    // Those chi2 can see would make the fit estimate a misfit component
    // (noise.misfit estimate), which reweighs the positions: the alias is
    // the shift of the plain weighted fit.
    Config plain;
    plain.noise.misfit = "none";
    const CalibrationResult s = FitOf(SimulateDataset(shifted, EightPositionScheme(), so), plain);
    const double declared = IsStepSize(t) ? 3.0 : 5.0;
    for (ParamId id : r.estimated)
      table_sq[id] += std::pow(declared * (s.calibration.Get(id) - r.calibration.Get(id)), 2);
  }
  ComputeBudget(p, &r);
  ASSERT_EQ(r.budget.entries.size(), r.estimated.size());
  for (const BudgetEntry& e : r.budget.entries) {
    const double table = std::sqrt(table_sq[e.id]);
    EXPECT_EQ(e.type_a, r.Sigma(e.id));
    if (BlockOf(e.id) == Block::kScale) {
      EXPECT_NEAR(e.gravity, std::abs(r.calibration.Get(e.id)) * 10e-6, 1e-15);
      EXPECT_NEAR(e.table, table, 0.03 * table + 1e-12) << ParamName(e.id);
      EXPECT_GT(e.table, 0.0);
    } else {
      EXPECT_EQ(e.gravity, 0.0);
      EXPECT_NEAR(e.table, table, 0.03 * table + 1e-12) << ParamName(e.id);
    }
    EXPECT_NEAR(e.combined,
                std::sqrt(e.type_a * e.type_a + e.table * e.table + e.gravity * e.gravity +
                          e.temperature * e.temperature),
                1e-15);
    EXPECT_EQ(e.expanded, 2.0 * e.combined);
  }
  // The budget reads back, and a tampered one is refused.
  auto back = ParseResultYaml(ResultToYaml(r), "r.yaml");
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(ResultToYaml(*back), ResultToYaml(r));
  std::string bad = ResultToYaml(r);
  const size_t at = bad.find("expanded: ", bad.find("uncertainty_budget"));
  bad.replace(at, 10, "expanded: 7");
  EXPECT_FALSE(ParseResultYaml(bad, "bad.yaml").ok());
}

TEST(UncertaintyBudget, TemperatureGoesThroughTheFirstOrderCoefficient) {
  CalibrationResult r =
      FitOf(SimulateDataset(test::QuartzFlexTruth(), EightPositionScheme(), Sim(4)));
  r.thermal.t_ref_c = 25.0;
  r.thermal.terms = {{pid::kScaleX, 1, 3e-5}, {pid::kScaleX, 2, 1e-6}};
  QaPolicy p;
  p.temperature_uncertainty_c = 0.5;
  ComputeBudget(p, &r);
  for (const BudgetEntry& e : r.budget.entries)
    EXPECT_EQ(e.temperature, e.id == pid::kScaleX ? 1.5e-5 : 0.0) << ParamName(e.id);
}

// --- Provenance --------------------------------------------------------------------

struct Files {
  test::TempDir dir;
  std::string Good() {
    const std::string p = dir.File("good.csv");
    if (!test::FileExists(p))
      test::WriteText(p, SimulateCsv(test::QuartzFlexTruth(), EightPositionScheme(), Sim(4)));
    return p;
  }
};

TEST(Provenance, EveryInputWithItsSizeAndDigestAndTheUnit) {
  Files f;
  const std::string cfg = f.dir.File("c.yaml");
  test::WriteText(cfg,
                  "noise:\n  sigma: 2e-5\nunit:\n  serial: QF-0042\n  model: QA-3000\n  operator: "
                  "J. Doe\n  turntable_id: TT-7\n  local_gravity: 9.80123\n  gravity_unit: m/s2\n"
                  "  gravity_source: survey 2026\n  ambient_temp_c: 22.5\n");
  setenv("SOURCE_DATE_EPOCH", "86400", 1);
  const std::string out = f.dir.File("r.yaml");
  auto run = test::RunCli("calibrate '" + cfg + "' '" + f.Good() + "' -o '" + out + "' --report '" +
                          f.dir.File("r.html") + "'");
  unsetenv("SOURCE_DATE_EPOCH");
  ASSERT_EQ(run.exit_code, 0) << run.err << run.out;
  auto r = LoadResultFile(out);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const Provenance& p = r->provenance;
  ASSERT_TRUE(p.present);
  EXPECT_EQ(p.abical_version, ABICAL_VERSION);
  EXPECT_EQ(p.git_hash, ABICAL_GIT_HASH);
  EXPECT_EQ(p.run_utc, "1970-01-02T00:00:00Z");
  EXPECT_NE(p.command_line.find("abical calibrate "), std::string::npos) << p.command_line;
  EXPECT_NE(p.command_line.find(out), std::string::npos);
  ASSERT_EQ(p.inputs.size(), 2u);
  for (const InputFile& in : p.inputs) {
    const std::string bytes = test::ReadText(in.path);
    EXPECT_EQ(in.sha256, Sha256Hex(bytes)) << in.path;
    EXPECT_EQ(in.size, static_cast<long long>(bytes.size()));
  }
  EXPECT_EQ(p.inputs[0].role, "config");
  EXPECT_EQ(p.inputs[1].role, "data");
  EXPECT_EQ(p.config_sha256, Sha256Hex(test::ReadText(cfg)));
  EXPECT_EQ(p.unit.serial, "QF-0042");
  EXPECT_EQ(p.unit.operator_name, "J. Doe");
  EXPECT_EQ(p.unit.local_gravity, 9.80123);
  EXPECT_EQ(p.unit.ambient_temp_c, 22.5);
  // Round trip, and the report's header shows it.
  EXPECT_EQ(ResultToYaml(*ParseResultYaml(ResultToYaml(*r), "x")), ResultToYaml(*r));
  const std::string html = test::ReadText(f.dir.File("r.html"));
  for (const char* s : {"QF-0042", "J. Doe", "TT-7", "survey 2026", ABICAL_GIT_HASH})
    EXPECT_NE(html.find(s), std::string::npos) << s;
  EXPECT_NE(html.find(p.inputs[1].sha256), std::string::npos);
  // A digest that is not one is refused.
  std::string bad = test::ReadText(out);
  const size_t at = bad.find("sha256: \"") + 9;
  bad[at] = 'z';
  EXPECT_FALSE(ParseResultYaml(bad, "bad.yaml").ok());
}

TEST(Provenance, WithoutSourceDateEpochTheRunTimeIsNow) {
  Files f;
  const std::string cfg = f.dir.File("c.yaml");
  test::WriteText(cfg, "noise:\n  sigma: 2e-5\n");
  unsetenv("SOURCE_DATE_EPOCH");
  auto run =
      test::RunCli("calibrate '" + cfg + "' '" + f.Good() + "' -o '" + f.dir.File("r.yaml") + "'");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  auto r = LoadResultFile(f.dir.File("r.yaml"));
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->provenance.run_utc.size(), 20u) << r->provenance.run_utc;
  EXPECT_GE(r->provenance.run_utc, std::string("2026-"));
}

// An old result file (no provenance, no gravity_unit, no budget) still loads.
TEST(Provenance, AResultWithoutTheNewKeysStillLoads) {
  const CalibrationResult r =
      FitOf(SimulateDataset(test::QuartzFlexTruth(), EightPositionScheme(), Sim(4)));
  std::string old;
  std::istringstream in(ResultToYaml(r));
  for (std::string line; std::getline(in, line);)
    if (line.rfind("gravity_unit:", 0) != 0) old += line + "\n";
  auto back = ParseResultYaml(old, "old.yaml");
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->gravity_unit, "g");
  EXPECT_FALSE(back->provenance.present);
}

// --- Each check through calibrate --report, report and compare ---------------------

struct CliCase {
  test::TempDir dir;
  std::string cfg;
  std::string Calibrate(const std::string& csv, const std::string& extra, int* exit_code) {
    const std::string data = dir.File("d.csv"), out = dir.File("r" + std::to_string(n_) + ".yaml");
    ++n_;
    test::WriteText(data, csv);
    auto run = test::RunCli("calibrate '" + cfg + "' '" + data + "' -o '" + out + "' --report '" +
                            dir.File("c.html") + "' " + extra);
    *exit_code = run.exit_code;
    last_out = run.out + run.err;
    return out;
  }
  int Report(const std::string& result, const std::string& config) {
    auto run = test::RunCli("report '" + result + "' -o '" + dir.File("r.html") + "' --no-plots" +
                            (config.empty() ? "" : " --config '" + config + "'"));
    last_out = run.out + run.err;
    return run.exit_code;
  }
  int Compare(const std::string& a, const std::string& b, const std::string& config = "") {
    auto run = test::RunCli("compare '" + a + "' '" + b + "'" +
                            (config.empty() ? "" : " --config '" + config + "'"));
    last_out = run.out + run.err;
    return run.exit_code;
  }
  std::string last_out;
  int n_ = 0;
};

TEST(QaCli, AFailingChiSquareFailsAllThreeCommands) {
  CliCase c;
  c.cfg = c.dir.File("c.yaml");
  test::WriteText(c.cfg, "noise:\n  sigma: 2e-5\n");
  int rc = -1;
  const std::string good =
      c.Calibrate(SimulateCsv(test::QuartzFlexTruth(), EightPositionScheme(), Sim(4)), "", &rc);
  ASSERT_EQ(rc, 0) << c.last_out;
  const std::string bad = c.Calibrate(
      SimulateCsv(test::QuartzFlexTruth(), EightPositionScheme(), Sim(6, 15.0)), "", &rc);
  EXPECT_EQ(rc, 1) << c.last_out;
  EXPECT_NE(c.last_out.find("FAIL chi2"), std::string::npos) << c.last_out;
  EXPECT_EQ(c.Report(bad, c.cfg), 1) << c.last_out;
  EXPECT_EQ(c.Report(good, c.cfg), 0) << c.last_out;
  EXPECT_EQ(c.Compare(good, bad), 1) << c.last_out;
  EXPECT_NE(c.last_out.find("new result: QA FAIL"), std::string::npos) << c.last_out;
  EXPECT_EQ(c.Compare(good, good), 0) << c.last_out;
}

TEST(QaCli, AnOutlierFailsAllThreeCommandsUnlessAllowed) {
  CliCase c;
  c.cfg = c.dir.File("c.yaml");
  test::WriteText(c.cfg, "noise:\n  sigma: 2e-5\n  misfit: none\n");
  int rc = -1;
  const std::string csv = SimulateCsv(test::QuartzFlexTruth(), EightPositionScheme(), Sim(4));
  const std::string good = c.Calibrate(csv, "", &rc);
  ASSERT_EQ(rc, 0) << c.last_out;
  const std::string bad = c.Calibrate(WithOffset(csv, "3", 2e-4), "", &rc);
  EXPECT_EQ(rc, 1) << c.last_out;
  EXPECT_NE(c.last_out.find("FAIL outliers"), std::string::npos) << c.last_out;
  EXPECT_EQ(c.Report(bad, c.cfg), 1);
  EXPECT_EQ(c.Compare(good, bad), 1);
  auto r = LoadResultFile(bad);
  ASSERT_TRUE(r.ok());
  int outliers = 0;
  for (const auto& p : r->residuals) outliers += p.outlier;
  ASSERT_GE(outliers, 1);
  // Allowed outliers: that check passes (chi2 still fails: exit 1 all the same).
  const std::string lax = c.dir.File("lax.yaml");
  test::WriteText(lax, "noise:\n  sigma: 2e-5\n  misfit: none\nqa:\n  max_outliers: " +
                           std::to_string(outliers) + "\n");
  c.Report(bad, lax);
  EXPECT_EQ(c.last_out.find("FAIL outliers"), std::string::npos) << c.last_out;
  EXPECT_NE(c.last_out.find("pass outliers"), std::string::npos) << c.last_out;
}

TEST(QaCli, AUnitMismatchRefusesTheLimitsAndCompareRefusesOtherUnits) {
  CliCase c;
  c.cfg = c.dir.File("c.yaml");
  test::WriteText(c.cfg, "noise:\n  sigma: 2e-5\nqa:\n  bias_x: {min: -0.005, max: 0.005}\n");
  int rc = -1;
  const std::string csv = SimulateCsv(test::QuartzFlexTruth(), EightPositionScheme(), Sim(4));
  const std::string good = c.Calibrate(csv, "", &rc);
  ASSERT_EQ(rc, 0) << c.last_out;
  const std::string ma = c.dir.File("ma.yaml");
  test::WriteText(ma,
                  "sensor: {output_unit: mA, nominal_scale: 1}\nqa:\n  bias_x: {min: -5, max: "
                  "5}\n");
  EXPECT_EQ(c.Report(good, ma), 1);
  EXPECT_NE(c.last_out.find("FAIL units"), std::string::npos) << c.last_out;
  EXPECT_NE(c.last_out.find("refused"), std::string::npos) << c.last_out;
  EXPECT_EQ(c.Compare(good, good, ma), 1) << c.last_out;
  // calibrate takes the config's units: its own limits always match. A result
  // in mA against one in g: compare refuses (exit 2).
  c.cfg = ma;
  const std::string in_ma = c.Calibrate(csv, "", &rc);
  ASSERT_EQ(rc, 0) << c.last_out;
  EXPECT_EQ(c.Compare(good, in_ma), 2) << c.last_out;
  EXPECT_NE(c.last_out.find("different units"), std::string::npos) << c.last_out;
}

TEST(QaCli, AParameterHeldBecauseUnobservableFailsAllThreeCommands) {
  CliCase c;
  c.cfg = c.dir.File("c.yaml");
  test::WriteText(c.cfg, "noise:\n  sigma: 2e-5\n");
  int rc = -1;
  const std::string csv = SimulateCsv(test::QuartzFlexTruth(), EightPositionScheme(), Sim(4));
  const std::string good = c.Calibrate(csv, "", &rc);
  ASSERT_EQ(rc, 0) << c.last_out;
  const std::string held = c.Calibrate(
      csv, "--turntable tilt_zero,tilt_axis_level,rotary_nonorth --hold-unobservable", &rc);
  EXPECT_EQ(rc, 1) << c.last_out;
  EXPECT_NE(c.last_out.find("FAIL observability"), std::string::npos) << c.last_out;
  EXPECT_EQ(c.Report(held, ""), 1);
  EXPECT_EQ(c.Compare(good, held), 1);
}

TEST(QaCli, CompareWarnsWhenTheSerialNumbersDiffer) {
  CliCase c;
  const std::string csv = SimulateCsv(test::QuartzFlexTruth(), EightPositionScheme(), Sim(4));
  int rc = -1;
  c.cfg = c.dir.File("a.yaml");
  test::WriteText(c.cfg, "noise:\n  sigma: 2e-5\nunit: {serial: A-1}\n");
  const std::string a = c.Calibrate(csv, "", &rc);
  ASSERT_EQ(rc, 0) << c.last_out;
  c.cfg = c.dir.File("b.yaml");
  test::WriteText(c.cfg, "noise:\n  sigma: 2e-5\nunit: {serial: B-2}\n");
  const std::string b = c.Calibrate(csv, "", &rc);
  ASSERT_EQ(rc, 0) << c.last_out;
  EXPECT_EQ(c.Compare(a, b), 0) << c.last_out;
  EXPECT_NE(c.last_out.find("serial numbers differ"), std::string::npos) << c.last_out;
  EXPECT_EQ(c.Compare(a, a), 0);
  EXPECT_EQ(c.last_out.find("serial numbers differ"), std::string::npos) << c.last_out;
}

// The certificate: report --pdf prints the page with headless Chromium where
// it is installed (the PDF's first page rendered and checked non-blank), and
// says clearly what is missing where it is not.
TEST(Certificate, ReportPrintsAPdfWithChromium) {
  Files f;
  const std::string cfg = f.dir.File("c.yaml");
  test::WriteText(cfg, "noise:\n  sigma: 2e-5\nunit: {serial: QF-7, operator: J. Doe}\n");
  auto run =
      test::RunCli("calibrate '" + cfg + "' '" + f.Good() + "' -o '" + f.dir.File("r.yaml") + "'");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  run = test::RunCli("report '" + f.dir.File("r.yaml") + "' -o '" + f.dir.File("r.html") +
                     "' --config '" + cfg + "' --pdf '" + f.dir.File("cert.pdf") + "'");
  const std::string html = test::ReadText(f.dir.File("r.html"));
  EXPECT_NE(html.find("@page{size:A4"), std::string::npos);
  EXPECT_NE(html.find("calibrated by"), std::string::npos);
  EXPECT_NE(html.find("checked by"), std::string::npos);
  EXPECT_NE(html.find("Uncertainty budget"), std::string::npos);
  if (std::system("command -v chromium >/dev/null 2>&1") != 0) {
    EXPECT_EQ(run.exit_code, 2) << run.out << run.err;
    EXPECT_NE(run.err.find("--pdf needs headless Chromium"), std::string::npos) << run.err;
    EXPECT_FALSE(test::FileExists(f.dir.File("cert.pdf")));
    GTEST_SKIP() << "no chromium: the refusal was checked";
  }
  ASSERT_EQ(run.exit_code, 0) << run.out << run.err;
  const std::string pdf = test::ReadText(f.dir.File("cert.pdf"));
  ASSERT_GT(pdf.size(), 5000u);
  EXPECT_EQ(pdf.rfind("%PDF-", 0), 0u);
  if (std::system("command -v pdftoppm >/dev/null 2>&1") != 0) return;
  // Page 1 as a greyscale image: some ink on it (not a blank page).
  const std::string cmd = "pdftoppm -gray -r 30 -f 1 -l 1 '" + f.dir.File("cert.pdf") + "' '" +
                          f.dir.File("page") + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  std::string pgm;
  for (const std::string& name : test::ListDir(f.dir.path()))
    if (name.rfind("page", 0) == 0) pgm = test::ReadText(f.dir.File(name));
  ASSERT_GT(pgm.size(), 1000u);
  size_t dark = 0;
  for (size_t i = pgm.size() / 2; i < pgm.size(); ++i)
    dark += static_cast<unsigned char>(pgm[i]) < 128;
  EXPECT_GT(dark, 50u);
}

// The thermal coefficients with sigma, t_ref_c stated, in the summary and the
// report, and each parameter against temperature with its 1 sigma band.
TEST(ThermalInReport, CoefficientsWithSigmaAndTRefAndAPlot) {
  CalibrationResult r =
      FitOf(SimulateDataset(test::QuartzFlexTruth(), EightPositionScheme(), Sim(4)));
  const int n0 = static_cast<int>(r.estimated.size());
  r.model = "thermal";
  r.thermal.t_ref_c = 25.0;
  r.thermal.terms = {{pid::kScaleX, 1, 3e-5}};
  r.thermal.cov_estimated = Eigen::MatrixXd::Zero(n0 + 1, n0 + 1);
  r.thermal.cov_estimated.topLeftCorner(n0, n0) = r.cov_estimated;
  r.thermal.cov_estimated(n0, n0) = 4e-12;  // sigma 2e-6 per degC
  r.thermal.plateaus = {{20.0, 8, 0.1}, {40.0, 8, 0.1}};
  const std::string summary = FormatSummary(r);
  EXPECT_NE(summary.find("t_ref_c = 25.000"), std::string::npos) << summary;
  EXPECT_NE(summary.find("scale_x_t1"), std::string::npos) << summary;
  EXPECT_NE(summary.find("2e-06"), std::string::npos) << summary;
  const std::string html = RenderReport(r, ReportOptions()).html;
  EXPECT_NE(html.find("t_ref_c = 25.000"), std::string::npos);
  EXPECT_NE(html.find("scale_x_t1"), std::string::npos);
  EXPECT_NE(html.find("scale_x against temperature"), std::string::npos);
  EXPECT_NE(html.find("+1σ"), std::string::npos);
}

// A turntable error estimated in only one of two results is a table
// property, never sensor drift.
TEST(CompareTable, ATableErrorInOnlyOneResultIsATableProperty) {
  const Dataset d =
      SimulateDataset(test::QuartzFlexTruth(), *ResolveScheme("twelve", kOptimalTiltDeg), Sim(7));
  const CalibrationResult plain = FitOf(d);
  Config c;
  c.model.turntable = {pid::kTiltAxisLevel};
  CalibrationResult with = FitOf(d, c);
  ASSERT_GE(with.IndexOf(pid::kTiltAxisLevel), 0);
  // Make the table error large against its sigma: it must still not count as drift.
  with.calibration.Set(pid::kTiltAxisLevel, 50.0 * with.Sigma(pid::kTiltAxisLevel));
  auto rep = CompareResults(plain, with, DriftOptions());
  ASSERT_TRUE(rep.ok()) << rep.status().message();
  bool seen = false;
  for (const ParamDrift& p : rep->params) {
    if (p.id != pid::kTiltAxisLevel) continue;
    seen = true;
    EXPECT_TRUE(p.table_property);
    EXPECT_FALSE(p.significant);
    EXPECT_GT(std::abs(p.z), 10.0);
  }
  EXPECT_TRUE(seen);
  EXPECT_NE(FormatDrift(*rep, with).find("a property of the turntable, not sensor drift"),
            std::string::npos);
}

// gravity_norm: |a| - g per still interval before and after calibration. A
// calibration with scale_x 1.001 (else identity) and zero residuals: along x
// the reading over the nominal scale is 1000 ug long, the calibrated one 0.
TEST(GravityNormInReport, NormBeforeAndAfterPerInterval) {
  CalibrationResult r =
      FitOf(SimulateDataset(test::QuartzFlexTruth(), EightPositionScheme(), Sim(4)));
  r.model = "gravity_norm";
  r.calibration = Calibration();
  r.calibration.scale = {1.001, 1.0, 1.0};
  r.residuals.resize(3);
  const Eigen::Vector3d dirs[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, -1}};
  for (int k = 0; k < 3; ++k) {
    r.residuals[k] = PositionResidual();
    r.residuals[k].label = "s" + std::to_string(k + 1);
    r.residuals[k].gravity_direction = dirs[k];
    r.residuals[k].count = 100;
  }
  ReportOptions o;
  o.gravity_local = 1.0;
  const std::string html = RenderReport(r, o).html;
  EXPECT_NE(html.find("|a| − g per still interval, before and after calibration"),
            std::string::npos);
  EXPECT_NE(html.find("<td class=\"l\">s1</td><td>+1000.0</td><td>+0.0</td>"), std::string::npos)
      << html.substr(html.find("Gravity norm"), 800);
  EXPECT_NE(html.find("<td class=\"l\">s2</td><td>+0.0</td><td>+0.0</td>"), std::string::npos);
  EXPECT_EQ(html.find("assumed: pass --config"), std::string::npos);
  EXPECT_NE(RenderReport(r, ReportOptions()).html.find("assumed: pass --config"),
            std::string::npos);
}

TEST(ApplyColumns, TimeAndTemperatureAreCarriedThrough) {
  test::TempDir dir;
  const CalibrationResult r =
      FitOf(SimulateDataset(test::QuartzFlexTruth(), EightPositionScheme(), Sim(4)));
  test::WriteText(dir.File("d.csv"),
                  "position,tilt_deg,rotary_deg,time_s,temp_c,vx,vy,vz\n"
                  "a,0,0,12.5,23.25,0.0021,1.2473,0.0008\n"
                  "b,0,90,13.5,23.5,-1.2483,-0.0014,0.0008\n");
  auto out = ApplyCalibrationCsv(r, dir.File("d.csv"), ApplyOptions());
  ASSERT_TRUE(out.ok()) << out.status().message();
  std::istringstream in(*out);
  std::string header, row;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("position,tilt_deg,rotary_deg,fx_g,", 0), 0u) << header;
  EXPECT_EQ(header.substr(header.size() - 14), ",time_s,temp_c") << header;
  std::getline(in, row);
  EXPECT_EQ(row.substr(row.size() - 11), ",12.5,23.25") << row;
  std::getline(in, row);
  EXPECT_EQ(row.substr(row.size() - 10), ",13.5,23.5") << row;
}

// Every other input column reaches the output, in the input's order and text,
// so that each output row can be joined to its input row: quoted fields, a
// ';' file's commas, units in the names, a name the output uses itself.
TEST(ApplyColumns, EveryOtherInputColumnIsCarriedThroughAsWritten) {
  test::TempDir dir;
  const CalibrationResult r =
      FitOf(SimulateDataset(test::QuartzFlexTruth(), EightPositionScheme(), Sim(4)));
  test::WriteText(dir.File("d.csv"),
                  "sample;vx;note;vy;vz;Depth [m];fx_g\n"
                  "17;0.0021;\"ok; \"\"steady\"\"\";1.2473;0.0008;1520,5;x\n"
                  "18;-1.2483;a,b;-0.0014;0.0008;1521;y\n");
  auto out = ApplyCalibrationCsv(r, dir.File("d.csv"), ApplyOptions());
  ASSERT_TRUE(out.ok()) << out.status().message();
  std::istringstream in(*out);
  std::string header, row1, row2;
  std::getline(in, header);
  std::getline(in, row1);
  std::getline(in, row2);
  EXPECT_EQ(header.rfind("fx_g,fy_g,fz_g,", 0), 0u) << header;
  const std::string carried = ",sample,note,Depth [m],input_fx_g";
  ASSERT_GE(header.size(), carried.size());
  EXPECT_EQ(header.substr(header.size() - carried.size()), carried) << header;
  const std::string c1 = ",17,\"ok; \"\"steady\"\"\",\"1520,5\",x";
  ASSERT_GE(row1.size(), c1.size());
  EXPECT_EQ(row1.substr(row1.size() - c1.size()), c1) << row1;
  const std::string c2 = ",18,\"a,b\",1521,y";
  ASSERT_GE(row2.size(), c2.size());
  EXPECT_EQ(row2.substr(row2.size() - c2.size()), c2) << row2;
  // The corrected values are those of the same readings without the extras.
  test::WriteText(dir.File("plain.csv"), "vx,vy,vz\n0.0021,1.2473,0.0008\n");
  auto plain = ApplyCalibrationCsv(r, dir.File("plain.csv"), ApplyOptions());
  ASSERT_TRUE(plain.ok()) << plain.status().message();
  const std::string plain_row = plain->substr(plain->find('\n') + 1);
  EXPECT_EQ(row1.substr(0, row1.size() - c1.size()) + "\n", plain_row);
}

}  // namespace
}  // namespace abical
