// Hostile input against the registry (issue 26): outputs over the database,
// passwords in URLs, stored strings on the terminal, tampered rows, foreign
// and mistyped databases, errors that must not stall, one serial rule for both
// backends. Each test is built from the reproducer of its class.
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "abical/registry.h"
#include "registry_fixture.h"
#include "test_support.h"
#include "util/io_util.h"
#include "util/sha256.h"

namespace abical {
namespace {

std::map<ParamId, double> Sigmas() {
  std::map<ParamId, double> s;
  for (ParamId id : TriadLinearParams()) s[id] = IsAngle(id) ? 1.0 * kArcsecToRad : 5e-6;
  return s;
}

std::string Q(const std::string& s) { return "'" + s + "'"; }

// `n` results of `serial`, one a month from 2024-01; their paths.
std::vector<std::string> WriteResults(const test::TempDir& d, const std::string& serial, int n) {
  std::vector<std::string> paths;
  for (int m = 0; m < n; ++m) {
    Calibration c = test::QuartzFlexTruth();
    c.bias[0] += 1e-5 * m;
    char when[32];
    std::snprintf(when, sizeof(when), "2024-%02d-15T12:00:00Z", 1 + m);
    const std::string p = d.File(serial + "_" + std::to_string(m) + ".yaml");
    test::WriteText(p, test::SyntheticResult(serial, when, c, Sigmas()));
    paths.push_back(p);
  }
  return paths;
}

// A registry of the first n-1 results (the last one is kept as NEW).
std::vector<std::string> MakeRegistry(const test::TempDir& d, const std::string& db, int n = 4) {
  auto files = WriteResults(d, "SN-H", n);
  std::string add = "registry add";
  for (int k = 0; k + 1 < n; ++k) add += " " + Q(files[k]);
  const test::CliRun r = test::RunCli(add + " --registry " + Q(db));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return files;
}

std::string FileHash(const std::string& path) { return Sha256Hex(test::ReadText(path)); }

std::string SqlExec(const std::string& db, const std::string& sql) {
  auto b = registry::OpenSqlite(db, true);
  if (!b.ok()) return b.status().message();
  Status s = (*b)->Exec(sql);
  return s.ok() ? "" : s.message();
}

// Class 1: no output of any command may be the registry (or its -wal), named
// by --registry, by the config's registry.path, by the default file in the
// working folder, or through a link; refused with exit 2, the database unchanged.
TEST(RegistryHostile, OutputsOverTheRegistryAreRefused) {
  test::TempDir d;
  const std::string db = d.File("reg.sqlite");
  const auto files = MakeRegistry(d, db);
  const std::string before = FileHash(db);
  const std::string cfg = d.File("cfg.yaml");
  test::WriteText(cfg, "registry:\n  path: " + db + "\n");
  const std::string link = d.File("link.sqlite");
  ASSERT_EQ(symlink(db.c_str(), link.c_str()), 0);
  const std::string reg = " --registry " + Q(db);
  const std::string nw = Q(files[3]);
  const std::vector<std::string> attacks = {
      "registry export SN-H -o " + Q(db) + reg,
      "registry export SN-H -o " + Q(db + "-wal") + reg,
      "registry export SN-H -o " + Q(db) + " --registry " + Q(link),
      "registry export SN-H -o " + Q(db) + " --registry " + Q("sqlite://" + db),
      "registry trend SN-H --report " + Q(db) + reg,
      "registry trend SN-H --report " + Q(db) + " --config " + Q(cfg),
      "report " + nw + " -o " + Q(db) + " --against-registry" + reg,
      "report " + nw + " -o " + Q(d.File("r.html")) + " --pdf " + Q(db) + " --against-registry" +
          reg,
      "report " + nw + " -o " + Q(db) + " --against-registry --config " + Q(cfg),
      "compare " + nw + " --against-registry -o " + Q(db) + reg,
      "compare " + nw + " --against-registry -o " + Q(db) + " --config " + Q(cfg),
  };
  for (const std::string& a : attacks) {
    const test::CliRun r = test::RunCli(a);
    EXPECT_EQ(r.exit_code, 2) << a << "\n" << r.out << r.err;
    EXPECT_NE(r.err.find("input"), std::string::npos) << a << "\n" << r.err;
    EXPECT_EQ(FileHash(db), before) << a;
  }
  // The default registry, abical-registry.sqlite in the working folder.
  char cwd[4096];
  ASSERT_NE(getcwd(cwd, sizeof(cwd)), nullptr);
  ASSERT_EQ(chdir(d.path().c_str()), 0);
  ASSERT_EQ(rename(db.c_str(), kDefaultRegistryPath), 0);
  const std::string def_before = FileHash(kDefaultRegistryPath);
  for (const std::string& a :
       {std::string("registry export SN-H -o ") + kDefaultRegistryPath,
        std::string("registry trend SN-H --report ./") + kDefaultRegistryPath,
        "report " + nw + " -o " + kDefaultRegistryPath + " --against-registry",
        "compare " + nw + " --against-registry -o " + d.path() + "/" + kDefaultRegistryPath}) {
    const test::CliRun r = test::RunCli(a);
    EXPECT_EQ(r.exit_code, 2) << a << "\n" << r.out << r.err;
    EXPECT_EQ(FileHash(kDefaultRegistryPath), def_before) << a;
  }
  const test::CliRun ok = test::RunCli("registry list");
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_NE(ok.out.find("3 calibration(s)"), std::string::npos) << ok.out;
  ASSERT_EQ(chdir(cwd), 0);
}

// Class 5: a PostgreSQL password never reaches a message, a listing or a page,
// in the user-info form or as ?password= (also with a percent-encoded key).
TEST(RegistryHostile, PasswordsAreRedacted) {
  EXPECT_EQ(RedactUrl("postgresql://u:s3cret@db.lab/abical"), "postgresql://u:***@db.lab/abical");
  EXPECT_EQ(RedactUrl("postgresql://u@db/x?sslmode=require&password=s3cret&user=u"),
            "postgresql://u@db/x?sslmode=require&password=***&user=u");
  EXPECT_EQ(RedactUrl("postgres:///x?%70assword=s3cret"), "postgres:///x?%70assword=***");
  EXPECT_EQ(RedactUrl("postgresql://u:p@ss@h/x?sslpassword=k3y"),
            "postgresql://u:***@h/x?sslpassword=***");
  EXPECT_EQ(RedactUrl("/tmp/reg.sqlite"), "/tmp/reg.sqlite");
  EXPECT_EQ(ScrubPassword("bad token \"s3%63ret\" and s3cret", "postgresql://u:s3%63ret@h/x"),
            "bad token \"***\" and ***");
  // A server that is not there: the refusal names the URL without its password.
  for (const std::string& url :
       {std::string("postgresql://u:s3cret@/nodb?host=/nonexistent"),
        std::string("postgresql:///nodb?host=/nonexistent&password=s3cret"),
        std::string("postgresql:///nodb?host=/nonexistent&password=s3cr%zzet"),
        std::string("mysql://u:s3cret@h/x")}) {
    for (const char* sub : {"list", "add x.yaml", "init"}) {
      const test::CliRun r = test::RunCli(std::string("registry ") + sub + " --registry " + Q(url));
      EXPECT_EQ(r.exit_code, 2) << url << " " << r.err;
      EXPECT_EQ(r.err.find("s3cr"), std::string::npos) << url << " " << r.err;
      EXPECT_EQ(r.out.find("s3cr"), std::string::npos) << url << " " << r.out;
    }
  }
}

// Class 5 on a live server (trust authentication takes any password): the
// list footer, compare's and report's "previous calibration", and the page.
TEST(RegistryHostile, PasswordsAreRedactedOnALiveServer) {
  std::string why;
  if (test::PgSocketDir(&why).empty()) GTEST_SKIP() << why;
  const std::string base = test::FreshPgDatabase("abical_redact", &why);
  ASSERT_FALSE(base.empty()) << why;
  const std::string url = base + "&password=s3cret";
  test::TempDir d;
  const auto files = WriteResults(d, "SN-P", 2);
  test::CliRun r = test::RunCli("registry add " + Q(files[0]) + " --registry " + Q(url));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::RunCli("registry list --registry " + Q(url));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("password=***"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("s3cret"), std::string::npos) << r.out;
  const std::string page = d.File("r.html");
  r = test::RunCli("report " + Q(files[1]) + " -o " + Q(page) + " --against-registry --registry " +
                   Q(url));
  EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 1) << r.err;
  EXPECT_EQ(r.out.find("s3cret"), std::string::npos) << r.out;
  EXPECT_EQ(test::ReadText(page).find("s3cret"), std::string::npos);
  EXPECT_NE(test::ReadText(page).find("password=***"), std::string::npos);
  r = test::RunCli("compare " + Q(files[1]) + " --against-registry --registry " + Q(url));
  EXPECT_EQ(r.out.find("s3cret"), std::string::npos) << r.out;
  r = test::RunCli("registry show NOPE --registry " + Q(url));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err.find("s3cret"), std::string::npos) << r.err;
  // Class 13 on PostgreSQL: a reader's session cannot write.
  auto ro = registry::OpenPostgres(url, false);
  ASSERT_TRUE(ro.ok()) << ro.status().message();
  EXPECT_FALSE((*ro)->Exec("DELETE FROM calibrations").ok());
  EXPECT_EQ(Registry::Open(url, RegistryAccess::kRead)->List()->size(), 1u);
}

