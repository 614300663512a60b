// The split check (split_check.h): two halves of one log must agree.
#include "abical/calibrate.h"
#include "abical/result.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>

#include <gtest/gtest.h>

#include "abical/report.h"
#include "abical/simulate.h"
#include "test_schemes.h"
#include "test_support.h"

namespace abical {
namespace {

constexpr int kPositions = 32;

using test::RandomScheme;

Observations PositionsOf(Dataset data) {
  Observations obs;
  obs.kind = InputKind::kPositions;
  obs.data = std::move(data);
  return obs;
}

SimulationOptions Sim(uint64_t seed) {
  SimulationOptions so;
  so.samples_per_position = 100;
  so.sigma = 2e-5;
  so.seed = seed;
  return so;
}

// The log with bias_x of the second half (positions kPositions/2 + 1 ...)
// moved by `jump`.
Dataset WithBiasJump(const Dataset& data, double jump) {
  Dataset out = data;
  for (size_t k = out.positions.size() / 2; k < out.positions.size(); ++k)
    out.positions[k].mean[0] += jump;
  return out;
}

// The sigma of bias_x of a half (the first half by time, fitted alone).
double HalfBiasSigma(const Dataset& data) {
  Dataset half = data;
  half.positions.resize(data.positions.size() / 2);
  auto r = FitWithConfig(half, Config());
  EXPECT_TRUE(r.ok()) << r.status().message();
  return r.ok() ? r->Sigma(pid::kBiasX) : 0.0;
}

TEST(SplitCheck, ConsistentSimulatedLogPasses) {
  const Dataset data =
      SimulateDataset(test::QuartzFlexTruth(), RandomScheme(kPositions, 7), Sim(11));
  auto check = CheckSplit(PositionsOf(data), Config());
  ASSERT_TRUE(check.ok()) << check.status().message();
  ASSERT_EQ(check->splits.size(), 2u);
  EXPECT_EQ(check->splits[0].kind, "time");
  EXPECT_EQ(check->splits[1].kind, "alternate");
  for (const SplitHalves& s : check->splits) {
    EXPECT_TRUE(s.made) << s.kind << ": " << s.problem;
    EXPECT_EQ(s.positions_a, kPositions / 2);
    EXPECT_EQ(s.positions_b, kPositions / 2);
    EXPECT_EQ(s.drift.chi2_dof, 12) << s.kind;
    EXPECT_GE(s.drift.chi2_p_value, 1e-3) << s.kind;
    EXPECT_LE(s.max_abs_z, 4.0) << s.kind;
    EXPECT_TRUE(s.consistent) << s.kind;
  }
  EXPECT_EQ(check->Verdict(), "consistent");
  EXPECT_TRUE(check->Passed());
}

// The statistic against the sigma the fits report: over repeats without a
// change, each split's joint chi2 is chi2(12) (mean 12, sd sqrt(24)), so its
// mean over 100 repeats is 12 +- 0.49; 4 sd of that mean is the tolerance.
TEST(SplitCheck, JointChiSquareOfAConsistentLogIsChiSquareOfTwelve) {
  constexpr int kRepeats = 100;
  const Scheme scheme = RandomScheme(kPositions, 7);
  double sum[2] = {0.0, 0.0};
  int failed[2] = {0, 0};
  for (int t = 0; t < kRepeats; ++t) {
    auto check = CheckSplit(
        PositionsOf(SimulateDataset(test::QuartzFlexTruth(), scheme, Sim(1000 + t))), Config());
    ASSERT_TRUE(check.ok()) << check.status().message();
    for (int s = 0; s < 2; ++s) {
      ASSERT_TRUE(check->splits[s].made) << check->splits[s].problem;
      sum[s] += check->splits[s].drift.chi2;
      failed[s] += !check->splits[s].consistent;
    }
  }
  const double tol = 4.0 * std::sqrt(24.0 / kRepeats);
  for (int s = 0; s < 2; ++s) {
    EXPECT_NEAR(sum[s] / kRepeats, 12.0, tol) << (s == 0 ? "time" : "alternate");
    // A false alarm needs p < 0.001 or a |z| > 4 among 12 (about 0.2% per
    // split): more than 3 in 100 would mean the check is not what it says.
    EXPECT_LE(failed[s], 3) << (s == 0 ? "time" : "alternate");
  }
}

TEST(SplitCheck, BiasJumpOfTenSigmaInTheSecondHalfFails) {
  const Dataset clean =
      SimulateDataset(test::QuartzFlexTruth(), RandomScheme(kPositions, 7), Sim(11));
  const double sigma = HalfBiasSigma(clean);
  ASSERT_GT(sigma, 0.0);
  auto check = CheckSplit(PositionsOf(WithBiasJump(clean, 10.0 * sigma)), Config());
  ASSERT_TRUE(check.ok()) << check.status().message();
  const SplitHalves& time = check->splits[0];
  ASSERT_TRUE(time.made) << time.problem;
  EXPECT_FALSE(time.consistent);
  EXPECT_EQ(time.worst_id, pid::kBiasX);
  // 10 sigma of a half, against sqrt(2) sigma of the difference.
  EXPECT_GT(time.max_abs_z, 4.0);
  EXPECT_LT(time.drift.chi2_p_value, 1e-3);
  EXPECT_EQ(check->Verdict(), "inconsistent");
  EXPECT_FALSE(check->Passed());
  EXPECT_NE(FormatSplitCheck(*check).find("INCONSISTENT"), std::string::npos);
}

TEST(SplitCheck, EightPositionsCannotBeSplitAndSaySo) {
  const Dataset data = SimulateDataset(test::QuartzFlexTruth(), EightPositionScheme(), Sim(3));
  auto check = CheckSplit(PositionsOf(data), Config());
  ASSERT_TRUE(check.ok()) << check.status().message();
  for (const SplitHalves& s : check->splits) {
    EXPECT_FALSE(s.made) << s.kind;
    EXPECT_NE(s.problem.find("could not be calibrated"), std::string::npos) << s.problem;
    const char* half = s.kind == "time" ? "half by time" : "odd positions";
    EXPECT_NE(s.problem.find(half), std::string::npos) << s.problem;
  }
  EXPECT_EQ(check->Verdict(), "undetermined");
  EXPECT_FALSE(check->Passed());
  EXPECT_NE(FormatSplitCheck(*check).find("UNDETERMINED"), std::string::npos);
}

TEST(SplitCheck, RefusesABadConfigAndBadOptions) {
  const Dataset data =
      SimulateDataset(test::QuartzFlexTruth(), RandomScheme(kPositions, 7), Sim(11));
  Config c;
  c.model.type = "quadratic";
  auto check = CheckSplit(PositionsOf(data), c);
  ASSERT_FALSE(check.ok());
  EXPECT_EQ(check.status().code(), StatusCode::kInvalidInput);
  SplitCheckOptions o;
  o.min_p_value = 0.0;
  EXPECT_FALSE(CheckSplit(PositionsOf(data), Config(), o).ok());
}

TEST(SplitCheck, YamlReadsBackAndAResultFileWithItStillLoads) {
  const Dataset clean =
      SimulateDataset(test::QuartzFlexTruth(), RandomScheme(kPositions, 7), Sim(11));
  const Observations obs = PositionsOf(WithBiasJump(clean, 10.0 * HalfBiasSigma(clean)));
  auto check = CheckSplit(obs, Config());
  ASSERT_TRUE(check.ok());
  auto result = Calibrate(obs, Config());
  ASSERT_TRUE(result.ok());
  const std::string text = ResultFileText(*result, obs) + SplitCheckToYaml(*check);
  auto loaded = ParseResultYaml(text, "r.yaml");
  ASSERT_TRUE(loaded.ok()) << loaded.status().message();
  auto back = ParseSplitCheckYaml(text, "r.yaml");
  ASSERT_TRUE(back.ok()) << back.status().message();
  ASSERT_TRUE(back->has_value());
  const SplitCheck& b = **back;
  EXPECT_EQ(b.Verdict(), check->Verdict());
  ASSERT_EQ(b.splits.size(), 2u);
  for (int s = 0; s < 2; ++s) {
    EXPECT_EQ(b.splits[s].kind, check->splits[s].kind);
    EXPECT_EQ(b.splits[s].consistent, check->splits[s].consistent);
    EXPECT_EQ(b.splits[s].drift.chi2, check->splits[s].drift.chi2);
    EXPECT_EQ(b.splits[s].max_abs_z, check->splits[s].max_abs_z);
    EXPECT_EQ(b.splits[s].worst_id, check->splits[s].worst_id);
    EXPECT_EQ(b.splits[s].drift.params.size(), 12u);
  }
  // Without the section: none; a section of the wrong shape: its line.
  auto none = ParseSplitCheckYaml(ResultFileText(*result, obs), "r.yaml");
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(none->has_value());
  auto bad = ParseSplitCheckYaml(
      "abical_result: 1\nsplit_check:\n  splits:\n    - kind: "
      "sideways\n      made: false\n",
      "r.yaml");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("r.yaml:4"), std::string::npos) << bad.status().message();
}

TEST(SplitCheck, ReportShowsTheSplitCheck) {
  const Dataset clean =
      SimulateDataset(test::QuartzFlexTruth(), RandomScheme(kPositions, 7), Sim(11));
  const Observations obs = PositionsOf(WithBiasJump(clean, 10.0 * HalfBiasSigma(clean)));
  auto check = CheckSplit(obs, Config());
  auto result = Calibrate(obs, Config());
  ASSERT_TRUE(check.ok() && result.ok());
  ReportOptions o;
  EXPECT_EQ(RenderReport(*result, o).html.find("Split check"), std::string::npos);
  o.split_check = &*check;
  const std::string html = RenderReport(*result, o).html;
  EXPECT_NE(html.find("<h2>Split check</h2>"), std::string::npos);
  EXPECT_NE(html.find("INCONSISTENT"), std::string::npos);
}

// The CLI: a positions CSV of the random scheme, once clean and once with
// the jump added to vx of the second half's rows.
std::string CsvWithJump(const std::string& csv, double jump) {
  std::istringstream in(csv);
  std::string line, out;
  std::getline(in, line);
  out += line + "\n";  // position,tilt_deg,rotary_deg,time_s,vx,vy,vz
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    if (std::stoi(f[0]) > kPositions / 2) {
      char b[64];
      std::snprintf(b, sizeof(b), "%.12g", std::stod(f[4]) + jump);
      f[4] = b;
    }
    for (size_t i = 0; i < f.size(); ++i) out += (i ? "," : "") + f[i];
    out += "\n";
  }
  return out;
}

