// Hostile input, one test per class of failure (files written, fail closed,
// inputs misread). Each case runs the real CLI and asserts, catalogue style:
// the exit code, that stderr names the file/line/key or flag, that no output
// and no temporary file appear, and that no input (or planted file) changed.
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "abical/model.h"
#include "abical/qa.h"
#include "abical/result.h"
#include "abical/simulate.h"
#include "estimation/linear_fit.h"
#include "test_support.h"
#include "util/io_util.h"

namespace abical {
namespace {

std::string Q(const std::string& s) { return "'" + s + "'"; }

std::string Truth() { return Q(test::SourceDir() + "/datasets/abi_truth.yaml"); }
std::string Sim() { return "simulate --truth " + Truth() + " --seed 1 --sigma 1e-5 --samples 2"; }

std::string GoodCsv(uint64_t seed = 7) {
  SimulationOptions o;
  o.samples_per_position = 20;
  o.sigma = 1e-5;
  o.seed = seed;
  return SimulateCsv(test::QuartzFlexTruth(), EightPositionScheme(), o);
}

const char kConfig[] = "noise:\n  sigma: 1e-5\n";

// Everything in a folder, by name (hidden files too), with contents (or
// "<kind>" for what is not a regular file, "-> target" for a link).
std::map<std::string, std::string> Snapshot(const std::string& dir) {
  std::map<std::string, std::string> out;
  for (const std::string& n : test::ListDir(dir)) {
    const std::string p = dir + "/" + n;
    struct stat st;
    if (lstat(p.c_str(), &st) != 0) continue;
    if (S_ISLNK(st.st_mode)) {
      char buf[4096];
      const ssize_t k = readlink(p.c_str(), buf, sizeof(buf) - 1);
      out[n] = "-> " + std::string(buf, k > 0 ? static_cast<size_t>(k) : 0);
    } else if (S_ISREG(st.st_mode)) {
      out[n] = test::ReadText(p);
    } else {
      out[n] = "<mode " + std::to_string(st.st_mode & S_IFMT) + ">";
    }
  }
  return out;
}

// One refused run: exit code, every stderr fragment, and the folder exactly
// as before (no output, no temporary, no input changed).
void ExpectRefused(const test::TempDir& dir, const std::string& args, int exit_code,
                   const std::vector<std::string>& stderr_has) {
  const auto before = Snapshot(dir.path());
  const test::CliRun run = test::RunCli(args);
  EXPECT_EQ(run.exit_code, exit_code) << args << "\n" << run.err;
  for (const std::string& s : stderr_has) {
    EXPECT_NE(run.err.find(s), std::string::npos) << "stderr lacks '" << s << "':\n" << run.err;
  }
  EXPECT_EQ(Snapshot(dir.path()), before) << "the folder changed: " << args;
}

// A valid result file of the eight scheme.
std::string GoodResultYaml(uint64_t seed = 3) {
  SimulationOptions o;
  o.samples_per_position = 20;
  o.sigma = 1e-5;
  o.seed = seed;
  auto fit = FitLinear(SimulateDataset(test::QuartzFlexTruth(), EightPositionScheme(), o),
                       LinearFitOptions{});
  EXPECT_TRUE(fit.ok()) << fit.status().message();
  return ResultToYaml(*fit);
}

CalibrationResult GoodResult(uint64_t seed = 3) {
  auto r = ParseResultYaml(GoodResultYaml(seed), "good.yaml");
  EXPECT_TRUE(r.ok()) << r.status().message();
  return *r;
}

// ---------------------------------------------------------------------------
// Files written

// -o on a device node, a FIFO, a folder or a symlink is refused; the thing
// named stays what it was.
TEST(HostileFiles, OutputOnSomethingNotARegularFileIsRefused) {
  test::TempDir dir;
  test::WriteText(dir.File("config.yaml"), kConfig);
  test::WriteText(dir.File("data.csv"), GoodCsv());
  test::WriteText(dir.File("victim.txt"), "precious\n");
  ASSERT_EQ(symlink(dir.File("victim.txt").c_str(), dir.File("link.yaml").c_str()), 0);
  ASSERT_EQ(symlink("/proc/self/fd/1", dir.File("stdout-link.yaml").c_str()), 0);
  ASSERT_EQ(mkfifo(dir.File("fifo.yaml").c_str(), 0644), 0);
  ASSERT_EQ(mkdir(dir.File("folder.yaml").c_str(), 0755), 0);
  // A copy of /dev/null (root can make device nodes; elsewhere skip that one).
  const bool have_dev = mknod(dir.File("null.yaml").c_str(), S_IFCHR | 0666, makedev(1, 3)) == 0;
  const std::string cal = "calibrate " + Q(dir.File("config.yaml")) + " " + Q(dir.File("data.csv"));
  for (const char* name :
       {"link.yaml", "stdout-link.yaml", "fifo.yaml", "folder.yaml", "null.yaml"}) {
    if (std::string(name) == "null.yaml" && !have_dev) continue;
    SCOPED_TRACE(name);
    const std::string target = dir.File(name);
    const char* kind = std::string(name).find("link") != std::string::npos ? "symbolic link"
                       : std::string(name) == "fifo.yaml"                  ? "FIFO"
                       : std::string(name) == "folder.yaml"                ? "directory"
                                                                           : "character device";
    ExpectRefused(dir, cal + " -o " + Q(target), 2, {name, kind});
    ExpectRefused(dir, cal + " --report " + Q(target), 2, {name, "--report", kind});
    ExpectRefused(dir, Sim() + " --scheme eight -o " + Q(target), 2, {name, kind});
  }
  EXPECT_EQ(test::ReadText(dir.File("victim.txt")), "precious\n");
  if (have_dev) {
    struct stat st;
    ASSERT_EQ(lstat(dir.File("null.yaml").c_str(), &st), 0);
    EXPECT_TRUE(S_ISCHR(st.st_mode));
  }
}

// The temporary is created with mkstemp: symlinks planted at every name the
// old scheme (OUT.tmp.PID) could use are neither followed nor replaced.
TEST(HostileFiles, PlantedTemporaryLinksAreNotFollowed) {
  test::TempDir dir;
  test::WriteText(dir.File("config.yaml"), kConfig);
  test::WriteText(dir.File("data.csv"), GoodCsv());
  test::WriteText(dir.File("victim.txt"), "precious\n");
  const int pid = static_cast<int>(getpid());
  for (int p = pid; p < pid + 400; ++p) {
    const std::string name = dir.File("out.yaml.tmp." + std::to_string(p));
    ASSERT_EQ(symlink(dir.File("victim.txt").c_str(), name.c_str()), 0);
  }
  const auto before = Snapshot(dir.path());
  const test::CliRun run = test::RunCli("calibrate " + Q(dir.File("config.yaml")) + " " +
                                        Q(dir.File("data.csv")) + " -o " + Q(dir.File("out.yaml")));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  auto after = Snapshot(dir.path());
  ASSERT_EQ(after.count("out.yaml"), 1u);
  EXPECT_NE(after["out.yaml"].find("abical_result"), std::string::npos);
  after.erase("out.yaml");
  EXPECT_EQ(after, before);  // victim and every planted link untouched, no temporary left
}

// A file-size limit (SIGXFSZ) in the middle of the write: a clear error, no
// output and no temporary left.
TEST(HostileFiles, FileSizeLimitLeavesNoTemporary) {
  test::TempDir dir;
  test::WriteText(dir.File("config.yaml"), kConfig);
  test::WriteText(dir.File("data.csv"), GoodCsv());
  // ulimit -f counts 1024-byte blocks: a result (~10 kB) does not fit in 2.
  const std::string args = "calibrate " + Q(dir.File("config.yaml")) + " " +
                           Q(dir.File("data.csv")) + " -o " + Q(dir.File("out.yaml"));
  const auto before = Snapshot(dir.path());
  const std::string cmd = "ulimit -f 2; '" + std::string(ABICAL_CLI) + "' " + args +
                          " >/dev/null 2>" +
                          Q(dir.path() + "/../xfsz.err." + std::to_string(getpid()));
  const int status = std::system(cmd.c_str());
  const std::string err_path = dir.path() + "/../xfsz.err." + std::to_string(getpid());
  const std::string err = test::ReadText(err_path);
  std::remove(err_path.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2) << err;
  EXPECT_NE(err.find("out.yaml"), std::string::npos) << err;
  EXPECT_NE(err.find("write failed"), std::string::npos) << err;
  EXPECT_EQ(Snapshot(dir.path()), before);
}

// SIGTERM while a large output is being written: the temporary is removed.
TEST(HostileFiles, TerminationDuringAWriteLeavesNoTemporary) {
  test::TempDir dir;
  const std::string out = dir.File("big.csv");
  for (int attempt = 0; attempt < 3; ++attempt) {
    const pid_t child = fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      const int devnull = open("/dev/null", O_WRONLY);
      dup2(devnull, 1);
      dup2(devnull, 2);
      const std::string truth = test::SourceDir() + "/datasets/abi_truth.yaml";
      execl(ABICAL_CLI, ABICAL_CLI, "simulate", "--truth", truth.c_str(), "--scheme", "twelve",
            "--seed", "1", "--sigma", "1e-5", "--samples", "100000", "-o", out.c_str(),
            static_cast<char*>(nullptr));
      _exit(127);
    }
    // Wait until the temporary exists, then terminate.
    bool saw_temp = false;
    for (int i = 0; i < 4000 && !saw_temp; ++i) {
      for (const auto& n : test::ListDir(dir.path()))
        saw_temp |= n.find(".tmp.") != std::string::npos;
      if (!saw_temp) usleep(1000);
    }
    kill(child, SIGTERM);
    int status = 0;
    waitpid(child, &status, 0);
    for (const auto& n : test::ListDir(dir.path())) {
      EXPECT_EQ(n.find(".tmp."), std::string::npos) << "temporary left behind: " << n;
    }
    if (saw_temp && WIFSIGNALED(status)) {
      EXPECT_EQ(WTERMSIG(status), SIGTERM);
      EXPECT_FALSE(test::FileExists(out));  // killed before the rename: no partial output
      return;
    }
    std::remove(out.c_str());
  }
  GTEST_SKIP() << "the write finished before the signal three times; nothing to check";
}

// An output over an input, compared by canonical path whether or not the
// output exists yet: a scheme named by a flag or by the config, two outputs
// naming one new file, and spellings through ./ and ../.
TEST(HostileFiles, OutputsNeverOverInputsOrEachOther) {
  test::TempDir dir;
  ASSERT_EQ(mkdir(dir.File("sub").c_str(), 0755), 0);
  test::WriteText(dir.File("data.csv"), GoodCsv());
  test::WriteText(dir.File("plan.yaml"), SchemeToYaml(EightPositionScheme(), ""));
  test::WriteText(dir.File("config.yaml"), std::string(kConfig));
  test::WriteText(dir.File("config-plan.yaml"),
                  std::string(kConfig) + "plan:\n  scheme: " + dir.File("plan.yaml") + "\n");
  const std::string cfg = Q(dir.File("config.yaml")), data = Q(dir.File("data.csv"));
  const std::string plan_alias = Q(dir.File("sub/../plan.yaml"));
  // The scheme given by --scheme.
  ExpectRefused(dir, Sim() + " --scheme " + Q(dir.File("plan.yaml")) + " -o " + plan_alias, 2,
                {"-o", "also an input", "plan.yaml"});
  ExpectRefused(dir, "design --scheme " + Q(dir.File("plan.yaml")) + " -o " + plan_alias, 2,
                {"-o", "also an input"});
  // The scheme named by the config's plan.scheme.
  ExpectRefused(dir, Sim() + " " + Q(dir.File("config-plan.yaml")) + " -o " + plan_alias, 2,
                {"also an input", "plan.yaml"});
  ExpectRefused(dir, "design " + Q(dir.File("config-plan.yaml")) + " -o " + plan_alias, 2,
                {"also an input", "plan.yaml"});
  // -o and --report naming one file that does not exist yet.
  ExpectRefused(dir,
                "calibrate " + cfg + " " + data + " -o " + Q(dir.File("x.yaml")) + " --report " +
                    Q(dir.path() + "/./sub/../x.yaml"),
                2, {"--report", "same file as -o"});
  // -o over the data through another spelling.
  ExpectRefused(dir, "calibrate " + cfg + " " + data + " -o " + Q(dir.File("sub/../data.csv")), 2,
                {"-o", "also an input"});
}

// ---------------------------------------------------------------------------
// Fail closed: results that cannot be judged are refused by compare, apply
// and report (exit 2, naming the file and the key).

std::string CutCovariance(const std::string& yaml) {
  const size_t a = yaml.find("\ncovariance:");
  const size_t b = yaml.find("\nfit:");
  EXPECT_NE(a, std::string::npos);
  EXPECT_NE(b, std::string::npos);
  return yaml.substr(0, a + 1) + yaml.substr(b + 1);
}

TEST(HostileFiles, ResultsThatCannotBeJudgedAreRefused) {
  test::TempDir dir;
  test::WriteText(dir.File("old.yaml"), GoodResultYaml(3));
  test::WriteText(dir.File("data.csv"), GoodCsv(5));
  struct Bad {
    std::string name;
    std::string yaml;
    std::vector<std::string> err;
  };
  std::vector<Bad> bad;
  {  // No covariance and a zero sigma.
    std::string y = CutCovariance(GoodResultYaml(4));
    const size_t p = y.find("sigma: ", y.find("bias_x:"));
    y.replace(p, y.find('}', p) - p, "sigma: 0");
    bad.push_back({"zero_sigma", y, {"covariance.estimated", "bias_x", "variance of 0"}});
  }
  {  // No covariance and no sigma at all.
    std::string y = CutCovariance(GoodResultYaml(4));
    const size_t p = y.find(", sigma: ", y.find("scale_y:"));
    y.erase(p, y.find('}', p) - p);
    bad.push_back({"missing_sigma", y, {"covariance.estimated", "scale_y"}});
  }
  {  // An asymmetric covariance.
    CalibrationResult r = GoodResult(4);
    r.cov_estimated(0, 3) += 0.5 * std::sqrt(r.cov_estimated(0, 0) * r.cov_estimated(3, 3));
    bad.push_back({"asymmetric", ResultToYaml(r), {"covariance.estimated", "not symmetric"}});
  }
  {  // Symmetric, every correlation within +-1, yet not positive semi-definite.
    CalibrationResult r = GoodResult(4);
    const int ids[3] = {0, 3, 6};
    const double c[3][3] = {{1, 0.9, 0.9}, {0.9, 1, -0.9}, {0.9, -0.9, 1}};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        if (i != j)
          r.cov_estimated(ids[i], ids[j]) = c[i][j] * std::sqrt(r.cov_estimated(ids[i], ids[i]) *
                                                                r.cov_estimated(ids[j], ids[j]));
    bad.push_back({"not_psd", ResultToYaml(r), {"covariance.estimated", "positive semi-definite"}});
  }
  {  // A negative variance.
    CalibrationResult r = GoodResult(4);
    r.cov_estimated(2, 2) = -r.cov_estimated(2, 2);
    bad.push_back({"negative_variance", ResultToYaml(r), {"covariance.estimated", "bias_z"}});
  }
  for (auto [key, value, what] :
       {std::tuple{"nominal_scale: 1", "nominal_scale: 0", "nominal_scale"},
        std::tuple{"chi2: ", "chi2: -1 #", "fit.chi2"},
        std::tuple{"p_value: ", "p_value: 1.5 #", "fit.p_value"}}) {
    std::string y = GoodResultYaml(4);
    const size_t p = y.find(key);
    ASSERT_NE(p, std::string::npos) << key;
    y.replace(p, std::string(key).size(), value);
    bad.push_back({what, y, {what}});
  }
  for (const Bad& b : bad) {
    SCOPED_TRACE(b.name);
    test::WriteText(dir.File("new.yaml"), b.yaml);
    std::vector<std::string> err = b.err;
    err.push_back("new.yaml");
    ExpectRefused(dir,
                  "compare " + Q(dir.File("old.yaml")) + " " + Q(dir.File("new.yaml")) + " -o " +
                      Q(dir.File("drift.yaml")),
                  2, err);
    ExpectRefused(dir,
                  "apply " + Q(dir.File("new.yaml")) + " " + Q(dir.File("data.csv")) + " -o " +
                      Q(dir.File("applied.csv")),
                  2, err);
    ExpectRefused(dir, "report " + Q(dir.File("new.yaml")) + " -o " + Q(dir.File("r.html")), 2,
                  err);
    std::remove(dir.File("new.yaml").c_str());
  }
  // The library's comparison fails closed too.
  CalibrationResult zero = GoodResult(4);
  zero.cov_estimated(1, 1) = 0.0;
  auto d = CompareResults(GoodResult(3), zero, DriftOptions());
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.status().message().find("new result"), std::string::npos);
}