// Class 11: stored strings reach the terminal escaped: a newline cannot forge
// a row of `registry list`, an ESC sequence is shown as \x1b.
TEST(RegistryHostile, StoredStringsArePrintedEscaped) {
  test::TempDir d;
  const std::string db = d.File("reg.sqlite");
  MakeRegistry(d, db, 3);
  ASSERT_EQ(SqlExec(db,
                    "UPDATE calibrations SET source = 'a.yaml' || char(10) || "
                    "'99' || char(9) || 'FORGED' || char(27) || '[2J' WHERE id = 1"),
            "");
  ASSERT_EQ(SqlExec(db,
                    "UPDATE calibrations SET input_hashes = 'data' || char(27) || ']0;x' || "
                    "char(7) WHERE id = 2"),
            "");
  test::CliRun r = test::RunCli("registry list --registry " + Q(db));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.find('\x1b'), std::string::npos);
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 4) << r.out;  // header, 2 rows, footer
  EXPECT_NE(r.out.find("a.yaml\\x0a99\\x09FORGED\\x1b[2J"), std::string::npos) << r.out;
  r = test::RunCli("registry show SN-H --registry " + Q(db));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.find('\x1b'), std::string::npos);
  EXPECT_EQ(r.out.find('\x07'), std::string::npos);
  EXPECT_NE(r.out.find("data\\x1b]0;x\\x07"), std::string::npos) << r.out;
  EXPECT_EQ(EscapeText("SN-\xc3\xa9"), "SN-\xc3\xa9");           // valid UTF-8 stays
  EXPECT_EQ(EscapeText("a\xe9z\xc2\x9b"), "a\\xe9z\\xc2\\x9b");  // a lone byte, C1 CSI
  EXPECT_EQ(EscapeText(EscapeText("x\ny")), EscapeText("x\ny"));
}

