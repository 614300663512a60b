// Hostile sizes: counts beyond their type or any sane limit, grids and
// searches with no end, work that grows faster than the input, and memory
// that grows with the output. One test per class; each refused case exits 2,
// names the flag (or file:line and key) and the limit, and leaves no output
// and no temporary file. docs/reliability.md ("Numbers and sizes") lists the classes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "abical/model.h"
#include "abical/result.h"
#include "abical/simulate.h"
#include "abical/status.h"
#include "test_support.h"

namespace abical {
namespace {

std::string Q(const std::string& path) { return "'" + path + "'"; }

long CountLines(const std::string& text) {
  return static_cast<long>(std::count(text.begin(), text.end(), '\n'));
}

// Writes the truth and a config into `dir`; returns their paths.
struct Inputs {
  std::string truth, config;
};
Inputs WriteInputs(const test::TempDir& dir, const std::string& config_text = "") {
  Inputs in{dir.File("truth.yaml"), dir.File("config.yaml")};
  test::WriteText(in.truth, TruthToYaml(test::QuartzFlexTruth()));
  test::WriteText(in.config,
                  config_text.empty() ? "plan:\n  samples_per_position: 20\n" : config_text);
  return in;
}

// Runs `args`, which must be refused with exit 2 and a message holding each
// of `needles`, leaving the folder as it was (no output, no temporary file,
// inputs unchanged).
void ExpectRefused(const test::TempDir& dir, const std::string& args,
                   const std::vector<std::string>& needles) {
  const std::vector<std::string> before = test::ListDir(dir.path());
  std::string contents_before;
  for (const auto& f : before) contents_before += test::ReadText(dir.File(f));
  const test::CliRun run = test::RunCli(args);
  EXPECT_EQ(run.exit_code, 2) << args << "\n" << run.err;
  for (const auto& n : needles) {
    EXPECT_NE(run.err.find(n), std::string::npos) << args << "\nwant: " << n << "\n" << run.err;
  }
  EXPECT_EQ(test::ListDir(dir.path()), before) << args;
  std::string contents_after;
  for (const auto& f : test::ListDir(dir.path())) contents_after += test::ReadText(dir.File(f));
  EXPECT_EQ(contents_after, contents_before) << args;
}

// Class 1: counts are read in the type they are used in, range-checked
// (no wrap-around to 1 sample, 0 samples or 8 positions).
TEST(HostileSizes, CountsAreCheckedInTheirTypeWithTheirLimits) {
  test::TempDir dir;
  const Inputs in = WriteInputs(dir);
  const std::string out = " -o " + Q(dir.File("out.csv"));
  const std::string sim = "simulate --truth " + Q(in.truth) + " --sigma 1e-5 --seed 1";
  ExpectRefused(dir, sim + " --samples 4294967297" + out,
                {"flag '--samples': 4294967297 is out of range (1..10000000)"});
  ExpectRefused(dir, sim + " --samples 2147483648" + out,
                {"flag '--samples': 2147483648 is out of range (1..10000000)"});
  ExpectRefused(dir, sim + " --samples 0" + out, {"flag '--samples': 0 is out of range"});
  ExpectRefused(dir, sim + " --samples 99999999999999999999999" + out,
                {"flag '--samples'", "out of range (1..10000000)"});
  ExpectRefused(dir, sim + " --samples 1.5" + out,
                {"flag '--samples': expected an integer, found '1.5'"});
  ExpectRefused(
      dir, "simulate --truth " + Q(in.truth) + " --samples 10 --seed 18446744073709551616" + out,
      {"flag '--seed': 18446744073709551616 is out of range (0..18446744073709551615)"});
  ExpectRefused(dir, "simulate --truth " + Q(in.truth) + " --samples 10 --seed -1" + out,
                {"flag '--seed': -1 is out of range"});

  const std::string mc =
      "montecarlo " + Q(in.config) + " " + Q(in.truth) + " --seed 1 -o " + Q(dir.File("mc.yaml"));
  ExpectRefused(dir, mc + " --trials 4294967298",
                {"flag '--trials': 4294967298 is out of range (2..1000000)"});
  ExpectRefused(dir, mc + " --trials 5 --threads 4294967297",
                {"flag '--threads': 4294967297 is out of range (0..1024)"});

  const std::string yaml_out = " -o " + Q(dir.File("d.yaml"));
  ExpectRefused(dir, "design --optimize --positions 4294967304" + yaml_out,
                {"flag '--positions': 4294967304 is out of range (1..200)"});
  ExpectRefused(dir, "design --optimize --positions 1000000" + yaml_out,
                {"flag '--positions': 1000000 is out of range (1..200)"});
  ExpectRefused(dir, "design --optimize --positions 8 --starts 4294967297" + yaml_out,
                {"flag '--starts': 4294967297 is out of range (1..1000)"});
  ExpectRefused(dir, "design --optimize --smallest --max-positions 4294967297" + yaml_out,
                {"flag '--max-positions': 4294967297 is out of range (1..200)"});
  ExpectRefused(dir, "design --samples 4294967297" + yaml_out,
                {"flag '--samples': 4294967297 is out of range (1..10000000)"});

  // The same counts in a config file: file:line, the key and the limit.
  test::TempDir cfg_dir;
  const Inputs bad = WriteInputs(cfg_dir, "plan:\n  samples_per_position: 4294967297\n");
  ExpectRefused(cfg_dir,
                "simulate " + Q(bad.config) + " --truth " + Q(bad.truth) + " --seed 1 -o " +
                    Q(cfg_dir.File("out.csv")),
                {bad.config + ":2: 'plan.samples_per_position': 4294967297 is out of range "
                              "(1..10000000)"});
  test::WriteText(bad.config, "plan:\n  samples_per_position: 2147483648\n");
  ExpectRefused(cfg_dir, "design " + Q(bad.config) + " -o " + Q(cfg_dir.File("d.yaml")),
                {bad.config + ":2: 'plan.samples_per_position': 2147483648 is out of range"});
}

// Class 2: every grid, search and generated size is bounded before any work.
TEST(HostileSizes, GridsSearchesAndGeneratedSizesAreBounded) {
  test::TempDir dir;
  const Inputs in = WriteInputs(dir);
  const std::string yaml_out = " -o " + Q(dir.File("d.yaml"));
  ExpectRefused(dir, "design --sweep-tilt 0:90:1e-9" + yaml_out,
                {"--sweep-tilt '0:90:1e-9'", "the limit is 100000"});
  ExpectRefused(dir, "design --sweep-tilt 0:nan:5" + yaml_out,
                {"--sweep-tilt '0:nan:5'", "finite"});
  ExpectRefused(dir, "design --sweep-tilt 0:inf:5" + yaml_out,
                {"--sweep-tilt '0:inf:5'", "finite"});
  ExpectRefused(dir, "design --sweep-tilt -1e9:1e9:1" + yaml_out,
                {"--sweep-tilt '-1e9:1e9:1'", "within +-360 deg"});
  ExpectRefused(dir, "design --optimize --positions 8 --grid-step 0.001" + yaml_out,
                {"flag '--grid-step': 0.001 deg gives", "the limit is 20000"});
  ExpectRefused(dir, "design --optimize --positions 8 --grid-step 1e-300" + yaml_out,
                {"flag '--grid-step'", "the limit is 20000"});
  ExpectRefused(dir, "design --optimize --positions 200 --starts 1000" + yaml_out,
                {"--starts", "--positions", "--grid-step", "the limit is 10000000"});
  ExpectRefused(dir, "design --optimize --positions 8 --tilt-range 0:1e300" + yaml_out,
                {"--tilt-range", "within +-360 deg"});
  ExpectRefused(dir, "design --optimize --positions 8 --rotary-range nan:5" + yaml_out,
                {"--rotary-range", "finite"});

  const std::string out = " -o " + Q(dir.File("out.csv"));
  const std::string sim = "simulate --truth " + Q(in.truth) + " --sigma 1e-5 --seed 1";
  std::string temps;
  for (int i = 0; i <= limits::kMaxTemperaturePlateaus; ++i)
    temps += (i ? "," : "") + std::to_string(i);
  ExpectRefused(dir, sim + " --samples 1 --temps " + temps + out,
                {"--temps: more than 1000 temperatures (the limit)"});
  ExpectRefused(dir, sim + " --continuous --dwell 1e300" + out,
                {"--continuous", "rows", "the limit is 1000000000"});
  // 200 positions x 1e7 samples: 2e9 rows, beyond the 1e9 of one file.
  std::string scheme = "positions:\n";
  for (int k = 0; k < 200; ++k) scheme += "  - [" + std::to_string(k) + ", 0]\n";
  test::WriteText(dir.File("wide.yaml"), scheme);
  ExpectRefused(dir, sim + " --scheme " + Q(dir.File("wide.yaml")) + " --samples 10000000" + out,
                {"--samples 10000000 x 200 positions", "the limit is 1000000000"});
  // Monte Carlo: a trial draws each position's statistics, not its samples
  // (SimulateDatasetStatistics), so 1e7 samples per position (the plan's
  // limit) cost what 100 do: the run is bounded by its trial count alone and
  // no longer refused as trials x positions x samples.
  test::WriteText(in.config, "plan:\n  samples_per_position: 10000000\n");
  const test::CliRun big = test::RunCli("montecarlo " + Q(in.config) + " " + Q(in.truth) +
                                        " --trials 50 -o " + Q(dir.File("mc.yaml")));
  EXPECT_EQ(big.exit_code, 0) << big.err;
  EXPECT_NE(big.out.find("50/50 trials fitted"), std::string::npos) << big.out;
}

// Class 3: the distinct-position count and the header's duplicate check are
// O(n log n) / O(n), and a header is capped. 1e6 distinct positions take
// ~5e11 comparisons the quadratic way (beyond the 600 s ctest timeout).
TEST(HostileSizes, DistinctPositionsAndCsvHeaderChecksAreNotQuadratic) {
  Scheme s;
  const int n = 1'000'000;
  s.positions.reserve(n + 2);
  for (int k = 0; k < n; ++k) s.positions.push_back({k * 1e-3, (k % 7) * 45.0});
  EXPECT_EQ(DistinctPositions(s), n);
  s.positions.push_back(s.positions[12345]);
  s.positions.push_back({-0.0, 0.0});  // the same angle as {0, 0}
  EXPECT_EQ(DistinctPositions(s), n);

  // The eight scheme repeated 12,500 times (1e5 positions): 8 distinct.
  test::TempDir dir;
  const Inputs in = WriteInputs(dir);
  std::string yaml = "positions:\n";
  for (int rep = 0; rep < 12'500; ++rep)
    for (const Position& p : EightPositionScheme().positions)
      yaml += "  - [" + std::to_string(p.tilt_deg) + ", " + std::to_string(p.rotary_deg) + "]\n";
  test::WriteText(dir.File("big.yaml"), yaml);
  const test::CliRun ok =
      test::RunCli("simulate --truth " + Q(in.truth) + " --scheme " + Q(dir.File("big.yaml")) +
                   " --samples 1 --seed 1 -o " + Q(dir.File("big.csv")));
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_EQ(CountLines(test::ReadText(dir.File("big.csv"))), 100'001);
  std::remove(dir.File("big.csv").c_str());

  // A 200,000-column header: refused at file:line with the cap.
  std::string header = "position,tilt_deg,rotary_deg,vx,vy,vz";
  for (int c = 0; c < 200'000; ++c) header += ",extra" + std::to_string(c);
  test::WriteText(dir.File("wide.csv"),
                  header + "\n1,0,0,0,0,1" + std::string(200'000, ',') + "\n");
  ExpectRefused(
      dir,
      "calibrate " + Q(in.config) + " " + Q(dir.File("wide.csv")) + " -o " + Q(dir.File("r.yaml")),
      {dir.File("wide.csv") + ":1: the header has more than 10000 columns (the limit)"});
  // Under the cap, a duplicate is still found, at its column.
  header = "position,tilt_deg,rotary_deg,vx,vy,vz";
  for (int c = 0; c < 9'000; ++c) header += ",extra" + std::to_string(c);
  test::WriteText(dir.File("dup.csv"), header + ",extra17\n");
  ExpectRefused(
      dir,
      "calibrate " + Q(in.config) + " " + Q(dir.File("dup.csv")) + " -o " + Q(dir.File("r.yaml")),
      {dir.File("dup.csv") + ":1:9007: duplicate column 'extra17'"});
}

// Class 4: simulate and apply stream their output (constant memory; the
// 1e8-sample figure is in docs/reliability.md, "Measurements"), with the right rows.
TEST(HostileSizes, SimulateAndApplyStreamTheRightRows) {
  test::TempDir dir;
  const Inputs in = WriteInputs(dir);
  test::CliRun run =
      test::RunCli("simulate --truth " + Q(in.truth) +
                   " --samples 150000 --sigma 1e-5 --seed 3 -o " + Q(dir.File("d.csv")));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const std::string data = test::ReadText(dir.File("d.csv"));
  // Header, then 8 positions x 150,000 rows: more than one 1 MiB piece.
  EXPECT_EQ(CountLines(data), 1 + 8 * 150'000);
  EXPECT_EQ(data.rfind("position,tilt_deg,rotary_deg,time_s,vx,vy,vz\n", 0), 0u);
  const size_t last = data.rfind('\n', data.size() - 2);
  EXPECT_EQ(data.compare(last + 1, 2, "8,"), 0) << data.substr(last);
  // The streamed text is the text SimulateCsv builds whole.
  {
    SimulationOptions o;
    o.samples_per_position = 150'000;
    o.sigma = 1e-5;
    o.seed = 3;
    EXPECT_TRUE(data == SimulateCsv(test::QuartzFlexTruth(), EightPositionScheme(), o));
  }

  run = test::RunCli("calibrate " + Q(in.config) + " " + Q(dir.File("d.csv")) + " -o " +
                     Q(dir.File("r.yaml")));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  run = test::RunCli("apply " + Q(dir.File("r.yaml")) + " " + Q(dir.File("d.csv")) + " -o " +
                     Q(dir.File("a.csv")));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const std::string applied = test::ReadText(dir.File("a.csv"));
  EXPECT_EQ(CountLines(applied), 1 + 8 * 150'000);
  EXPECT_EQ(applied.rfind("position,tilt_deg,rotary_deg,fx_g,", 0), 0u);

  // A bad row after megabytes of good ones: no output, no temporary file.
  std::remove(dir.File("a.csv").c_str());
  test::WriteText(dir.File("d.csv"), data + "9,0,0,1,nan,0,1\n");
  ExpectRefused(
      dir,
      "apply " + Q(dir.File("r.yaml")) + " " + Q(dir.File("d.csv")) + " -o " + Q(dir.File("a.csv")),
      {dir.File("d.csv") + ":" + std::to_string(2 + 8 * 150'000) + ":"});
}

// Class 4, the fit: a dataset of more single-row positions than a fit can
// hold is refused while it is read, at the row past the limit.
TEST(HostileSizes, TooManyPositionsAreRefusedWhileReading) {
  test::TempDir dir;
  const Inputs in = WriteInputs(dir);
  std::string csv = "position,tilt_deg,rotary_deg,vx,vy,vz\n";
  csv.reserve(40u * (limits::kMaxDatasetPositions + 2));
  for (int k = 0; k <= limits::kMaxDatasetPositions; ++k) {
    csv += "p" + std::to_string(k) + "," + std::to_string(k % 360) + ",0,0,0,1\n";
  }
  test::WriteText(dir.File("many.csv"), csv);
  csv.clear();
  ExpectRefused(
      dir,
      "calibrate " + Q(in.config) + " " + Q(dir.File("many.csv")) + " -o " + Q(dir.File("r.yaml")),
      {dir.File("many.csv") + ":1000002: position 'p1000000' is position 1000001; "
                              "the limit is 1000000 positions"});
}

}  // namespace
}  // namespace abical