// calibrate --report and report give the same exit code on a QA failure.
TEST(HostileFiles, QaFailureIsExitOneInCalibrateAndReport) {
  test::TempDir dir;
  test::WriteText(dir.File("data.csv"), GoodCsv());
  // bias_x is 2.1e-3: a limit of +-1e-3 fails.
  test::WriteText(dir.File("config.yaml"),
                  std::string(kConfig) + "qa:\n  bias_x: {min: -1.0e-3, max: 1.0e-3}\n");
  const test::CliRun cal =
      test::RunCli("calibrate " + Q(dir.File("config.yaml")) + " " + Q(dir.File("data.csv")) +
                   " -o " + Q(dir.File("r.yaml")) + " --report " + Q(dir.File("r.html")));
  EXPECT_EQ(cal.exit_code, 1) << cal.err;
  EXPECT_TRUE(test::FileExists(dir.File("r.html")));
  const test::CliRun rep =
      test::RunCli("report " + Q(dir.File("r.yaml")) + " --config " + Q(dir.File("config.yaml")) +
                   " -o " + Q(dir.File("r2.html")));
  EXPECT_EQ(rep.exit_code, 1) << rep.err;
  EXPECT_EQ(rep.exit_code, cal.exit_code);
}

// model.held: .nan or .inf is bad input naming the key.
TEST(HostileFiles, NonFiniteHeldValueIsBadInput) {
  test::TempDir dir;
  test::WriteText(dir.File("data.csv"), GoodCsv());
  for (const char* v : {".nan", ".inf", "-.inf"}) {
    SCOPED_TRACE(v);
    test::WriteText(dir.File("config.yaml"), std::string(kConfig) +
                                                 "model:\n  turntable: [tilt_zero]\n  held:\n"
                                                 "    tilt_zero: " +
                                                 v + "\n");
    ExpectRefused(dir,
                  "calibrate " + Q(dir.File("config.yaml")) + " " + Q(dir.File("data.csv")) +
                      " -o " + Q(dir.File("r.yaml")),
                  2, {"config.yaml:6", "model.held.tilt_zero", "finite"});
  }
}

