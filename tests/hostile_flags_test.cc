// Hostile flags and environment (issue 26, classes 16, 18, 19, 20): a write
// error on standard output is exit 2 naming it; --time and SOURCE_DATE_EPOCH
// are parsed strictly; design --target refuses duplicates and hex floats;
// every number flag refuses hex floats, inf and nan; extreme finite values
// are refused where they enter instead of giving inf or nan output.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "abical/design.h"
#include "abical/status.h"
#include "test_support.h"

namespace abical {
namespace {

// Runs the CLI with standard output on `out` (e.g. /dev/full).
test::CliRun RunTo(const std::string& args, const std::string& out) {
  test::TempDir t;
  const std::string cmd =
      "'" + std::string(ABICAL_CLI) + "' " + args + " >" + out + " 2>'" + t.File("err") + "'";
  const int status = std::system(cmd.c_str());
  test::CliRun r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.err = test::ReadText(t.File("err"));
  return r;
}

std::string Src(const std::string& rel) { return test::SourceDir() + "/" + rel; }

// Class 16: `abical design --format json > /dev/full` exited 0.
TEST(HostileStdout, WriteErrorsOnStandardOutputAreExit2) {
  if (!test::FileExists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  const std::string cfg = Src("configs/eight_position.yaml");
  const std::string data = Src("datasets/abi_eight.csv");
  for (const std::string& args :
       {std::string("design --format json"), std::string("design"), std::string("design --help"),
        std::string("--version"), std::string("--help"), "calibrate " + cfg + " " + data,
        std::string("report --help")}) {
    SCOPED_TRACE(args);
    const test::CliRun r = RunTo(args, "/dev/full");
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find("cannot write to standard output"), std::string::npos) << r.err;
    // The same command to a file is fine.
    test::TempDir t;
    EXPECT_EQ(RunTo(args, t.File("out")).exit_code, 0);
  }
}

// Class 18: a strict RFC 3339 parser.
TEST(HostileTimes, Rfc3339IsParsedStrictly) {
  struct Good {
    const char* text;
    int64_t epoch;
  };
  for (const Good& g : std::vector<Good>{{"1970-01-01T00:00:00Z", 0},
                                         {"2026-12-17T04:30:00Z", 1797481800},
                                         {"2026-12-17t04:30:00z", 1797481800},
                                         {"2026-12-17T04:30:00", 1797481800},
                                         {"2026-12-17", 1797465600},
                                         {"2026-12-17T06:30:00.123+02:00", 1797481800},
                                         {"2026-12-17T00:00:00-04:30", 1797481800},
                                         {"2024-02-29T00:00:00Z", 1709164800},
                                         {"9999-12-31T23:59:59Z", 253402300799}}) {
    auto t = ParseRfc3339(g.text, "t");
    ASSERT_TRUE(t.ok()) << g.text << ": " << t.status().message();
    EXPECT_EQ(*t, g.epoch) << g.text;
  }
  for (const char* bad : {"2020-01-02T01:-1:00Z",
                          "2020-+1-+2T+1:+2:+3Z",
                          "abc",
                          "1.5",
                          "-1",
                          "",
                          "2020-1-02",
                          "2020-01-02T1:02:03Z",
                          " 2020-01-02T01:02:03Z",
                          "2020-01-02T01:02:03Z ",
                          "2020-01-02 01:02:03Z",
                          "2020-01-02T01:02:03ZZ",
                          "2020-01-02T01:02:03+1:00",
                          "2020-01-02T01:02:03+24:00",
                          "2020-01-02T01:02:03.Z",
                          "2020-02-30T00:00:00Z",
                          "2021-02-29",
                          "1969-12-31T23:59:59Z",
                          "1970-01-01T00:00:00+00:01",
                          "2020-13-01",
                          "2020-01-02T24:00:00Z",
                          "2020-01-02T01:60:00Z",
                          "+2020-01-02",
                          "2020-01-02T01:02:03.1234567890Z",
                          "9999-12-31T23:59:59-00:01",
                          "2020\n-01-02"}) {
    auto t = ParseRfc3339(bad, "--time");
    EXPECT_FALSE(t.ok()) << "accepted '" << bad << "' as " << (t.ok() ? *t : 0);
    if (!t.ok()) {
      EXPECT_NE(t.status().message().find("--time"), std::string::npos);
    }
  }
}

// Class 18: registry add --time with the malformed times of the issue.
TEST(HostileTimes, RegistryAddRefusesMalformedTimes) {
  test::TempDir dir;
  const std::string result = dir.File("r.yaml");
  const std::string cfg = dir.File("c.yaml");
  test::WriteText(cfg, "noise:\n  sigma: 2e-5\nunit: {serial: SN-T-1}\n");
  auto run = test::RunCli("calibrate '" + cfg + "' '" + Src("datasets/abi_eight.csv") + "' -o '" +
                          result + "'");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  for (const std::string bad : {"2020-01-02T01:-1:00Z", "2020-+1-+2T+1:+2:+3Z", "abc", "1.5"}) {
    run = test::RunCli("registry add '" + result + "' --registry '" + dir.File("reg.sqlite") +
                       "' --time '" + bad + "'");
    EXPECT_EQ(run.exit_code, 2) << bad << ": " << run.out << run.err;
    EXPECT_NE(run.err.find("RFC 3339"), std::string::npos) << run.err;
  }
  run = test::RunCli("registry add '" + result + "' --registry '" + dir.File("reg.sqlite") +
                     "' --time 2020-01-02T03:04:05+01:00");
  EXPECT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.out.find("2020-01-02T02:04:05Z"), std::string::npos) << run.out;
}

// Class 18: SOURCE_DATE_EPOCH out of 0..253402300799 or not an integer is an
// error naming the variable (it fell back to the clock, or wrote year 219250468).
TEST(HostileTimes, SourceDateEpochIsCheckedNamingTheVariable) {
  test::TempDir dir;
  const std::string calibrate = "calibrate '" + Src("configs/eight_position.yaml") + "' '" +
                                Src("datasets/abi_eight.csv") + "' -o '" + dir.File("r.yaml") + "'";
  for (const std::string bad : {"abc", "1.5", "-1", "+5", " 5", "5 ", "0x10", "253402300800",
                                "6918840403200000", "99999999999999999999999"}) {
    setenv("SOURCE_DATE_EPOCH", bad.c_str(), 1);
    const test::CliRun r = test::RunCli(calibrate);
    EXPECT_EQ(r.exit_code, 2) << bad << ": " << r.err;
    EXPECT_NE(r.err.find("SOURCE_DATE_EPOCH"), std::string::npos) << bad << ": " << r.err;
    EXPECT_FALSE(test::FileExists(dir.File("r.yaml"))) << bad;
  }
  setenv("SOURCE_DATE_EPOCH", "253402300799", 1);
  test::CliRun r = test::RunCli(calibrate);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(test::ReadText(dir.File("r.yaml")).find("9999-12-31T23:59:59Z"), std::string::npos);
  setenv("SOURCE_DATE_EPOCH", "", 1);  // empty: unset
  r = test::RunCli(calibrate);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  unsetenv("SOURCE_DATE_EPOCH");
}

// Class 19: duplicates, hex floats, inf and nan in --target.
TEST(HostileTargets, DuplicatesAndHexFloatsAreRefused) {
  for (const char* bad : {"bias:6ug,bias:5ug", "bias:0x1p-2ug", "bias:0X1P-2ug", "bias:infug",
                          "bias:infinityug", "bias:nan(1)ug", "bias: 5ug", "bias:5ug,",
                          "mis:2arcsec,scale:1ppm,mis:3arcsec", "bias:1e999ug", "bias:.ug"}) {
    auto t = ParseSigmaTargets(bad);
    EXPECT_FALSE(t.ok()) << bad;
    if (!t.ok()) {
      EXPECT_NE(t.status().message().find("--target"), std::string::npos);
    }
  }
  auto ok = ParseSigmaTargets("bias:5ug,bias_z:2.5e0ug,mis:+.5arcsec");
  ASSERT_TRUE(ok.ok()) << ok.status().message();
  EXPECT_EQ(ok->size(), 3u);
  EXPECT_DOUBLE_EQ((*ok)[2].people, 0.5);
  test::TempDir dir;
  const std::string model = dir.File("n.yaml");
  const std::string term = "{white: {value: 1.0e-5, sigma: 0}}";
  test::WriteText(model, "noise: {x: " + term + ", y: " + term + ", z: " + term + "}\n");
  for (const std::string t : {"bias:6ug,bias:5ug", "bias:0x1p-2ug"}) {
    auto r = test::RunCli("design --scheme eight --noise " + model + " --target '" + t + "'");
    EXPECT_EQ(r.exit_code, 2) << t << ": " << r.out << r.err;
    EXPECT_NE(r.err.find("--target"), std::string::npos) << t << ": " << r.err;
  }
}

TEST(HostileNumbers, DecimalOnly) {
  double v = 0;
  for (const char* good : {"1", "-1", "+1", "1.", ".5", "1e5", "1E-5", "-0", "1.5e+3"})
    EXPECT_TRUE(ParseDecimal(good, &v)) << good;
  for (const char* bad : {"", "0x10", "0x1p-2", "inf", "-inf", "nan", "infinity", "1e999", " 1",
                          "1 ", "1,5", "1e", ".", "e5", "--1", "1..2", "1e5.5", "nan(0)"})
    EXPECT_FALSE(ParseDecimal(bad, &v)) << bad;
  EXPECT_EQ(DecimalPrefix("5ug"), 1u);
  EXPECT_EQ(DecimalPrefix("5eug"), 1u);
  EXPECT_EQ(DecimalPrefix("-2.5e-3arcsec"), 7u);
  EXPECT_EQ(DecimalPrefix("0x1p-2"), 1u);
}

// Class 19: every number flag refuses hex floats, inf and nan.
TEST(HostileNumbers, EveryNumberFlagRefusesHexInfAndNan) {
  test::TempDir dir;
  const std::string truth = Src("datasets/abi_truth.yaml");
  const std::string sim =
      "simulate --truth " + truth + " --seed 1 --samples 3 -o " + dir.File("s.csv");
  const std::vector<std::string> commands = {
      sim + " --sigma ",
      sim + " --angle-sigma-arcsec ",
      sim + " --rate ",
      sim + " --tilt ",
      sim + " --temps 20,",
      sim + " --temps 20,40 --temp-noise ",
      sim + " --continuous --dwell ",
      sim + " --continuous --vibration ",
      "design --sigma ",
      "design --tilt ",
      "design --sweep-tilt 20:60:",
      "design --optimize --grid-step ",
      "design --optimize --tilt-range 0:",
      "design --dwell-s ",
      "design --dwell-s 10 --move-s ",
      "noise " + Src("datasets/abi_eight.csv") + " --rate ",
      "noise " + Src("datasets/abi_eight.csv") + " --nominal-scale "};
  for (const std::string& c : commands) {
    const size_t at = c.rfind(" --") + 1;
    const std::string flag = c.substr(at, c.find(' ', at) - at);
    for (const std::string v : {"0x1p-2", "inf", "nan", "-inf", "1e999", "0x10"}) {
      const test::CliRun r = test::RunCli(c + v);
      EXPECT_EQ(r.exit_code, 2) << c << v << ": " << r.out << r.err;
      EXPECT_NE(r.err.find(flag), std::string::npos) << c << v << ": " << r.err;
      EXPECT_FALSE(test::FileExists(dir.File("s.csv"))) << c << v;
    }
  }
}

// Class 20: extreme finite values are refused where they enter, naming the
// flag and the range (they wrote -inf, .nan with exit 0).
TEST(HostileNumbers, ExtremeFiniteValuesAreRefusedWhereTheyEnter) {
  test::TempDir dir;
  const std::string truth = Src("datasets/abi_truth.yaml");
  const std::string out = dir.File("s.csv");
  const std::string sim = "simulate --truth " + truth + " --seed 1 --samples 3 -o " + out;
  struct Case {
    std::string args, flag;
  };
  for (const Case& c : std::vector<Case>{
           {sim + " --sigma 1e308", "--sigma"},
           {sim + " --sigma 1e7", "--sigma"},
           {sim + " --angle-sigma-arcsec 1e308", "--angle-sigma-arcsec"},
           {sim + " --rate 1e-308", "--rate"},
           {sim + " --rate 1e308", "--rate"},
           {sim + " --tilt 1e308", "--tilt"},
           {sim + " --temps 20,1e308", "--temps"},
           {sim + " --temps 20,40 --temp-noise 1e308", "--temp-noise"},
           {sim + " --continuous --vibration 1e308", "--vibration"},
           {sim + " --continuous --overshoot 1e308", "--overshoot"},
           {sim + " --continuous --dwell 1e308", "--dwell"},
           {"calibrate " + Src("configs/eight_position.yaml") + " " +
                Src("datasets/abi_eight.csv") + " --sigma-floor 1e308 -o " + out,
            "--sigma-floor"},
           {"calibrate " + Src("configs/eight_position.yaml") + " " +
                Src("datasets/abi_eight.csv") + " --angle-sigma-arcsec 1e308 -o " + out,
            "--angle-sigma-arcsec"},
           {"design --sigma 1e308", "--sigma"},
           {"design --tilt 1e308", "--tilt"},
           {"design --dwell-s 1e308", "--dwell-s"},
           {"noise " + Src("datasets/abi_eight.csv") + " --rate 1e-308", "--rate"},
           {"noise " + Src("datasets/abi_eight.csv") + " --nominal-scale 1e-308",
            "--nominal-scale"}}) {
    const test::CliRun r = test::RunCli(c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args << ": " << r.err;
    EXPECT_NE(r.err.find(c.flag), std::string::npos) << c.args << ": " << r.err;
    EXPECT_FALSE(test::FileExists(out)) << c.args;
  }
  // The edges of the ranges still work, and write finite numbers only.
  const test::CliRun r = test::RunCli(sim + " --sigma 1e6 --rate 1e-6 --tilt -360");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string csv = test::ReadText(out);
  EXPECT_EQ(csv.find("inf"), std::string::npos);
  EXPECT_EQ(csv.find("nan"), std::string::npos);
}

}  // namespace
}  // namespace abical