// Class 12: a row whose parameters or text were changed in the database is
// named and left out (exit 1), never half used; show never prints a negative sigma.
TEST(RegistryHostile, TamperedRowsAreNamedAndSkipped) {
  test::TempDir d;
  const std::string db = d.File("reg.sqlite");
  const auto files = MakeRegistry(d, db, 5);  // calibrations 1..4, files[4] is NEW
  ASSERT_EQ(SqlExec(db,
                    "UPDATE parameters SET sigma = -0.800832 WHERE calibration_id = 1 AND "
                    "name = 'bias_x'"),
            "");
  ASSERT_EQ(SqlExec(db,
                    "UPDATE parameters SET sigma = 0 WHERE calibration_id = 2 AND "
                    "name = 'bias_y'"),
            "");
  ASSERT_EQ(SqlExec(db,
                    "UPDATE parameters SET sigma = 1e308 WHERE calibration_id = 3 AND "
                    "name = 'bias_z'"),
            "");
  ASSERT_EQ(SqlExec(db,
                    "UPDATE calibrations SET result_yaml = replace(result_yaml, 'linear', "
                    "'linear ') WHERE id = 4"),
            "");
  test::CliRun r = test::RunCli("registry show SN-H --registry " + Q(db));
  EXPECT_EQ(r.exit_code, 2) << r.out << r.err;  // no usable row
  for (int id = 1; id <= 4; ++id)
    EXPECT_NE(r.err.find("calibration " + std::to_string(id) + ": "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("does not match its content_sha256"), std::string::npos) << r.err;
  EXPECT_EQ(r.out.find("-800832"), std::string::npos) << r.out;
  // Mend calibrations 3 and 4 by adding them anew: those two are used, 1 and 2 skipped.
  ASSERT_EQ(SqlExec(db, "DELETE FROM calibrations WHERE id IN (3, 4)"), "");
  r = test::RunCli("registry add " + Q(files[2]) + " " + Q(files[3]) + " --registry " + Q(db));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::RunCli("registry show SN-H --registry " + Q(db));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("calibration 1: bias_x = "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("calibration 2: bias_y = "), std::string::npos) << r.err;
  EXPECT_EQ(r.out.find("calibration 1:"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("calibration 5:"), std::string::npos) << r.out;
  r = test::RunCli("registry trend SN-H --registry " + Q(db));
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_NE(r.out.find("2 calibrations"), std::string::npos) << r.out;
  r = test::RunCli("registry export SN-H -o " + Q(d.File("h.csv")) + " --registry " + Q(db));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  const std::string csv = test::ReadText(d.File("h.csv"));
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 3) << csv;  // header and 2 rows
  // --against-registry: the latest row is used; tampering with it skips to the one before.
  ASSERT_EQ(SqlExec(db,
                    "UPDATE parameters SET value = value + 1 WHERE calibration_id = 6 AND "
                    "name = 'scale_x'"),
            "");
  r = test::RunCli("compare " + Q(files[4]) + " --against-registry --registry " + Q(db));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("calibration 6: its parameters table gives scale_x"), std::string::npos)
      << r.err;
  EXPECT_NE(r.out.find("calibration 5 ("), std::string::npos) << r.out;
  // The library without a place for skipped rows: the first bad row is the error.
  auto reg = Registry::Open(db, RegistryAccess::kRead);
  ASSERT_TRUE(reg.ok()) << reg.status().message();
  EXPECT_FALSE(reg->History("SN-H").ok());
  std::vector<std::string> skipped;
  auto h = reg->History("SN-H", &skipped);
  ASSERT_TRUE(h.ok());
  EXPECT_EQ(h->size(), 1u);
  EXPECT_EQ(skipped.size(), 3u);
  // A sigma whose weight 1/sigma^2 overflows is refused when added.
  auto w = Registry::Open(db, RegistryAccess::kWrite);
  ASSERT_TRUE(w.ok());
  std::map<ParamId, double> tiny = Sigmas();
  tiny[ParamId::kBiasX] = 1e-160;
  auto added = w->Add(
      test::SyntheticResult("SN-T", "2025-01-01T00:00:00Z", test::QuartzFlexTruth(), tiny), {});
  EXPECT_FALSE(added.ok());
}