// ---------------------------------------------------------------------------
// Inputs misread silently

TEST(HostileFiles, DirectoriesAndSpecialFilesAreRefusedAsInputs) {
  test::TempDir dir;
  test::WriteText(dir.File("config.yaml"), kConfig);
  test::WriteText(dir.File("data.csv"), GoodCsv());
  ASSERT_EQ(mkdir(dir.File("conf.d").c_str(), 0755), 0);
  ASSERT_EQ(mkfifo(dir.File("pipe.csv").c_str(), 0644), 0);
  const std::string out = " -o " + Q(dir.File("r.yaml"));
  ExpectRefused(dir, "calibrate " + Q(dir.File("conf.d")) + " " + Q(dir.File("data.csv")) + out, 2,
                {"conf.d", "directory", "not a regular file"});
  ExpectRefused(dir, "calibrate /dev/zero " + Q(dir.File("data.csv")) + out, 2,
                {"/dev/zero", "character device"});
  ExpectRefused(dir,
                "calibrate " + Q(dir.File("config.yaml")) + " " + Q(dir.File("pipe.csv")) + out, 2,
                {"pipe.csv", "FIFO"});
  ExpectRefused(dir,
                "calibrate " + Q(dir.File("config.yaml")) + " /dev/stdin" + out + " </dev/null", 2,
                {"/dev/stdin", "not a regular file"});
  ExpectRefused(dir, "report " + Q(dir.File("conf.d")) + " -o " + Q(dir.File("r.html")), 2,
                {"conf.d", "directory"});
}

