// Hostile input to the report: no value from a file, a flag or the
// environment may ever be interpreted by another program. abical draws the
// plots itself (src/lib/util/svg_plot.h), so a gnuplot first on PATH is never run,
// a payload in sensor.output_unit or a position label renders literally
// (XML-escaped), and a TMPDIR full of quotes changes nothing. Catalogue
// style: exit code, the report written (or not), inputs unchanged, nothing
// left behind, no marker file.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "abical/calibrate.h"
#include "abical/report.h"
#include "abical/result.h"
#include "abical/simulate.h"
#include "fuzz/fuzz_checks.h"
#include "test_support.h"
#include "util/svg_plot.h"

namespace abical {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// Sets an environment variable for the lifetime of the object.
class EnvGuard {
 public:
  EnvGuard(const char* name, const std::string& value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old, had_ = true;
    setenv(name, value.c_str(), 1);
  }
  ~EnvGuard() {
    if (had_) {
      setenv(name_, old_.c_str(), 1);
    } else {
      unsetenv(name_);
    }
  }

 private:
  const char* name_;
  std::string old_;
  bool had_ = false;
};

std::string YamlQuote(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') {
      o += '\\';
      o += c;
    } else if (c == '\n') {
      o += "\\n";
    } else {
      o += c;
    }
  }
  return o + "\"";
}

