// The command line's conventions (CLI11 behind src/cli/cli.h): choices checked
// at parse time and blamed on the flag, --version on every command, `abical
// help CMD` equal to `abical CMD --help`, typed placeholders, defaults and
// examples in --help, and the messages of the old parser kept.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <stdlib.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "test_support.h"

namespace abical {
namespace {

const std::vector<std::string> kCommands = {
    "calibrate", "design",      "simulate", "montecarlo", "report", "compare",    "apply",
    "export",    "check-split", "noise",    "registry",   "run",    "instruments"};

std::string Src(const std::string& rel) { return test::SourceDir() + "/" + rel; }

TEST(CliConventions, EveryCommandAnswersVersionAndHelp) {
  const test::CliRun top = test::RunCli("--version");
  ASSERT_EQ(top.exit_code, 0);
  EXPECT_EQ(top.out.rfind("abical ", 0), 0u) << top.out;
  EXPECT_NE(top.out.find("(git "), std::string::npos) << top.out;
  for (const std::string& c : kCommands) {
    SCOPED_TRACE(c);
    const test::CliRun v = test::RunCli(c + " --version");
    EXPECT_EQ(v.exit_code, 0);
    EXPECT_EQ(v.out, top.out);
    // Also after other arguments.
    EXPECT_EQ(test::RunCli(c + " some.yaml --version").out, top.out);
    const test::CliRun help = test::RunCli(c + " --help");
    EXPECT_EQ(help.exit_code, 0);
    EXPECT_EQ(test::RunCli("help " + c).out, help.out);
    EXPECT_EQ(help.out.rfind("usage: abical " + c, 0), 0u) << help.out;
    EXPECT_NE(help.out.find("\nflags:\n"), std::string::npos) << help.out;
    EXPECT_NE(help.out.find("\nexamples:\n  abical " + c + " "), std::string::npos) << help.out;
    EXPECT_NE(help.out.find("--version"), std::string::npos) << help.out;
  }
}

TEST(CliConventions, HelpShowsTypedPlaceholdersDefaultsAndChoices) {
  const std::string h = test::RunCli("calibrate --help").out;
  EXPECT_NE(h.find("--loss none|huber|cauchy=none"), std::string::npos) << h;
  EXPECT_NE(h.find("--orientation known|unknown=known"), std::string::npos) << h;
  EXPECT_NE(h.find("--out-format yaml|json=yaml"), std::string::npos) << h;
  EXPECT_NE(h.find("--report FILE.html"), std::string::npos) << h;
  EXPECT_NE(h.find("--columns TARGET=SOURCE,..."), std::string::npos) << h;
  const std::string d = test::RunCli("design --help").out;
  EXPECT_NE(d.find("--starts K=8"), std::string::npos) << d;
  EXPECT_NE(d.find("--structure free|eight=free"), std::string::npos) << d;
}

// The example: `--loss foo` used to be reported as an error of the
// config file (robust.loss); now the flag is blamed, before any file is read.
TEST(CliConventions, ChoicesAreCheckedAtParseTimeAndBlameTheFlag) {
  struct Case {
    std::string args, message;
  };
  const std::vector<Case> cases = {
      {"calibrate nowhere.yaml nowhere.csv --loss foo",
       "flag '--loss': expected one of none, huber or cauchy; found 'foo'"},
      {"calibrate nowhere.yaml nowhere.csv --model quadratic",
       "flag '--model': expected full or linear, found 'quadratic'"},
      {"calibrate nowhere.yaml nowhere.csv --orientation sideways",
       "flag '--orientation': expected known or unknown, found 'sideways'"},
      {"calibrate nowhere.yaml nowhere.csv --row-sigma median",
       "flag '--row-sigma': expected mean or sample, found 'median'"},
      {"calibrate nowhere.yaml nowhere.csv --format xls",
       "flag '--format': expected one of auto, csv or imu_tk; found 'xls'"},
      {"design --structure twelve", "flag '--structure': expected free or eight, found 'twelve'"},
      {"export nowhere.yaml --to kalibr -o x",
       "flag '--to': expected imu_tk or imucal, found 'kalibr'"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.args);
    const test::CliRun r = test::RunCli(c.args);
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("nowhere"), std::string::npos) << "a file was read: " << r.err;
  }
}

TEST(CliConventions, ParseErrorsKeepTheirWords) {
  test::CliRun r = test::RunCli("calibrate a.yaml b.csv --bogus");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("unknown flag '--bogus'"), std::string::npos) << r.err;
  r = test::RunCli("calibrate a.yaml b.csv --bogus=3");
  EXPECT_NE(r.err.find("unknown flag '--bogus'"), std::string::npos) << r.err;
  r = test::RunCli("calibrate a.yaml b.csv -o");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("flag '-o' needs a value"), std::string::npos) << r.err;
  r = test::RunCli("calibrate a.yaml b.csv --nonlinearity=yes");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("flag '--nonlinearity' takes no value"), std::string::npos) << r.err;
  r = test::RunCli("calibrate a.yaml b.csv --columns vq=acc_x");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("flag '--columns': unknown column 'vq'"), std::string::npos) << r.err;
}