TEST(HostileFiles, OversizedYamlIsRefusedWithTheCap) {
  test::TempDir dir;
  test::WriteText(dir.File("data.csv"), GoodCsv());
  {
    std::string big = kConfig;
    big += "# " + std::string(kMaxWholeFileBytes, 'x') + "\n";
    test::WriteText(dir.File("config.yaml"), big);
  }
  ExpectRefused(dir,
                "calibrate " + Q(dir.File("config.yaml")) + " " + Q(dir.File("data.csv")) + " -o " +
                    Q(dir.File("r.yaml")),
                2, {"config.yaml", "64 MiB"});
}

// Duplicate keys, a second document and aliases in every YAML reader.
TEST(HostileFiles, DuplicateKeysSecondDocumentsAndAliasesAreRefused) {
  test::TempDir dir;
  test::WriteText(dir.File("data.csv"), GoodCsv());
  const std::string data = Q(dir.File("data.csv"));
  struct Yaml {
    std::string name, text, args, where;
  };
  const std::string result = GoodResultYaml(3);
  const std::string scheme = SchemeToYaml(EightPositionScheme(), "");
  std::vector<Yaml> cases = {
      {"config_dup", "noise:\n  sigma: 1e-5\n  sigma: 1e-3\n", "calibrate F " + data,
       "F:3: duplicate key 'sigma' (first at line 2)"},
      {"config_dup_top", "noise:\n  sigma: 1e-5\nnoise:\n  sigma: 1e-3\n", "calibrate F " + data,
       "F:3: duplicate key 'noise'"},
      {"qa_dup", "noise:\n  sigma: 1e-5\nqa:\n  bias_x: {min: -1, max: 1, min: -2}\n",
       "calibrate F " + data, "F:4: duplicate key 'min'"},
      {"config_second_doc", "noise:\n  sigma: 1e-5\n---\nnoise:\n  sigma: 1e-3\n",
       "calibrate F " + data, "F:3: a second YAML document"},
      {"config_alias", "a: &x [1, 2]\nnoise:\n  sigma: 1e-5\nb: *x\n", "calibrate F " + data,
       "F:4: YAML aliases"},
      {"truth_dup", "bias_x: 1e-3\nbias_x: 2e-3\n",
       "simulate --seed 1 --sigma 1e-5 --samples 2 --truth F --scheme eight",
       "F:2: duplicate key 'bias_x'"},
      {"scheme_dup", "abical_scheme: 1\npositions: [[0, 0]]\npositions: [[1, 1]]\n",
       Sim() + " --scheme F", "F:3: duplicate key 'positions'"},
      {"scheme_second_doc", scheme + "---\n" + scheme, Sim() + " --scheme F",
       "a second YAML document"},
      {"result_dup", result + "model: full\n", "report F", "duplicate key 'model'"},
      {"result_second_doc", result + "---\n" + result, "report F", "a second YAML document"},
  };
  for (const Yaml& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string f = dir.File(c.name + ".yaml");
    test::WriteText(f, c.text);
    std::string args = c.args;
    args.replace(args.find(" F") + 1, 1, Q(f));
    if (args.rfind("report", 0) == 0) {
      args += " -o " + Q(dir.File("out.html"));
    } else {
      args += " -o " + Q(dir.File("out.yaml"));
    }
    std::string where = c.where;
    if (where.rfind("F:", 0) == 0) where.replace(0, 1, c.name + ".yaml");
    ExpectRefused(dir, args, 2, {where});
  }
}

