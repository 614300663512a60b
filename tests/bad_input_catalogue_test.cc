// The catalogue of bad (and awkward but valid) inputs: one row per case, run
// through the real CLI. Each row asserts the exit code, that stderr names the
// file and line (or the key or flag), and whether an output file appears:
// a failed run must leave no output and no temporary file behind.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "abical/model.h"
#include "abical/result.h"
#include "abical/simulate.h"
#include "estimation/linear_fit.h"
#include "test_support.h"

namespace abical {
namespace {

// A small, clean run: the eight scheme, 20 samples a position, 10 ug noise.
std::string GoodCsv() {
  SimulationOptions o;
  o.samples_per_position = 20;
  o.sigma = 1e-5;
  o.seed = 7;
  return SimulateCsv(test::QuartzFlexTruth(), EightPositionScheme(), o);
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start < text.size()) {
    size_t nl = text.find('\n', start);
    if (nl == std::string::npos) nl = text.size();
    out.push_back(text.substr(start, nl - start));
    start = nl + 1;
  }
  return out;
}

std::string Join(const std::vector<std::string>& lines, const std::string& eol = "\n") {
  std::string s;
  for (const auto& l : lines) s += l + eol;
  return s;
}

// Replaces field `col` (0-based) of data line `line` (1-based, file lines).
std::string SetField(const std::string& csv, int line, int col, const std::string& value) {
  std::vector<std::string> lines = Lines(csv);
  std::string& l = lines.at(line - 1);
  size_t b = 0;
  for (int c = 0; c < col; ++c) b = l.find(',', b) + 1;
  size_t e = l.find(',', b);
  l.replace(b, e == std::string::npos ? std::string::npos : e - b, value);
  return Join(lines);
}

// Rounds vx, vy, vz to `quantum`: a quantised output with zero scatter.
std::string Quantise(const std::string& csv, double quantum) {
  std::vector<std::string> lines = Lines(csv);
  for (size_t k = 1; k < lines.size(); ++k) {
    std::vector<std::string> f;
    size_t b = 0;
    while (true) {
      size_t e = lines[k].find(',', b);
      f.push_back(lines[k].substr(b, e == std::string::npos ? std::string::npos : e - b));
      if (e == std::string::npos) break;
      b = e + 1;
    }
    for (size_t c = 4; c < 7; ++c) {
      char buf[64];
      std::snprintf(buf, sizeof(buf), "%.6f", std::round(std::stod(f[c]) / quantum) * quantum);
      f[c] = buf;
    }
    std::string l;
    for (size_t c = 0; c < f.size(); ++c) l += (c ? "," : "") + f[c];
    lines[k] = l;
  }
  return Join(lines);
}

// A quantised output: 0.1 ug noise read with a 1e-3 resolution, so every
// position's samples are identical (zero scatter).
std::string QuantisedCsv() {
  SimulationOptions o;
  o.samples_per_position = 20;
  o.sigma = 1e-7;
  o.seed = 9;
  return Quantise(SimulateCsv(test::QuartzFlexTruth(), EightPositionScheme(), o), 1e-3);
}

// The eight scheme's angles written in radians into a tilt_deg column.
std::string RadianCsv() {
  Scheme s = EightPositionScheme();
  for (Position& p : s.positions) {
    p.tilt_deg *= kDegToRad;
    p.rotary_deg *= kDegToRad;
  }
  SimulationOptions o;
  o.samples_per_position = 20;
  o.sigma = 1e-5;
  o.seed = 8;
  return SimulateCsv(test::QuartzFlexTruth(), s, o);
}

const char kGoodConfig[] = "noise:\n  sigma: 1e-5\n";

struct Case {
  std::string name;
  // Writes the inputs into `dir` (at least config.yaml and data.csv for
  // calibrate) and returns the CLI arguments; `out` is the output path.
  std::function<std::string(const test::TempDir& dir, const std::string& out)> setup;
  int exit_code;
  std::vector<std::string> stderr_has;  // each must appear in stderr
  bool output_appears;
};

// calibrate config.yaml data.csv -o out, with the given file contents.
std::function<std::string(const test::TempDir&, const std::string&)> Calibrate(
    std::string csv, std::string config = kGoodConfig, std::string extra = "") {
  return [=](const test::TempDir& d, const std::string& out) {
    test::WriteText(d.File("config.yaml"), config);
    test::WriteText(d.File("data.csv"), csv);
    return "calibrate '" + d.File("config.yaml") + "' '" + d.File("data.csv") + "' -o '" + out +
           "' " + extra;
  };
}

std::vector<Case> Catalogue() {
  const std::string good = GoodCsv();
  const std::vector<std::string> lines = Lines(good);
  const int last = static_cast<int>(lines.size());  // file line of the last row
  std::vector<Case> c;

  {  // The file ends inside a row (a copy cut short).
    std::string cut = good.substr(0, good.size() - 1);
    cut = cut.substr(0, cut.rfind('\n') + 1) + lines.back().substr(0, lines.back().find(',', 30));
    c.push_back({"truncated_file",
                 Calibrate(cut),
                 2,
                 {"data.csv:" + std::to_string(last) + ":", "truncated"},
                 false});
  }
  {
    std::string junk;
    unsigned x = 12345;
    for (int i = 0; i < 4096; ++i) {
      x = x * 1103515245u + 12345u;
      junk += static_cast<char>((x >> 16) & 0xff);
    }
    c.push_back(
        {"binary_garbage", Calibrate(junk), 2, {"data.csv:", "missing required column"}, false});
  }
  c.push_back({"header_only",
               Calibrate(lines[0] + "\n"),
               2,
               {"data.csv:1:", "header but no data rows"},
               false});
  c.push_back({"crlf_line_ends_work", Calibrate(Join(lines, "\r\n")), 0, {}, true});
  c.push_back({"utf8_bom_works", Calibrate("\xEF\xBB\xBF" + good), 0, {}, true});
  c.push_back({"decimal_comma",
               Calibrate(SetField(good, 3, 4, "0\",\"0044")),
               2,
               {"data.csv:3:", "column 'vx'"},
               false});
  c.push_back({"decimal_comma_unquoted",
               Calibrate(SetField(good, 3, 4, "0,0044")),
               2,
               {"data.csv:3:", "decimal comma"},
               false});
  c.push_back({"value_1e308",
               Calibrate(SetField(good, 5, 5, "1e308")),
               2,
               {"data.csv:5:", "'vy'", "out of range"},
               false});
  c.push_back({"angle_1e308",
               Calibrate(SetField(good, 2, 1, "1e308")),
               2,
               {"data.csv:2:", "'tilt_deg'"},
               false});
  c.push_back({"nan_value",
               Calibrate(SetField(good, 4, 6, "NaN")),
               2,
               {"data.csv:4:7:", "column 'vz'", "finite"},
               false});
  c.push_back({"inf_value",
               Calibrate(SetField(good, 4, 6, "-inf")),
               2,
               {"data.csv:4:7:", "column 'vz'", "finite"},
               false});
  c.push_back({"negative_samples_flag",
               [](const test::TempDir& d, const std::string& out) {
                 test::WriteText(d.File("truth.yaml"), "scale_x: 1\n");
                 return "simulate --truth '" + d.File("truth.yaml") +
                        "' --samples -5 --seed 1 -o '" + out + "'";
               },
               2,
               {"--samples"},
               false});
  c.push_back({"negative_samples_config",
               Calibrate(good, "plan:\n  samples_per_position: -5\n"),
               2,
               {"config.yaml", "plan.samples_per_position"},
               false});
  {                                  // Two rows of position 3 disagree on the tilt angle.
    const int row = 2 + 2 * 20 + 5;  // header, two positions, then 5 into position 3
    c.push_back({"duplicate_position_other_angles",
                 Calibrate(SetField(good, row, 1, "40")),
                 2,
                 {"data.csv:" + std::to_string(row) + ":", "position '3'", "agree"},
                 false});
  }
  {  // Position 8 keeps only its first sample.
    std::vector<std::string> l(lines.begin(), lines.end() - 19);
    c.push_back({"position_with_one_sample",
                 Calibrate(Join(l)),
                 2,
                 {"data.csv:" + std::to_string(2 + 7 * 20) + ":", "position '8'", "single sample",
                  "sigma_floor"},
                 false});
  }
  c.push_back({"zero_variance_refused_without_floor",
               Calibrate(QuantisedCsv()),
               2,
               {"data.csv:2:", "zero scatter", "sigma_floor"},
               false});
  c.push_back({"zero_variance_works_with_floor",
               Calibrate(QuantisedCsv(),
                         "noise:\n  sigma: 1e-5\n  sigma_floor: 2.9e-4   # 1e-3 / sqrt(12)\n"),
               0,
               {},
               true});
  c.push_back(
      {"config_unknown_keys_all_reported",
       Calibrate(good,
                 "plan:\n  schem: eight\nnoise:\n  sigma: 1e-5\n  sigma_flor: 1\n"
                 "bogus: 1\n"),
       2,
       {"config.yaml:2: unknown key 'plan.schem'", "config.yaml:5: unknown key 'noise.sigma_flor'",
        "config.yaml:6: unknown key 'bogus'"},
       false});
  c.push_back({"angles_in_radians_warn",
               Calibrate(RadianCsv(), kGoodConfig, "--model linear"),
               0,
               {"warning: ", "data.csv", "radians"},
               true});
  c.push_back({"scheme_with_too_few_positions",
               [](const test::TempDir& d, const std::string& out) {
                 test::WriteText(d.File("truth.yaml"), "scale_x: 1\n");
                 test::WriteText(d.File("few.yaml"),
                                 "positions:\n  - [0, 0]\n  - [90, 0]\n  - [0, 90]\n  - [0, 90]\n");
                 return "simulate --truth '" + d.File("truth.yaml") + "' --scheme '" +
                        d.File("few.yaml") + "' --samples 5 --seed 1 -o '" + out + "'";
               },
               2,
               {"few.yaml", "3 distinct positions", "at least 4"},
               false});
  c.push_back({"output_path_is_the_input",
               [good](const test::TempDir& d, const std::string&) {
                 test::WriteText(d.File("config.yaml"), kGoodConfig);
                 test::WriteText(d.File("data.csv"), good);
                 // Another spelling of the same file.
                 return "calibrate '" + d.File("config.yaml") + "' '" + d.File("data.csv") +
                        "' -o '" + d.path() + "/./data.csv'";
               },
               2,
               {"data.csv", "also an input"},
               false});
  c.push_back({"unwritable_output_directory",
               [good](const test::TempDir& d, const std::string&) {
                 test::WriteText(d.File("config.yaml"), kGoodConfig);
                 test::WriteText(d.File("data.csv"), good);
                 // A regular file where the folder should be: unwritable even for root.
                 test::WriteText(d.File("notadir"), "");
                 return "calibrate '" + d.File("config.yaml") + "' '" + d.File("data.csv") +
                        "' -o '" + d.File("notadir") + "/out.yaml'";
               },
               2,
               {"notadir/out.yaml", "cannot write"},
               false});
  return c;
}

TEST(BadInputCatalogue, EveryRowHasAClearOutcome) {
  for (const Case& row : Catalogue()) {
    SCOPED_TRACE(row.name);
    test::TempDir dir;
    const std::string out = dir.File("out.yaml");
    const std::string args = row.setup(dir, out);
    std::vector<std::string> before = test::ListDir(dir.path());
    std::string inputs_before;
    for (const auto& f : before) inputs_before += test::ReadText(dir.File(f));

    const test::CliRun run = test::RunCli(args);
    EXPECT_EQ(run.exit_code, row.exit_code) << run.err;
    for (const std::string& s : row.stderr_has) {
      EXPECT_NE(run.err.find(s), std::string::npos) << "stderr lacks '" << s << "':\n" << run.err;
    }
    EXPECT_EQ(test::FileExists(out), row.output_appears) << run.err;
    // Nothing else appeared (no temporary files) and no input changed.
    std::vector<std::string> after = test::ListDir(dir.path());
    EXPECT_EQ(after.size(), before.size() + (row.output_appears ? 1 : 0));
    std::string inputs_after;
    for (const auto& f : before) inputs_after += test::ReadText(dir.File(f));
    EXPECT_EQ(inputs_after, inputs_before);
    if (row.output_appears && row.exit_code == 0 && test::FileExists(out)) {
      EXPECT_NE(test::ReadText(out).find("abical_result"), std::string::npos);
    }
  }
}

// The radian warning is also in the result file, not only on stderr.
TEST(BadInputCatalogue, RadianWarningIsInTheResultFile) {
  test::TempDir dir;
  test::WriteText(dir.File("config.yaml"), kGoodConfig);
  test::WriteText(dir.File("data.csv"), RadianCsv());
  const test::CliRun run =
      test::RunCli("calibrate '" + dir.File("config.yaml") + "' '" + dir.File("data.csv") +
                   "' --model linear -o '" + dir.File("r.yaml") + "'");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const std::string result = test::ReadText(dir.File("r.yaml"));
  const size_t w = result.find("\nwarnings:");
  ASSERT_NE(w, std::string::npos);
  EXPECT_NE(result.find("radians", w), std::string::npos) << result.substr(w);
}

// Counts in a result file (fit.samples, fit.positions, a residual's
// samples) are refused when negative, naming the file, line and key.
TEST(BadInputCatalogue, NegativeCountsInAResultAreRefused) {
  SimulationOptions o;
  o.samples_per_position = 20;
  o.sigma = 1e-5;
  o.seed = 3;
  auto fit = FitLinear(SimulateDataset(test::QuartzFlexTruth(), EightPositionScheme(), o),
                       LinearFitOptions{});
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  const std::string good = ResultToYaml(*fit);
  ASSERT_TRUE(ParseResultYaml(good, "r.yaml").ok());
  struct Row {
    std::string from, to, key;
  };
  for (const Row& row : {Row{"  samples: 160\n", "  samples: -160\n", "fit.samples"},
                         Row{"  positions: 8\n", "  positions: -8\n", "fit.positions"},
                         Row{"samples: 20,", "samples: -20,", "'samples'"}}) {
    SCOPED_TRACE(row.to);
    std::string bad = good;
    const size_t at = bad.find(row.from);
    ASSERT_NE(at, std::string::npos) << row.from;
    bad.replace(at, row.from.size(), row.to);
    auto r = ParseResultYaml(bad, "r.yaml");
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(ExitCode(r.status()), 2);
    EXPECT_EQ(r.status().message().rfind("r.yaml:", 0), 0u) << r.status().message();
    EXPECT_NE(r.status().message().find(row.key), std::string::npos) << r.status().message();
  }
}

}  // namespace
}  // namespace abical