// Flags in any order around the positionals, values after '=' or as the next
// word (a negative number is a value), the last of a repeated flag wins.
TEST(CliConventions, FlagsAndPositionalsInAnyOrder) {
  test::TempDir dir;
  const std::string cfg = Src("configs/eight_position.yaml");
  const std::string data = Src("datasets/abi_eight.csv");
  const test::CliRun a =
      test::RunCli("calibrate --model=linear " + cfg + " -o " + dir.File("a.yaml") + " " + data);
  ASSERT_EQ(a.exit_code, 0) << a.err;
  const test::CliRun b = test::RunCli("calibrate " + cfg + " " + data +
                                      " --model full --model linear -o " + dir.File("b.yaml"));
  ASSERT_EQ(b.exit_code, 0) << b.err;
  EXPECT_EQ(test::ReadText(dir.File("a.yaml")).find("model: linear") != std::string::npos,
            test::ReadText(dir.File("b.yaml")).find("model: linear") != std::string::npos);
  const test::CliRun g = test::RunCli("calibrate " + cfg + " " + data + " --gravity -1");
  EXPECT_EQ(g.exit_code, 2);
  EXPECT_EQ(g.err.find("needs a value"), std::string::npos) << g.err;
}

// One vocabulary: --turntable takes the same words in calibrate and design.
TEST(CliConventions, TurntableAllInCalibrateAsInDesign) {
  const std::string cfg = Src("configs/twelve_position.yaml");
  const test::CliRun d = test::RunCli("design " + cfg + " --turntable all");
  EXPECT_EQ(d.err.find("unknown turntable error"), std::string::npos) << d.err;
  const test::CliRun c =
      test::RunCli("calibrate " + cfg + " " + Src("datasets/abi_twelve.csv") + " --turntable all");
  EXPECT_EQ(c.err.find("unknown turntable error"), std::string::npos) << c.err;
  EXPECT_EQ(c.err.find("unknown flag"), std::string::npos) << c.err;
  const test::CliRun bad =
      test::RunCli("calibrate " + cfg + " " + Src("datasets/abi_twelve.csv") + " --turntable al");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("unknown turntable error 'al'"), std::string::npos) << bad.err;
}

// Whether a pseudo-terminal can be made here (a container may have no
// /dev/pts); the reason when not.
bool CanMakePty(std::string* why) {
  const int master = posix_openpt(O_RDWR | O_NOCTTY);
  if (master < 0) {
    *why = std::string("posix_openpt: ") + std::strerror(errno);
    return false;
  }
  bool ok = grantpt(master) == 0 && unlockpt(master) == 0;
  if (!ok) *why = std::string("grantpt/unlockpt: ") + std::strerror(errno);
  const char* name = ok ? ptsname(master) : nullptr;
  const int slave = name != nullptr ? open(name, O_RDWR | O_NOCTTY) : -1;
  if (ok && slave < 0) {
    *why = std::string("opening the pseudo-terminal's slave: ") + std::strerror(errno);
    ok = false;
  }
  if (slave >= 0) close(slave);
  close(master);
  return ok;
}

// Progress with an ETA on a terminal only: under a pseudo-terminal (util-linux
// `script`) the optimiser's line shows and is erased before the result; with
// stderr captured (a pipe, as in every other test) there is none.
TEST(CliConventions, ProgressOnATerminalOnly) {
  const std::string design =
      std::string(ABICAL_CLI) + " design --optimize --positions 14 --turntable all --starts 20";
  const test::CliRun piped =
      test::RunCli("design --optimize --positions 14 --turntable all --starts 20");
  ASSERT_EQ(piped.exit_code, 0) << piped.err;
  EXPECT_EQ(piped.err.find("starts)"), std::string::npos) << piped.err;
  EXPECT_EQ(piped.err.find('\r'), std::string::npos);
  if (!test::FileExists("/usr/bin/script")) GTEST_SKIP() << "no /usr/bin/script for a terminal";
  if (std::string why; !CanMakePty(&why))
    GTEST_SKIP() << "no pseudo-terminal can be made on this machine (" << why
                 << "): the terminal half is not checked";
  test::TempDir dir;
  const std::string cmd = "/usr/bin/script -qec '" + design + "' /dev/null > " +
                          dir.File("tty.txt") + " 2> " + dir.File("script.err");
  const int rc = std::system(cmd.c_str());
  const std::string script_err = test::ReadText(dir.File("script.err"));
  if (rc != 0 && script_err.find("failed to create pseudo-terminal") != std::string::npos)
    GTEST_SKIP() << "script could not make a pseudo-terminal: " << script_err;
  ASSERT_EQ(rc, 0) << script_err;
  const std::string tty = test::ReadText(dir.File("tty.txt"));
  EXPECT_NE(tty.find("design: "), std::string::npos) << tty;
  EXPECT_NE(tty.find("/20 starts), about "), std::string::npos) << tty;
  EXPECT_NE(tty.find(" s left"), std::string::npos) << tty;
  // Erased ("\r" + erase-line) before the result is printed.
  EXPECT_NE(tty.find("\r\033[Koptimal design"), std::string::npos) << tty;
}

}  // namespace
}  // namespace abical
