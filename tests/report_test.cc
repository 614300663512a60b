// The HTML report: tables always, SVG plots drawn by abical, QA verdicts.
#include "abical/report.h"

#include <gtest/gtest.h>

#include <cstdlib>

#include "abical/calibrate.h"
#include "abical/result_io.h"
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

}  // namespace
}  // namespace abical