TEST(SplitCheckCli, ExitCodesOutputFileAndCalibrateSection) {
  test::TempDir dir;
  const Scheme scheme = RandomScheme(kPositions, 7);
  const std::string csv = SimulateCsv(test::QuartzFlexTruth(), scheme, Sim(11));
  test::WriteText(dir.File("clean.csv"), csv);
  const double sigma = HalfBiasSigma(SimulateDataset(test::QuartzFlexTruth(), scheme, Sim(11)));
  test::WriteText(dir.File("jump.csv"), CsvWithJump(csv, 10.0 * sigma));
  test::WriteText(dir.File("c.yaml"), "");

  auto ok = test::RunCli("check-split " + dir.File("c.yaml") + " " + dir.File("clean.csv") +
                         " -o " + dir.File("s.yaml"));
  EXPECT_EQ(ok.exit_code, 0) << ok.out << ok.err;
  EXPECT_NE(ok.out.find("split check: consistent"), std::string::npos) << ok.out;
  auto s = ParseSplitCheckYaml(test::ReadText(dir.File("s.yaml")), "s.yaml");
  ASSERT_TRUE(s.ok() && s->has_value()) << test::ReadText(dir.File("s.yaml"));
  EXPECT_TRUE((*s)->Passed());

  auto bad = test::RunCli("check-split " + dir.File("c.yaml") + " " + dir.File("jump.csv") +
                          " -o " + dir.File("j.yaml"));
  EXPECT_EQ(bad.exit_code, 1) << bad.out << bad.err;
  EXPECT_NE(bad.out.find("INCONSISTENT"), std::string::npos) << bad.out;
  EXPECT_TRUE(test::FileExists(dir.File("j.yaml")));

  // calibrate --split-check: the result has the section, loads, and the
  // report made from it shows it; exit 1 as the halves disagree.
  auto cal =
      test::RunCli("calibrate " + dir.File("c.yaml") + " " + dir.File("jump.csv") +
                   " --split-check -o " + dir.File("r.yaml") + " --report " + dir.File("r.html"));
  EXPECT_EQ(cal.exit_code, 1) << cal.out << cal.err;
  const std::string result_text = test::ReadText(dir.File("r.yaml"));
  EXPECT_NE(result_text.find("\nsplit_check:"), std::string::npos);
  EXPECT_TRUE(LoadResultFile(dir.File("r.yaml")).ok());
  EXPECT_NE(test::ReadText(dir.File("r.html")).find("<h2>Split check</h2>"), std::string::npos);
  // The same verdict as calibrate's (qa.h): the split check is one of its checks.
  auto rep = test::RunCli("report " + dir.File("r.yaml") + " -o " + dir.File("r2.html"));
  EXPECT_EQ(rep.exit_code, 1) << rep.err;
  EXPECT_EQ(rep.exit_code, cal.exit_code);
  EXPECT_NE(test::ReadText(dir.File("r2.html")).find("INCONSISTENT"), std::string::npos);

  auto clean_cal = test::RunCli("calibrate " + dir.File("c.yaml") + " " + dir.File("clean.csv") +
                                " --split-check");
  EXPECT_EQ(clean_cal.exit_code, 0) << clean_cal.out << clean_cal.err;
}

