// abical registry (src/cli/registry.cc) end to end: add, list, show, trend,
// export, the duplicate refused, compare --against-registry, and eight
// concurrent `registry add` processes losing no row, on a SQLite file and on
// the PostgreSQL test server (the pg_cluster ctest fixture).
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "abical/registry.h"
#include "registry_fixture.h"
#include "test_support.h"

namespace abical {
namespace {

std::map<ParamId, double> Sigmas() {
  std::map<ParamId, double> s;
  for (ParamId id : TriadLinearParams()) s[id] = IsAngle(id) ? 1.0 * kArcsecToRad : 5e-6;
  return s;
}

// Result files of `serial`, one a month from 2024-01, bias_x a little higher each time.
std::vector<std::string> WriteResults(const test::TempDir& d, const std::string& serial, int n,
                                      int first_month = 0) {
  std::vector<std::string> paths;
  for (int k = 0; k < n; ++k) {
    Calibration c = test::QuartzFlexTruth();
    const int m = first_month + k;
    c.bias[0] += 1e-5 * m;
    char when[32];
    std::snprintf(when, sizeof(when), "%04d-%02d-15T12:00:00Z", 2024 + m / 12, 1 + m % 12);
    const std::string p = d.File(serial + "_" + std::to_string(m) + ".yaml");
    test::WriteText(p, test::SyntheticResult(serial, when, c, Sigmas()));
    paths.push_back(p);
  }
  return paths;
}

std::string Q(const std::string& s) { return "'" + s + "'"; }

TEST(RegistryCliTest, AddListShowTrendExportOnSqlite) {
  test::TempDir d;
  const std::string db = Q(d.File("reg.sqlite"));
  const auto files = WriteResults(d, "SN-1", 4);
  const std::string cfg = Q(test::SourceDir() + "/configs/eight_position.yaml");
  test::CliRun r = test::RunCli("registry add " + Q(files[0]) + " " + Q(files[1]) + " " +
                                Q(files[2]) + " --registry " + db + " --config " + cfg);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("as calibration 3 of serial SN-1"), std::string::npos) << r.out;
  // The same file again: refused by its content hash, exit 2, nothing added.
  r = test::RunCli("registry add " + Q(files[1]) + " --registry " + db);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("already in the registry as calibration 2 of serial 'SN-1'"),
            std::string::npos)
      << r.err;
  r = test::RunCli("registry list --registry " + db);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("3 calibration(s)"), std::string::npos) << r.out;
  r = test::RunCli("registry show SN-1 --registry " + db);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("calibration 3: serial SN-1, 2024-03-15T12:00:00Z"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("bias_x"), std::string::npos);
  EXPECT_EQ(test::RunCli("registry show NOPE --registry " + db).exit_code, 2);

  // compare NEW --against-registry: the latest earlier calibration of NEW's serial.
  r = test::RunCli("compare " + Q(files[3]) + " --against-registry --registry " + db);
  EXPECT_NE(r.out.find("previous calibration: sqlite://" + d.File("reg.sqlite") +
                       " calibration 3 (2024-03-15T12:00:00Z)"),
            std::string::npos)
      << r.out << r.err;
  EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 1) << r.err;
  // report --against-registry: the same previous calibration, in a section of the page.
  const std::string rep = d.File("report.html");
  r = test::RunCli("report " + Q(files[3]) + " -o " + Q(rep) + " --against-registry --registry " +
                   db);
  EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 1) << r.err;
  EXPECT_NE(r.out.find("previous calibration: sqlite://"), std::string::npos) << r.out;
  EXPECT_NE(test::ReadText(rep).find("Change since the previous calibration"), std::string::npos);
  // The oldest calibration has no previous one: refused, exit 2.
  r = test::RunCli("compare " + Q(files[0]) + " --against-registry --registry " + db);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no calibration of serial 'SN-1' before"), std::string::npos) << r.err;

  const std::string html = d.File("trend.html"), csv = d.File("history.csv");
  r = test::RunCli("registry trend SN-1 --registry " + db + " --config " + cfg + " --report " +
                   Q(html));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("bias_x"), std::string::npos);
  EXPECT_NE(r.out.find("ug/year"), std::string::npos);
  EXPECT_NE(r.out.find("advice:"), std::string::npos);
  const std::string page = test::ReadText(html);
  EXPECT_NE(page.find("<svg"), std::string::npos);
  EXPECT_NE(page.find("<polygon"), std::string::npos);  // the trend's band
  EXPECT_GE(std::count(page.begin(), page.end(), '\n'), 40);
  r = test::RunCli("registry export SN-1 -o " + Q(csv) + " --registry " + db);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string text = test::ReadText(csv);
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 4);
  EXPECT_EQ(text.rfind("id,serial,run_utc,model,qa_verdict,content_sha256,bias_x,", 0), 0u);

  EXPECT_EQ(test::RunCli("registry frobnicate --registry " + db).exit_code, 2);
  EXPECT_EQ(test::RunCli("registry add --registry " + db).exit_code, 2);
  EXPECT_EQ(test::RunCli("registry list --registry mysql://x").exit_code, 2);
  EXPECT_EQ(test::RunCli("registry --help").exit_code, 0);
}

// Eight `registry add` processes at once, five results each: all 40 rows
// are there afterwards, each once.
void EightConcurrentWriters(const std::string& url) {
  test::TempDir d;
  std::vector<std::vector<std::string>> files;
  for (int w = 0; w < 8; ++w) files.push_back(WriteResults(d, "SN-W" + std::to_string(w), 5));
  std::vector<pid_t> pids;
  for (int w = 0; w < 8; ++w) {
    std::string cmd = Q(ABICAL_CLI) + " registry add";
    for (const auto& f : files[w]) cmd += " " + Q(f);
    cmd += " --registry " + Q(url) + " >" + Q(d.File("out" + std::to_string(w))) + " 2>&1";
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
    pids.push_back(pid);
  }
  for (int w = 0; w < 8; ++w) {
    int status = 0;
    waitpid(pids[w], &status, 0);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
        << "writer " << w << ": " << test::ReadText(d.File("out" + std::to_string(w)));
  }
  auto reg = Registry::Open(url, RegistryAccess::kWrite);
  ASSERT_TRUE(reg.ok()) << reg.status().message();
  auto all = reg->List();
  ASSERT_TRUE(all.ok());
  EXPECT_EQ(all->size(), 40u);
  for (int w = 0; w < 8; ++w) {
    auto h = reg->History("SN-W" + std::to_string(w));
    ASSERT_TRUE(h.ok());
    EXPECT_EQ(h->size(), 5u);
    for (const auto& r : *h) EXPECT_EQ(r.parameters.size(), 12u);
  }
}

TEST(RegistryCliTest, EightConcurrentAddsLoseNoRowOnSqlite) {
  test::TempDir d;
  EightConcurrentWriters(d.File("reg.sqlite"));
}

TEST(RegistryCliTest, EightConcurrentAddsLoseNoRowOnPostgres) {
  std::string why;
  if (test::PgSocketDir(&why).empty()) GTEST_SKIP() << why;
  const std::string url = test::FreshPgDatabase("abical_concurrent", &why);
  ASSERT_FALSE(url.empty()) << "the PostgreSQL test server is running but: " << why;
  EightConcurrentWriters(url);
  // The same result from two stations: the second is refused.
  test::TempDir d;
  const auto f = WriteResults(d, "SN-W0", 1);
  test::CliRun r = test::RunCli("registry add " + Q(f[0]) + " --registry " + Q(url));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("already in the registry"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace abical