// Class 13: only add and init create; read commands open read-only, refuse a
// missing file, a foreign database and an unknown version (read as 64 bits).
TEST(RegistryHostile, OnlyWritersCreateAndReadersAreReadOnly) {
  test::TempDir d;
  const std::string typo = d.File("reg.sqlit");
  for (const std::string& sub : {std::string("list"), std::string("show SN"),
                                 std::string("trend SN"), "export SN -o " + Q(d.File("x.csv"))}) {
    const test::CliRun r = test::RunCli("registry " + sub + " --registry " + Q(typo));
    EXPECT_EQ(r.exit_code, 2) << sub;
    EXPECT_NE(r.err.find("no registry there"), std::string::npos) << r.err;
    struct stat st;
    EXPECT_NE(stat(typo.c_str(), &st), 0) << sub << " created " << typo;
  }
  // A foreign SQLite database: neither read nor changed (no tables added, no WAL).
  const std::string foreign = d.File("other.sqlite");
  ASSERT_EQ(SqlExec(foreign, "CREATE TABLE customers (name TEXT)"), "");
  const std::string fhash = FileHash(foreign);
  for (const char* sub : {"list", "add x.yaml", "init"}) {
    const test::CliRun r =
        test::RunCli(std::string("registry ") + sub + " --registry " + Q(foreign));
    EXPECT_EQ(r.exit_code, 2) << sub;
    EXPECT_NE(r.err.find("not an abical registry"), std::string::npos) << r.err;
  }
  EXPECT_EQ(FileHash(foreign), fhash);
  {
    auto b = registry::OpenSqlite(foreign, false);
    ASSERT_TRUE(b.ok());
    auto mode = (*b)->Query("PRAGMA journal_mode", {});
    ASSERT_TRUE(mode.ok());
    EXPECT_EQ((*mode)[0].Text(0), "delete");
  }
  // schema_version 4294967297 (2^32 + 1) is not narrowed to 1.
  const std::string db = d.File("reg.sqlite");
  test::CliRun r = test::RunCli("registry init --registry " + Q(db));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::RunCli("registry list --registry " + Q(db));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("0 calibration(s)"), std::string::npos);
  ASSERT_EQ(SqlExec(db, "UPDATE schema_version SET version = 4294967297"), "");
  for (const char* sub : {"list", "add x.yaml"}) {
    r = test::RunCli(std::string("registry ") + sub + " --registry " + Q(db));
    EXPECT_EQ(r.exit_code, 2) << sub;
    EXPECT_NE(r.err.find("version 4294967297"), std::string::npos) << r.err;
  }
  ASSERT_EQ(SqlExec(db, "UPDATE schema_version SET version = 'one'"), "");
  r = test::RunCli("registry list --registry " + Q(db));
  EXPECT_EQ(r.exit_code, 2);
  // A reader cannot write, even through the library's own statements.
  ASSERT_EQ(SqlExec(db, "UPDATE schema_version SET version = 1"), "");
  auto ro = registry::OpenSqlite(db, false);
  ASSERT_TRUE(ro.ok());
  EXPECT_FALSE((*ro)->Exec("DELETE FROM calibrations").ok());
}