TEST(SplitCheckCli, BadInputIsExitTwoWithNoOutput) {
  test::TempDir dir;
  test::WriteText(dir.File("c.yaml"), "model:\n  type: quadratic\n");
  test::WriteText(dir.File("d.csv"), "position,tilt_deg,rotary_deg,vx,vy,vz\n1,0,0,1,2\n");
  auto run = test::RunCli("check-split " + dir.File("c.yaml") + " " + dir.File("d.csv") + " -o " +
                          dir.File("s.yaml"));
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_FALSE(test::FileExists(dir.File("s.yaml")));
  test::WriteText(dir.File("c.yaml"), "");
  run = test::RunCli("check-split " + dir.File("c.yaml") + " " + dir.File("d.csv") + " -o " +
                     dir.File("s.yaml"));
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.err.find("d.csv:2"), std::string::npos) << run.err;
  EXPECT_FALSE(test::FileExists(dir.File("s.yaml")));
  run = test::RunCli("check-split " + dir.File("c.yaml"));
  EXPECT_EQ(run.exit_code, 2);
  run = test::RunCli("check-split " + dir.File("c.yaml") + " " + dir.File("d.csv") + " --z -1");
  EXPECT_EQ(run.exit_code, 2);
}

// The peer logs (../shared/peers): the verdict, printed for the docs.
void PrintVerdict(const std::string& name, const SplitCheck& c) {
  std::printf("%s: split check %s\n%s", name.c_str(), c.Verdict().c_str(),
              FormatSplitCheck(c).c_str());
}