// A "billion laughs" file: nested aliases that would expand to gigabytes.
TEST(HostileFiles, AliasBombIsRefusedAtOnce) {
  test::TempDir dir;
  std::string y = "abical_result: 1\na0: &a0 [x, x, x, x, x, x, x, x, x, x]\n";
  for (int i = 1; i < 12; ++i) {
    y += "a" + std::to_string(i) + ": &a" + std::to_string(i) + " [";
    for (int k = 0; k < 10; ++k) y += std::string(k ? ", " : "") + "*a" + std::to_string(i - 1);
    y += "]\n";
  }
  test::WriteText(dir.File("bomb.yaml"), y);
  ExpectRefused(dir, "report " + Q(dir.File("bomb.yaml")) + " -o " + Q(dir.File("r.html")), 2,
                {"bomb.yaml:3", "aliases"});
}

// CSV files that are not UTF-8 with LF/CRLF ends: the message says what the
// file looks like.
TEST(HostileFiles, CsvShapeIsNamedWhenTheHeaderDoesNotMatch) {
  test::TempDir dir;
  test::WriteText(dir.File("config.yaml"), kConfig);
  const std::string good = GoodCsv();
  auto replace_all = [](std::string s, char from, const std::string& to) {
    std::string o;
    for (char c : s) o += c == from ? to : std::string(1, c);
    return o;
  };
  std::string utf16 = "\xFF\xFE";
  for (char c : good.substr(0, 2000)) {
    utf16 += c;
    utf16 += '\0';
  }
  const std::vector<std::pair<std::string, std::pair<std::string, std::string>>> cases = {
      {"utf16", {utf16, "UTF-16"}},
      {"cr_only", {replace_all(good, '\n', "\r"), "CR alone"}},
  };
  for (const auto& [name, c] : cases) {
    SCOPED_TRACE(name);
    const std::string f = dir.File(name + ".csv");
    test::WriteText(f, c.first);
    ExpectRefused(dir,
                  "calibrate " + Q(dir.File("config.yaml")) + " " + Q(f) + " --model linear -o " +
                      Q(dir.File("r.yaml")),
                  2, {name + ".csv:1", c.second});
    std::remove(f.c_str());
  }
  // A ';' file is read (the separator is sniffed), but a decimal comma in it
  // is refused, never guessed (docs/formats.md).
  const std::string f = dir.File("decimal_comma.csv");
  test::WriteText(f, replace_all(replace_all(good, ',', ";"), '.', ","));
  ExpectRefused(dir,
                "calibrate " + Q(dir.File("config.yaml")) + " " + Q(f) + " --model linear -o " +
                    Q(dir.File("r.yaml")),
                2, {"decimal_comma.csv:2:", "(a decimal comma? write 1.5, not 1,5)"});
}

}  // namespace
}  // namespace abical
