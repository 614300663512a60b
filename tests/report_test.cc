// The HTML report: tables always, SVG plots drawn by abical, QA verdicts.
#include "abical/report.h"

#include <gtest/gtest.h>

#include <cstdlib>

#include "abical/calibrate.h"
#include "abical/result.h"
#include "abical/simulate.h"
#include "test_support.h"

namespace abical {
namespace {

CalibrationResult Fitted() {
  SimulationOptions so;
  so.samples_per_position = 100;
  so.sigma = 2e-5;
  so.seed = 4;
  auto r =
      FitWithConfig(SimulateDataset(test::QuartzFlexTruth(), EightPositionScheme(), so), Config());
  EXPECT_TRUE(r.ok()) << r.status().message();
  return *r;
}

size_t Count(const std::string& s, const std::string& what) {
  size_t n = 0;
  for (size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

TEST(Report, WithoutPlotsEveryTableIsThereAndThePageSaysPlotsAreMissing) {
  const CalibrationResult r = Fitted();
  ReportOptions o;
  o.plots = false;
  const Report rep = RenderReport(r, o);
  ASSERT_EQ(rep.notes.size(), 1u);
  EXPECT_NE(rep.notes[0].find("not requested"), std::string::npos) << rep.notes[0];
  EXPECT_NE(rep.html.find("Plots are missing"), std::string::npos);
  EXPECT_EQ(rep.html.find("<svg"), std::string::npos);
  for (ParamId id : r.estimated) EXPECT_NE(rep.html.find(ParamName(id)), std::string::npos);
  EXPECT_NE(rep.html.find("class=\"heat\""), std::string::npos);
  // 12 x 12 heat map cells.
  EXPECT_EQ(Count(rep.html, "<td style=\"background:"), 144u);
  EXPECT_NE(rep.html.find("&chi;&sup2;"), std::string::npos);
  EXPECT_NE(rep.html.find("no QA limits given"), std::string::npos);
  // Self-contained: no external resources.
  EXPECT_EQ(rep.html.find("src="), std::string::npos);
  EXPECT_EQ(rep.html.find("href="), std::string::npos);
}

TEST(Report, DrawsInlineSvgPlots) {
  const Report rep = RenderReport(Fitted(), ReportOptions());
  EXPECT_TRUE(rep.notes.empty()) << rep.notes[0];
  // The two residual plots and the normal probability plot.
  EXPECT_EQ(Count(rep.html, "<svg"), 3u);
  EXPECT_EQ(Count(rep.html, "</svg>"), 3u);
  EXPECT_EQ(rep.html.find("<?xml"), std::string::npos);
  EXPECT_EQ(rep.html.find("Plots are missing"), std::string::npos);
  // The content of the former gnuplot plots: titles, axis titles with the
  // unit, legend, one bar per position and axis, the norm points and the
  // outlier threshold.
  EXPECT_NE(rep.html.find("residuals per position (observed − model)"), std::string::npos);
  EXPECT_NE(rep.html.find("studentised residuals per position"), std::string::npos);
  EXPECT_NE(rep.html.find(">residual [µg]</text>"), std::string::npos);
  EXPECT_NE(rep.html.find("normal probability plot of the studentised residuals"),
            std::string::npos);
  EXPECT_NE(rep.html.find(">residual / σ</text>"), std::string::npos);
  EXPECT_NE(rep.html.find(">outlier if norm &gt; 4</text>"), std::string::npos);
  EXPECT_NE(rep.html.find(">norm</text>"), std::string::npos);
  EXPECT_EQ(Count(rep.html, "class=\"cat\""), 16u);  // 8 positions, two plots
  EXPECT_GE(Count(rep.html, "class=\"tick\""), 6u);
  EXPECT_EQ(Count(rep.html, "stroke-dasharray=\"6,4\""), 2u);  // the threshold and its legend
  EXPECT_EQ(rep.html.find("nan"), std::string::npos);
}

TEST(Report, NoResidualsMeansNoPlotsAndSaysWhy) {
  CalibrationResult r = Fitted();
  r.residuals.clear();
  const Report rep = RenderReport(r, ReportOptions());
  ASSERT_EQ(rep.notes.size(), 1u);
  EXPECT_NE(rep.notes[0].find("no residuals"), std::string::npos) << rep.notes[0];
  EXPECT_EQ(rep.html.find("<svg"), std::string::npos);
}

TEST(Report, QaLimitsPassAndFail) {
  const CalibrationResult r = Fitted();
  ReportOptions o;
  o.plots = false;
  o.limits[pid::kBiasX] = {0.0, 5e-3, 0.0};     // truth 2.1e-3: pass
  o.limits[pid::kScaleY] = {1.249, 1.26, 0.0};  // truth 1.2487: fail
  o.limits[pid::kMisXY].drift = 1e-4;           // drift only: not a range check
  const Report rep = RenderReport(r, o);
  ASSERT_EQ(rep.checks.size(), 2u);
  EXPECT_TRUE(rep.checks[0].pass);
  EXPECT_FALSE(rep.checks[1].pass);
  EXPECT_FALSE(rep.QaPassed());
  // Every check of the verdict counts: convergence, chi2, outliers, limits,
  // observability apply (units: no config).
  EXPECT_NE(rep.html.find("QA FAIL: 1 of 5 checks fail (limits)"), std::string::npos);
  EXPECT_NE(rep.html.find("1 of 2 limits violated: scale_y"), std::string::npos);
  o.limits.erase(pid::kScaleY);
  EXPECT_TRUE(RenderReport(r, o).QaPassed());
}

TEST(Report, RendersInHeadlessChromium) {
  // The browser check of scripts/check-report, when a browser is here.
  if (std::system("command -v chromium >/dev/null 2>&1") != 0) GTEST_SKIP() << "no chromium";
  test::TempDir dir;
  ReportOptions o;
  o.limits[pid::kBiasX] = {0.0, 5e-3, 0.0};
  test::WriteText(dir.File("r.html"), RenderReport(Fitted(), o).html);
  const std::string cmd = "ABICAL_NO_INSTALL=1 '" + test::SourceDir() + "/scripts/check-report' '" +
                          dir.File("r.html") + "' '" + dir.File("shot.png") + "' >'" +
                          dir.File("log") + "' 2>&1";
  const int rc = std::system(cmd.c_str());
  EXPECT_EQ(rc, 0) << test::ReadText(dir.File("log"));
  EXPECT_TRUE(test::FileExists(dir.File("shot.png")));
}

TEST(ReportCli, WritesThePageAndExitCodeFollowsQa) {
  test::TempDir dir;
  test::WriteText(dir.File("r.yaml"), ResultToYaml(Fitted()));
  test::WriteText(dir.File("qa.yaml"), "qa:\n  scale_y: {min: 1.249, max: 1.26}\n");
  auto run = test::RunCli("report '" + dir.File("r.yaml") + "' -o '" + dir.File("a.html") +
                          "' --no-plots");
  EXPECT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(test::ReadText(dir.File("a.html")).find("</html>"), std::string::npos);
  run = test::RunCli("report '" + dir.File("r.yaml") + "' -o '" + dir.File("b.html") +
                     "' --no-plots --config '" + dir.File("qa.yaml") + "'");
  EXPECT_EQ(run.exit_code, 1) << run.err;
  EXPECT_TRUE(test::FileExists(dir.File("b.html")));
  run = test::RunCli("report '" + dir.File("r.yaml") + "' -o '" + dir.File("r.yaml") + "'");
  EXPECT_EQ(run.exit_code, 2);
  test::WriteText(dir.File("junk.yaml"), "abical_result: 1\nparameters: 3\n");
  run = test::RunCli("report '" + dir.File("junk.yaml") + "' -o '" + dir.File("c.html") + "'");
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.err.find("junk.yaml"), std::string::npos) << run.err;
  EXPECT_FALSE(test::FileExists(dir.File("c.html")));
}

// report --montecarlo: a Monte Carlo of the same plan is an independent
// check with its own section and a verdict item; a failed one fails QA
// (exit 1), one of another plan or a broken file is refused (exit 2) with
// the file named, and no page is written then.
TEST(ReportCli, MonteCarloIsShownJudgedAndMustBeOfTheSamePlan) {
  test::TempDir dir;
  const std::string src = test::SourceDir();
  const std::string config = src + "/configs/eight_position.yaml";
  test::WriteText(dir.File("truth.yaml"), TruthToYaml(test::QuartzFlexTruth()));
  auto run = test::RunCli("montecarlo '" + config + "' '" + dir.File("truth.yaml") +
                          "' --trials 200 --seed 3 -o '" + dir.File("mc.yaml") + "'");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  test::WriteText(dir.File("r.yaml"), ResultToYaml(Fitted()));
  const std::string report = "report '" + dir.File("r.yaml") + "' --no-plots";
  run = test::RunCli(report + " -o '" + dir.File("plain.html") + "'");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(test::ReadText(dir.File("plain.html")).find("not given: abical montecarlo"),
            std::string::npos);

  run = test::RunCli(report + " --montecarlo '" + dir.File("mc.yaml") + "' -o '" +
                     dir.File("mc.html") + "'");
  EXPECT_EQ(run.exit_code, 0) << run.err;
  const std::string page = test::ReadText(dir.File("mc.html"));
  const size_t section = page.find("<h2>Monte Carlo of the plan</h2>");
  ASSERT_NE(section, std::string::npos);
  EXPECT_NE(page.find("scale_x</td><td>", section), std::string::npos);
  EXPECT_NE(page.find("mean NEES", section), std::string::npos);
  EXPECT_NE(page.find("Monte Carlo of the plan (in this report)"), std::string::npos);
  EXPECT_NE(run.out.find("Monte Carlo"), std::string::npos) << run.out;

  // The same file with one parameter's sigma check failed: QA fails.
  std::string text = test::ReadText(dir.File("mc.yaml"));
  const size_t at = text.find("sigma_ok: true", text.find("scale_y:"));
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 14, "sigma_ok: false");
  test::WriteText(dir.File("mc_fail.yaml"), text);
  run = test::RunCli(report + " --montecarlo '" + dir.File("mc_fail.yaml") + "' -o '" +
                     dir.File("fail.html") + "'");
  EXPECT_EQ(run.exit_code, 1) << run.err;
  EXPECT_NE(test::ReadText(dir.File("fail.html")).find("FAILED: the reported"), std::string::npos);

  // Another plan (a parameter missing) and a broken file: refused, no page.
  text = test::ReadText(dir.File("mc.yaml"));
  const size_t line = text.find("  mis_zy:");
  ASSERT_NE(line, std::string::npos);
  text.erase(line, text.find('\n', line) + 1 - line);
  test::WriteText(dir.File("mc_other.yaml"), text);
  run = test::RunCli(report + " --montecarlo '" + dir.File("mc_other.yaml") + "' -o '" +
                     dir.File("other.html") + "'");
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.err.find("mc_other.yaml: the Monte Carlo"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("not the same plan"), std::string::npos) << run.err;
  EXPECT_FALSE(test::FileExists(dir.File("other.html")));
  test::WriteText(dir.File("mc_bad.yaml"), "abical_montecarlo: 1\ntrials: many\n");
  run = test::RunCli(report + " --montecarlo '" + dir.File("mc_bad.yaml") + "' -o '" +
                     dir.File("bad.html") + "'");
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.err.find("mc_bad.yaml"), std::string::npos) << run.err;
  EXPECT_FALSE(test::FileExists(dir.File("bad.html")));
}

}  // namespace
}  // namespace abical