size_t Count(const std::string& s, const std::string& what) {
  size_t n = 0;
  for (size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

std::vector<std::string> Svgs(const std::string& html) {
  std::vector<std::string> out;
  for (size_t at = html.find("<svg"); at != std::string::npos; at = html.find("<svg", at + 1)) {
    const size_t end = html.find("</svg>", at);
    if (end == std::string::npos) break;
    out.push_back(html.substr(at, end + 6 - at));
  }
  return out;
}

// A folder with a config, a data file and a result file whose
// sensor.output_unit is a gnuplot payload, and a fake gnuplot first on PATH.
class HostileReport : public ::testing::Test {
 protected:
  void SetUp() override {
    bin_ = dir_.File("bin");
    mkdir(bin_.c_str(), 0755);
    test::WriteText(bin_ + "/gnuplot", "#!/bin/sh\ntouch '" + Marker("gnuplot") + "'\n");
    chmod((bin_ + "/gnuplot").c_str(), 0755);
    payload_ = "mA\nsystem(\"touch " + Marker("system") + "\")\n! touch " + Marker("bang") +
               "\nset output '" + Marker("output") + "'\n`touch " + Marker("backtick") +
               "`\n'; system('touch " + Marker("quote") + "'); \" x_p^{2} <b>&amp;]]>";
    SimulationOptions so;
    so.samples_per_position = 20;
    so.sigma = 1e-5;
    so.seed = 7;
    test::WriteText(dir_.File("data.csv"),
                    SimulateCsv(test::QuartzFlexTruth(), EightPositionScheme(), so));
    test::WriteText(dir_.File("config.yaml"),
                    "noise:\n  sigma: 1e-5\nsensor:\n  output_unit: " + YamlQuote(payload_) +
                        "\n  nominal_scale: 1.25\nqa:\n  bias_x: {min: -1, max: 1}\n");
    Config c;
    c.noise.sigma = 1e-5;
    auto r = FitWithConfig(SimulateDataset(test::QuartzFlexTruth(), EightPositionScheme(), so), c);
    ASSERT_TRUE(r.ok()) << r.status().message();
    r->output_unit = payload_;
    // The config's units (the QA verdict refuses limits of other units).
    r->nominal_scale = 1.25;
    test::WriteText(dir_.File("result.yaml"), ResultToYaml(*r));
    for (const char* f : {"config.yaml", "data.csv", "result.yaml"})
      inputs_[f] = test::ReadText(dir_.File(f));
  }

  std::string Marker(const std::string& what) const { return dir_.File("marker-" + what); }

  void ExpectNothingRan() const {
    for (const auto& f : test::ListDir(dir_.path()))
      EXPECT_EQ(f.rfind("marker-", 0), std::string::npos) << "something ran: " << f;
  }
  void ExpectInputsUnchanged() const {
    for (const auto& [f, text] : inputs_) EXPECT_EQ(test::ReadText(dir_.File(f)), text) << f;
  }
  // The folder holds the inputs, bin/ and exactly `outputs` (no temporary file).
  void ExpectOnly(std::vector<std::string> outputs) const {
    for (const auto& [f, text] : inputs_) outputs.push_back(f);
    outputs.push_back("bin");
    std::sort(outputs.begin(), outputs.end());
    std::vector<std::string> have = test::ListDir(dir_.path());
    std::sort(have.begin(), have.end());
    EXPECT_EQ(have, outputs);
  }
  // The payload is in the page literally (escaped), in the header and in the
  // K table's unit; the three plots (residuals in ug, studentised, normal
  // probability) are well-formed SVG.
  void ExpectPayloadLiteral(const std::string& html) const {
    EXPECT_NE(html.find("output unit " + svg::EscapeXml(payload_)), std::string::npos);
    EXPECT_NE(html.find("K [" + svg::EscapeXml(payload_ + "/g") + "]"), std::string::npos);
    EXPECT_NE(html.find("system(&quot;touch "), std::string::npos);
    EXPECT_EQ(html.find("system(\"touch"), std::string::npos);
    EXPECT_EQ(html.find("<b>"), std::string::npos);
    const auto svgs = Svgs(html);
    ASSERT_EQ(svgs.size(), 3u);
    for (const auto& s : svgs) EXPECT_EQ(fuzz::CheckSvg(s), "");
    EXPECT_NE(svgs[0].find(">residual [µg]</text>"), std::string::npos);
  }

  test::TempDir dir_;
  std::string bin_, payload_;
  std::map<std::string, std::string> inputs_;
};

TEST_F(HostileReport, PayloadInOutputUnitIsNeverRun) {
  EnvGuard path("PATH", bin_ + ":" + std::getenv("PATH"));
  auto run = test::RunCli("report '" + dir_.File("result.yaml") + "' -o '" + dir_.File("a.html") +
                          "' --config '" + dir_.File("config.yaml") + "'");
  EXPECT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(run.err, "");  // no note: the plots are there
  ExpectPayloadLiteral(test::ReadText(dir_.File("a.html")));

  run = test::RunCli("calibrate '" + dir_.File("config.yaml") + "' '" + dir_.File("data.csv") +
                     "' -o '" + dir_.File("r2.yaml") + "' --report '" + dir_.File("b.html") + "'");
  EXPECT_EQ(run.exit_code, 0) << run.err;
  ExpectPayloadLiteral(test::ReadText(dir_.File("b.html")));

  // The result calibrate wrote carries the payload on; its report too.
  run = test::RunCli("report '" + dir_.File("r2.yaml") + "' -o '" + dir_.File("c.html") + "'");
  EXPECT_EQ(run.exit_code, 0) << run.err;
  ExpectPayloadLiteral(test::ReadText(dir_.File("c.html")));

  ExpectNothingRan();
  ExpectInputsUnchanged();
  ExpectOnly({"a.html", "b.html", "c.html", "r2.yaml"});
}

TEST_F(HostileReport, GnuplotFlagIsRefusedAndRunsNothing) {
  EnvGuard path("PATH", bin_ + ":" + std::getenv("PATH"));
  for (const std::string& flag :
       std::vector<std::string>{"--gnuplot '" + bin_ + "/gnuplot'", "--gnuplot=gnuplot"}) {
    SCOPED_TRACE(flag);
    auto run = test::RunCli("report '" + dir_.File("result.yaml") + "' -o '" + dir_.File("a.html") +
                            "' " + flag);
    EXPECT_EQ(run.exit_code, 2);
    EXPECT_NE(run.err.find("--gnuplot is no longer supported"), std::string::npos) << run.err;
  }
  // --no-plots is still accepted: the page says the plots were left out.
  auto run = test::RunCli("report '" + dir_.File("result.yaml") + "' -o '" + dir_.File("b.html") +
                          "' --no-plots");
  EXPECT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.err.find("not requested"), std::string::npos) << run.err;
  EXPECT_EQ(test::ReadText(dir_.File("b.html")).find("<svg"), std::string::npos);
  ExpectNothingRan();
  ExpectInputsUnchanged();
  ExpectOnly({"b.html"});
}

TEST_F(HostileReport, QuotesInTmpdirChangeNothing) {
  // No '/' in a name: a shell would run `touch marker-tmpdir` in the current folder.
  const std::string tmp = dir_.File("t'mp\"; touch marker-tmpdir; $(touch marker-tmpdir)'");
  ASSERT_EQ(mkdir(tmp.c_str(), 0700), 0);
  EnvGuard path("PATH", bin_ + ":" + std::getenv("PATH"));
  EnvGuard tmpdir("TMPDIR", tmp);
  auto run =
      test::RunCli("report '" + dir_.File("result.yaml") + "' -o '" + dir_.File("a.html") + "'");
  EXPECT_EQ(run.exit_code, 0) << run.err;
  ExpectPayloadLiteral(test::ReadText(dir_.File("a.html")));
  run = test::RunCli("calibrate '" + dir_.File("config.yaml") + "' '" + dir_.File("data.csv") +
                     "' --report '" + dir_.File("b.html") + "'");
  EXPECT_EQ(run.exit_code, 0) << run.err;
  ExpectPayloadLiteral(test::ReadText(dir_.File("b.html")));
  EXPECT_TRUE(test::ListDir(tmp).empty());  // nothing written to TMPDIR
  EXPECT_FALSE(test::FileExists("marker-tmpdir"));
  ExpectNothingRan();
  ExpectInputsUnchanged();
  ASSERT_EQ(rmdir(tmp.c_str()), 0);
  ExpectOnly({"a.html", "b.html"});
}

// Labels render literally: no gnuplot enhanced text (x_p stays x_p), every
// markup character escaped.
TEST(HostileReportLabels, RenderLiterallyInTheSvg) {
  SimulationOptions so;
  so.samples_per_position = 20;
  so.sigma = 1e-5;
  so.seed = 3;
  auto r =
      FitWithConfig(SimulateDataset(test::QuartzFlexTruth(), EightPositionScheme(), so), Config());
  ASSERT_TRUE(r.ok()) << r.status().message();
  const std::vector<std::string> labels = {"<b>", "a&b", "]]>",     "x_p",
                                           "{}",  "^2",  "x_p^{2}", "'\"\n"};
  ASSERT_EQ(r->residuals.size(), labels.size());
  for (size_t k = 0; k < labels.size(); ++k) r->residuals[k].label = labels[k];
  r->output_unit = "m/s^2 <&> x_{p}";
  const Report rep = RenderReport(*r, ReportOptions());
  const auto svgs = Svgs(rep.html);
  ASSERT_EQ(svgs.size(), 3u);  // the two residual plots, then the normal probability plot
  EXPECT_EQ(fuzz::CheckSvg(svgs[2]), "");
  for (const auto& s : {svgs[0], svgs[1]}) {
    EXPECT_EQ(fuzz::CheckSvg(s), "");
    for (const char* want :
         {">&lt;b&gt;</text>", ">a&amp;b</text>", ">]]&gt;</text>", ">x_p</text>", ">{}</text>",
          ">^2</text>", ">x_p^{2}</text>", ">&#39;&quot;\n</text>"}) {
      EXPECT_EQ(Count(s, std::string("class=\"cat\"") + want), 1u) << want;
    }
    EXPECT_EQ(s.find("<tspan"), std::string::npos);
    EXPECT_EQ(s.find("]]>"), std::string::npos);
  }
  EXPECT_NE(svgs[0].find(">residual [µg]</text>"), std::string::npos);
  EXPECT_NE(rep.html.find("K [m/s^2 &lt;&amp;&gt; x_{p}/g]"), std::string::npos);
  EXPECT_EQ(rep.html.find("<b>"), std::string::npos);
  EXPECT_NE(rep.html.find("<td class=\"l\">&lt;b&gt;</td>"), std::string::npos);  // the table
}

// The SVG writer on awkward numbers: always well-formed, never "nan"/"inf".
svg::CategoryPlot PlotOf(std::vector<double> y, svg::Mark mark = svg::Mark::kBar) {
  svg::CategoryPlot p;
  p.title = "t";
  p.x_title = "position";
  p.y_title = "r";
  for (size_t k = 0; k < y.size(); ++k) p.categories.push_back(std::to_string(k + 1));
  p.series.push_back({"x", "#1f77b4", mark, std::move(y)});
  return p;
}

void ExpectGood(const svg::CategoryPlot& p, bool has_data) {
  const std::string s = svg::RenderCategoryPlot(p);
  EXPECT_EQ(fuzz::CheckSvg(s), "") << s;
  EXPECT_FALSE(fuzz::HasNanOrInf(s)) << s;
  EXPECT_EQ(s.find("no data") != std::string::npos, !has_data) << s;
}

TEST(SvgPlot, NonFiniteAndEmptyInputsGiveValidSvg) {
  ExpectGood(svg::CategoryPlot(), false);
  ExpectGood(PlotOf({}), false);
  ExpectGood(PlotOf({kNaN, kInf, -kInf}), false);
  ExpectGood(PlotOf({kNaN, kInf, -kInf}, svg::Mark::kPoint), false);
  ExpectGood(PlotOf({1.0, kNaN, -2.0, kInf, 3.0, -kInf}), true);
  ExpectGood(PlotOf({1e-5}), true);                              // a single point
  ExpectGood(PlotOf({4.2, 4.2, 4.2}, svg::Mark::kPoint), true);  // all equal
  ExpectGood(PlotOf({0.0, 0.0}), true);
  ExpectGood(PlotOf({1.7976931348623157e308, -1.7976931348623157e308, 5e-324}), true);
  ExpectGood(PlotOf({5e-324, 1e-320}, svg::Mark::kPoint), true);
  ExpectGood(PlotOf({1.0, 1.0 + 1e-15}, svg::Mark::kPoint), true);
  svg::CategoryPlot p = PlotOf({1, 2, 3});
  p.lines.push_back({kNaN, "threshold", "#888888"});
  p.lines.push_back({1e300, "far", "not a colour\"/><script>"});
  p.width = -5;
  p.height = 1 << 30;
  ExpectGood(p, true);
  EXPECT_EQ(svg::RenderCategoryPlot(p).find("script"), std::string::npos);
  // Many categories: rotated labels, thinned out.
  std::vector<double> many(500);
  for (size_t k = 0; k < many.size(); ++k) many[k] = std::sin(0.1 * k);
  p = PlotOf(many);
  ExpectGood(p, true);
  EXPECT_LT(Count(svg::RenderCategoryPlot(p), "class=\"cat\""), 100u);
}

// Error bars (a 1 sigma band) on awkward numbers: non-finite or negative
// entries draw no bar, a huge one is clamped like any value, and a short
// `err` leaves the rest of the points without bars.
TEST(SvgPlot, ErrorBarsOnAwkwardNumbersGiveValidSvg) {
  svg::CategoryPlot p = PlotOf({1.0, 2.0, kNaN, -1.0, 0.5}, svg::Mark::kPoint);
  p.series[0].err = {0.1, kNaN, 1.0, -3.0};
  ExpectGood(p, true);
  p.series[0].err = {kInf, 1.7976931348623157e308, 0.0, 5e-324, 0.2};
  ExpectGood(p, true);
  p = PlotOf({kNaN}, svg::Mark::kPoint);
  p.series[0].err = {1.0};
  ExpectGood(p, false);
}

TEST(SvgPlot, NiceTicksAndLabels) {
  svg::Ticks t = svg::NiceTicks(0.0, 1.0, 5);
  EXPECT_DOUBLE_EQ(t.step, 0.2);
  EXPECT_EQ(t.at.size(), 6u);
  EXPECT_DOUBLE_EQ(t.lo_axis, 0.0);
  EXPECT_DOUBLE_EQ(t.hi_axis, 1.0);
  t = svg::NiceTicks(-3.2e-5, 2.1e-5, 6);
  EXPECT_DOUBLE_EQ(t.step, 1e-5);
  EXPECT_LE(t.lo_axis, -3.2e-5);
  EXPECT_GE(t.hi_axis, 2.1e-5);
  for (double lo : {kNaN, kInf}) {
    t = svg::NiceTicks(lo, 1.0);
    EXPECT_TRUE(std::isfinite(t.lo_axis) && std::isfinite(t.hi_axis) && t.hi_axis > t.lo_axis);
  }
  t = svg::NiceTicks(-1.7976931348623157e308, 1.7976931348623157e308);
  EXPECT_TRUE(std::isfinite(t.step) && t.step > 0 && t.at.size() >= 2);
  t = svg::NiceTicks(3.0, 3.0);
  EXPECT_LT(t.lo_axis, 3.0);
  EXPECT_GT(t.hi_axis, 3.0);
  EXPECT_EQ(svg::TickLabel(0.0, 1e-5), "0");
  EXPECT_EQ(svg::TickLabel(-2e-5, 1e-5), "−2×10⁻⁵");
  EXPECT_EQ(svg::TickLabel(1.5e-3, 5e-4), "1.5×10⁻³");
  EXPECT_EQ(svg::TickLabel(1.5, 0.5), "1.5");
  EXPECT_EQ(svg::TickLabel(-4.0, 2.0), "−4");
  EXPECT_EQ(svg::TickLabel(3e5, 1e5), "3×10⁵");
  EXPECT_EQ(svg::TickLabel(kNaN, 1.0), "");
}

TEST(SvgPlot, EscapeXmlIsLiteralAndValid) {
  EXPECT_EQ(svg::EscapeXml("<&>\"'"), "&lt;&amp;&gt;&quot;&#39;");
  EXPECT_EQ(svg::EscapeXml("x_p^{2} ]]>"), "x_p^{2} ]]&gt;");
  EXPECT_EQ(svg::EscapeXml("µg\tline\n"), "µg\tline\n");
  EXPECT_EQ(svg::EscapeXml(std::string("a\0b\x1b\x7f", 5)), "a\uFFFDb\uFFFD\uFFFD");
  EXPECT_EQ(svg::EscapeXml("\xff\xc3\x28\xed\xa0\x80"), "\uFFFD\uFFFD(\uFFFD\uFFFD\uFFFD");
  EXPECT_EQ(svg::EscapeXml("\xc2\x85"), "\uFFFD");  // C1 control
  EXPECT_EQ(svg::EscapeXml("abcdef", 3), "abc…");
  EXPECT_EQ(svg::EscapeXml("µµµ", 2), "µµ…");
  EXPECT_EQ(svg::EscapeXml("abc", 3), "abc");
  EXPECT_EQ(fuzz::CheckXmlChars(svg::EscapeXml("\xf4\x90\x80\x80\xef\xbf\xbf\x01")), "");
}

}  // namespace
}  // namespace abical