// The acceptance test on real data: each peer log cut into two
// halves (by time, and by alternate holds) gives two calibrations that
// `compare` finds consistent (joint p >= 0.001, every |z| <= 4). It needs
// both the still detection that finds every hold and sigma that include the
// misfit the noise model alone leaves out (noise.misfit: estimate, the
// default): with the given noise alone the halves disagree (chi2 151 for 9 on
// this log, 2951 for 9 on CK-Explorer, measured before).
TEST(SplitCheckPeerLogs, ImuTkXsensLogHalvesAgree) {
  const std::string path = test::SharedDir() + "/peers/imu_tk/xsens_acc.mat";
  if (!test::FileExists(path)) GTEST_SKIP() << path << " is absent";
  auto c = ParseConfigYaml(
      "ingest:\n  orientation: unknown\n  format: imu_tk\ngravity:\n"
      "  local: 9.81744\n  unit: m/s2\nsensor:\n  output_unit: counts\n",
      "imu_tk.yaml");
  ASSERT_TRUE(c.ok()) << c.status().message();
  auto obs = LoadObservations(path, c->ingest);
  ASSERT_TRUE(obs.ok()) << obs.status().message();
  EXPECT_GE(obs->data.positions.size(), 38u);  // imu_tk's own count
  auto check = CheckSplit(*obs, *c);
  ASSERT_TRUE(check.ok()) << check.status().message();
  for (const SplitHalves& s : check->splits) {
    EXPECT_TRUE(s.made) << s.kind << ": " << s.problem;
    EXPECT_EQ(s.drift.chi2_dof, 9) << s.kind;  // the gravity-norm fit's 9 parameters
    EXPECT_GE(s.drift.chi2_p_value, 0.001) << s.kind;
    EXPECT_LE(s.max_abs_z, 4.0) << s.kind;
  }
  EXPECT_EQ(check->Verdict(), "consistent");
  PrintVerdict("imu_tk xsens_acc.mat", *check);
}