// Class 14: an error that is not "busy" fails at once (no 30 s of retries);
// a registry in a folder where nothing can be written is listed.
TEST(RegistryHostile, ErrorsDoNotStallAndReadOnlyFoldersAreListed) {
  test::TempDir d;
  const std::string junk = d.File("junk.sqlite");
  test::WriteText(junk, std::string(8192, 'x'));
  for (const char* sub : {"add x.yaml", "list", "init"}) {
    const auto t0 = std::chrono::steady_clock::now();
    const test::CliRun r = test::RunCli(std::string("registry ") + sub + " --registry " + Q(junk));
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_EQ(r.exit_code, 2) << sub;
    EXPECT_LT(s, 5.0) << sub << ": " << r.err;
  }
  // A directory and a FIFO named as the registry: refused at once, never opened.
  const std::string fifo = d.File("fifo.sqlite");
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  for (const std::string& p : {d.path(), fifo}) {
    for (const char* sub : {"list", "add x.yaml"}) {
      const test::CliRun r = test::RunCli(std::string("registry ") + sub + " --registry " + Q(p));
      EXPECT_EQ(r.exit_code, 2) << sub << " " << p;
      EXPECT_NE(r.err.find("not a registry file"), std::string::npos) << r.err;
    }
  }
  // Read-only media: a WAL registry whose folder cannot be written (no -shm
  // can be made there). As root, a read-only bind mount in a private mount
  // namespace; otherwise a folder without write permission.
  const std::string dir = d.File("media");
  ASSERT_EQ(mkdir(dir.c_str(), 0700), 0);
  const std::string db = dir + "/reg.sqlite";
  MakeRegistry(d, db, 3);
  std::remove((db + "-shm").c_str());
  std::remove((db + "-wal").c_str());
  const std::string out = d.File("ro.out");
  const std::string list = std::string("'") + ABICAL_CLI + "' registry list --registry " + Q(db) +
                           " >" + Q(out) + " 2>&1";
  int status = 0;
  if (geteuid() == 0) {
    if (std::system("unshare -m true 2>/dev/null") != 0)
      GTEST_SKIP() << "no read-only medium to try: unshare -m is not allowed here";
    const std::string cmd = "unshare -m sh -c \"mount --bind " + Q(dir) + " " + Q(dir) +
                            " && mount -o remount,bind,ro " + Q(dir) + " && touch " + Q(dir) +
                            "/probe 2>/dev/null; test ! -e " + Q(dir) + "/probe && " + list + "\"";
    status = std::system(cmd.c_str());
  } else {
    ASSERT_EQ(chmod(dir.c_str(), 0500), 0);
    status = std::system(list.c_str());
    chmod(dir.c_str(), 0700);
  }
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << test::ReadText(out);
  EXPECT_NE(test::ReadText(out).find("2 calibration(s)"), std::string::npos) << test::ReadText(out);
}

