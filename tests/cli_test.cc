// The command line's contract (issue 2): help text, exit codes, the result
// file's keys, and that no input is ever overwritten.
#include <gtest/gtest.h>

#include <string>

#include "abical/result.h"
#include "test_support.h"

namespace abical {
namespace {

std::string Src(const std::string& rel) { return test::SourceDir() + "/" + rel; }

TEST(Cli, HelpListsCommandsAndEveryFlag) {
  test::CliRun r = test::RunCli("--help");
  ASSERT_EQ(r.exit_code, 0);
  for (const char* c : {"calibrate", "design", "simulate", "exit codes"}) {
    EXPECT_NE(r.out.find(c), std::string::npos) << c;
  }
  const std::pair<const char*, std::vector<const char*>> cmds[] = {
      {"calibrate", {"-o", "--model"}},
      {"design", {"--scheme", "--tilt", "--sweep-tilt"}},
      {"simulate",
       {"--truth", "--scheme", "--tilt", "--samples", "--sigma", "--angle-sigma-arcsec", "--seed",
        "-o"}},
  };
  for (const auto& [cmd, flags] : cmds) {
    r = test::RunCli(std::string(cmd) + " --help");
    ASSERT_EQ(r.exit_code, 0) << cmd;
    for (const char* f : flags) {
      EXPECT_NE(r.out.find(std::string(f) + " "), std::string::npos) << cmd << " " << f;
    }
  }
}

TEST(Cli, UsageErrorsExitWith2) {
  EXPECT_EQ(test::RunCli("").exit_code, 2);
  EXPECT_EQ(test::RunCli("frobnicate").exit_code, 2);
  EXPECT_EQ(test::RunCli("calibrate").exit_code, 2);
  EXPECT_EQ(test::RunCli("calibrate a.yaml").exit_code, 2);
  const test::CliRun r = test::RunCli("design --no-such-flag");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--no-such-flag"), std::string::npos) << r.err;
  EXPECT_EQ(test::RunCli("calibrate '" + Src("configs/eight_position.yaml") + "' '" +
                         Src("datasets/abi_eight.csv") + "' --model quadratic")
                .exit_code,
            2);
  EXPECT_EQ(
      test::RunCli("calibrate '" + Src("configs/eight_position.yaml") + "' /no/such.csv").exit_code,
      2);
}

TEST(Cli, CalibrateNeverWritesOverAnInput) {
  test::TempDir dir;
  const std::string data = dir.File("d.csv"), cfg = dir.File("c.yaml");
  const std::string text = test::ReadText(Src("datasets/abi_eight.csv"));
  test::WriteText(data, text);
  test::WriteText(cfg, test::ReadText(Src("configs/eight_position.yaml")));
  for (const std::string& target : {data, cfg}) {
    const test::CliRun r =
        test::RunCli("calibrate '" + cfg + "' '" + data + "' -o '" + target + "'");
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find("input"), std::string::npos) << r.err;
  }
  EXPECT_TRUE(test::ReadText(data) == text);
  EXPECT_EQ(test::ListDir(dir.path()).size(), 2u);
}

// The result file is the contract later parts read: every key of issue 2.
TEST(Cli, ResultFileHasTheContractKeysAndReadsBack) {
  test::TempDir dir;
  const std::string out = dir.File("r.yaml");
  for (const char* model : {"linear", "full"}) {
    const test::CliRun r =
        test::RunCli("calibrate '" + Src("configs/eight_position.yaml") + "' '" +
                     Src("datasets/abi_eight.csv") + "' --model " + model + " -o '" + out + "'");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    // The summary, in people's units with 1 sigma.
    for (const char* s : {"bias_x", "ug", "ppm", "arcsec", "1 sigma"}) {
      EXPECT_NE(r.out.find(s), std::string::npos) << s << " in\n" << r.out;
    }
    const std::string y = test::ReadText(out);
    for (const char* key :
         {"abical_result: 1\n",
          "\nparameters:", "  bias_x: {value: ", "  mis_zy: {value: ", "\nheld:", "\nK:\n",
          "\nK_inv:\n", "\nbias: [", "\ncovariance:\n  names: [bias_x, ", "\n  estimated:\n",
          "\n  predicted:\n", "\nfit:\n  positions: 8\n  samples: 8000\n  dof: 12\n", "\n  rms: [",
          "\n  noise_sigma: [", "\n  chi2: "}) {
      EXPECT_NE(y.find(key), std::string::npos) << model << ": '" << key << "' missing";
    }
    EXPECT_NE(y.find(std::string("\nmodel: ") + model + "\n"), std::string::npos);
    auto back = ParseResultYaml(y, out);
    ASSERT_TRUE(back.ok()) << back.status().message();
    EXPECT_EQ(back->estimated.size(), 12u);
    EXPECT_EQ(back->fit.positions, 8);
    // A second run over an existing result replaces it atomically.
    ASSERT_EQ(test::ListDir(dir.path()).size(), 1u);
  }
}

}  // namespace
}  // namespace abical