// CK-Explorer's log (no time column: its README's 100 Hz as sensor.rate_hz),
// all 160 holds, default detection settings.
TEST(SplitCheckPeerLogs, CkExplorerLogHalvesAgree) {
  const std::string path = test::SharedDir() + "/peers/ck-explorer/acc_log.csv";
  if (!test::FileExists(path)) GTEST_SKIP() << path << " is absent";
  auto c = ParseConfigYaml("ingest:\n  orientation: unknown\nsensor:\n  rate_hz: 100\n", "ck.yaml");
  ASSERT_TRUE(c.ok()) << c.status().message();
  auto obs = LoadObservations(path, c->ingest);
  ASSERT_TRUE(obs.ok()) << obs.status().message();
  EXPECT_EQ(obs->data.positions.size(), 160u);
  auto check = CheckSplit(*obs, *c);
  ASSERT_TRUE(check.ok()) << check.status().message();
  for (const SplitHalves& s : check->splits) {
    EXPECT_TRUE(s.made) << s.kind << ": " << s.problem;
    EXPECT_GE(s.drift.chi2_p_value, 0.001) << s.kind;
    EXPECT_LE(s.max_abs_z, 4.0) << s.kind;
  }
  EXPECT_EQ(check->Verdict(), "consistent");
  PrintVerdict("ck-explorer acc_log.csv at 100 Hz", *check);
}

// imucal's six holds (each axis up and down), as a continuous log of the
// README's commanded pairs at 102.4 Hz, rows before its gyroscope rotations:
// halves of 3 positions cannot be calibrated, whatever the sigma.
TEST(SplitCheckPeerLogs, ImucalSixHoldsCannotBeSplit) {
  const std::string path = test::SharedDir() + "/peers/imucal/example_ferraris_session.csv";
  if (!test::FileExists(path)) GTEST_SKIP() << path << " is absent";
  test::TempDir dir;
  {
    std::ifstream in(path);
    std::ofstream out(dir.File("imucal.csv"));
    std::string line;
    std::getline(in, line);  // n_samples,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z
    out << "time_s,vx,vy,vz\n";
    while (std::getline(in, line)) {
      std::vector<std::string> f;
      std::stringstream ss(line);
      for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
      ASSERT_EQ(f.size(), 7u) << line;
      const long n = std::stol(f[0]);
      if (n >= 6300) break;  // z_a ends at 5983 (the session list); rotations follow
      out << n / 102.4 << "," << f[4] << "," << f[5] << "," << f[6] << "\n";
    }
  }
  test::WriteText(dir.File("six.yaml"),
                  "positions:\n  - [0, 90]\n  - [0, 270]\n  - [0, 0]\n"
                  "  - [0, 180]\n  - [270, 0]\n  - [90, 0]\n");
  auto c = ParseConfigYaml("plan:\n  scheme: " + dir.File("six.yaml") +
                               "\nsensor:\n  nominal_scale: 9.81\n  output_unit: m/s2\n",
                           "imucal.yaml");
  ASSERT_TRUE(c.ok()) << c.status().message();
  auto obs = LoadObservations(dir.File("imucal.csv"), c->ingest);
  ASSERT_TRUE(obs.ok()) << obs.status().message();
  ASSERT_EQ(obs->data.positions.size(), 6u);
  auto check = CheckSplit(*obs, *c);
  ASSERT_TRUE(check.ok()) << check.status().message();
  for (const SplitHalves& s : check->splits) {
    EXPECT_FALSE(s.made) << s.kind;
    EXPECT_NE(s.problem.find("needs at least 4 distinct positions"), std::string::npos)
        << s.problem;
  }
  EXPECT_EQ(check->Verdict(), "undetermined");
  PrintVerdict("imucal example_ferraris_session.csv", *check);
}

}  // namespace
}  // namespace abical