// Class 17: one serial rule for both backends: bytes that are not UTF-8 (which
// PostgreSQL refuses) and control characters are refused by the same check.
TEST(RegistryHostile, SerialsFollowOneRuleOnBothBackends) {
  test::TempDir d;
  std::vector<std::string> urls = {d.File("reg.sqlite")};
  std::string why;
  if (!test::PgSocketDir(&why).empty()) {
    const std::string pg = test::FreshPgDatabase("abical_serials", &why);
    ASSERT_FALSE(pg.empty()) << why;
    urls.push_back(pg);
  }
  std::vector<std::string> messages;
  for (const std::string& url : urls) {
    auto reg = Registry::Open(url, RegistryAccess::kWrite);
    ASSERT_TRUE(reg.ok()) << reg.status().message();
    for (const std::string& serial : {std::string("SN-\xe9"), std::string("SN\x1b[2J"),
                                      std::string("SN\xc2\x9b"), std::string("SN-\xed\xa0\x80")}) {
      RegistryAddOptions o;
      o.serial = serial;
      o.source = "r.yaml";
      auto rec = reg->Add(
          test::SyntheticResult("SN-OK", "2025-01-01T00:00:00Z", test::QuartzFlexTruth(), Sigmas()),
          o);
      ASSERT_FALSE(rec.ok()) << url;
      EXPECT_EQ(rec.status().code(), StatusCode::kInvalidInput) << rec.status().message();
      messages.push_back(rec.status().message());
      EXPECT_FALSE(reg->History(serial).ok());
      EXPECT_FALSE(reg->List(serial).ok());
    }
    RegistryAddOptions o;
    o.serial = "SN-\xc3\xa9";  // valid UTF-8 is a serial on both
    EXPECT_TRUE(reg->Add(test::SyntheticResult("SN-OK", "2025-01-01T00:00:00Z",
                                               test::QuartzFlexTruth(), Sigmas()),
                         o)
                    .ok());
  }
  if (messages.size() == 8) {
    for (int k = 0; k < 4; ++k) EXPECT_EQ(messages[k], messages[k + 4]);
  }
}

}  // namespace
}  // namespace abical
