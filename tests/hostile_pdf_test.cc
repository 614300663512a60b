// Hostile input to report --pdf (issue 26, classes 2 and 3): Chromium prints
// a copy of the page in a private folder (mkdtemp) under a fixed name, with
// script and every load forbidden; abical moves the PDF into place with the
// rules of every output; the wait is bounded and the folder is removed on
// every path. A fake `chromium` first on PATH checks the plumbing everywhere;
// the real one (where installed) checks that script and other files stay out.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "abical/calibrate.h"
#include "abical/report.h"
#include "abical/result.h"
#include "abical/simulate.h"
#include "test_support.h"

namespace abical {
namespace {

// Sets an environment variable for the lifetime of the object.
class EnvGuard {
 public:
  EnvGuard(const char* name, const std::string& value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old, had_ = true;
    setenv(name, value.c_str(), 1);
  }
  ~EnvGuard() { had_ ? (void)setenv(name_, old_.c_str(), 1) : (void)unsetenv(name_); }

 private:
  const char* name_;
  std::string old_;
  bool had_ = false;
};

bool HaveCommand(const std::string& name) {
  return std::system(("command -v " + name + " >/dev/null 2>&1").c_str()) == 0;
}

// The text of a PDF (pdftotext), or "" without poppler-utils.
std::string PdfText(const std::string& pdf) {
  if (!HaveCommand("pdftotext")) return "";
  test::TempDir t;
  const std::string cmd = "pdftotext '" + pdf + "' '" + t.File("out.txt") + "' 2>/dev/null";
  if (std::system(cmd.c_str()) != 0) return "";
  return test::ReadText(t.File("out.txt"));
}

bool IsLink(const std::string& p) {
  struct stat st;
  return lstat(p.c_str(), &st) == 0 && S_ISLNK(st.st_mode);
}

// A result to report on, a private TMPDIR, and a bin/ for a fake chromium.
class HostilePdf : public ::testing::Test {
 protected:
  void SetUp() override {
    bin_ = dir_.File("bin");
    tmp_ = dir_.File("tmp");
    ASSERT_EQ(mkdir(bin_.c_str(), 0755), 0);
    ASSERT_EQ(mkdir(tmp_.c_str(), 0700), 0);
    SimulationOptions so;
    so.samples_per_position = 20;
    so.sigma = 1e-5;
    so.seed = 7;
    Config c;
    c.noise.sigma = 1e-5;
    auto r = FitWithConfig(SimulateDataset(test::QuartzFlexTruth(), EightPositionScheme(), so), c);
    ASSERT_TRUE(r.ok()) << r.status().message();
    r->provenance.present = true;
    r->provenance.unit.serial = "SN-PDF-4711";
    result_ = dir_.File("result.yaml");
    test::WriteText(result_, ResultToYaml(*r));
  }

  // A fake chromium: records its argv, the page it was given, its folder's
  // mode and the profile's preferences under rec/, then runs `body` (sh).
  void FakeChromium(const std::string& body) {
    const std::string rec = dir_.File("rec");
    mkdir(rec.c_str(), 0755);
    const std::string script =
        "#!/bin/sh\n"
        "for a in \"$@\"; do printf '%s\\n' \"$a\" >> '" +
        rec +
        "/argv'; done\n"
        "for a in \"$@\"; do case \"$a\" in --print-to-pdf=*) out=\"${a#--print-to-pdf=}\";; "
        "--user-data-dir=*) prof=\"${a#--user-data-dir=}\";; file://*) page=\"${a#file://}\";; "
        "esac; done\n"
        "cp \"$page\" '" +
        rec +
        "/page.html'\n"
        "stat -c %a \"$(dirname \"$page\")\" > '" +
        rec +
        "/mode'\n"
        "cp \"$prof/Default/Preferences\" '" +
        rec + "/prefs'\n" + body + "\n";
    test::WriteText(bin_ + "/chromium", script);
    chmod((bin_ + "/chromium").c_str(), 0755);
  }
  std::string Rec(const std::string& f) const { return test::ReadText(dir_.File("rec/" + f)); }

  test::CliRun Report(const std::string& html, const std::string& pdf,
                      const std::string& extra = "") {
    EnvGuard path("PATH", bin_ + ":" + std::getenv("PATH"));
    EnvGuard tmpdir("TMPDIR", tmp_);
    return test::RunCli("report '" + result_ + "' -o '" + html + "' --pdf '" + pdf + "' " + extra);
  }

  void ExpectTmpEmpty() const { EXPECT_TRUE(test::ListDir(tmp_).empty()) << "left in TMPDIR"; }

  test::TempDir dir_;
  std::string bin_, tmp_, result_;
};

constexpr char kWritePdf[] = "printf '%%PDF-1.4\\nfake\\n%%%%EOF\\n' > \"$out\"";

TEST_F(HostilePdf, PrintsAPrivateCopyAndMovesThePdfIntoPlace) {
  FakeChromium(kWritePdf);
  const std::string pdf = dir_.File("cert.pdf");
  auto run = Report(dir_.File("r.html"), pdf);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(test::ReadText(pdf), "%PDF-1.4\nfake\n%%EOF\n");
  EXPECT_FALSE(IsLink(pdf));
  ExpectTmpEmpty();
  const std::string argv = Rec("argv");
  // The page is a copy in a private folder under TMPDIR, at a fixed name.
  EXPECT_NE(argv.find("\nfile://" + tmp_ + "/abical-pdf-"), std::string::npos) << argv;
  EXPECT_NE(argv.find("/page.html\n"), std::string::npos) << argv;
  EXPECT_NE(argv.find("--print-to-pdf=" + tmp_ + "/abical-pdf-"), std::string::npos) << argv;
  EXPECT_NE(argv.find("--user-data-dir=" + tmp_ + "/abical-pdf-"), std::string::npos) << argv;
  EXPECT_EQ(Rec("mode"), "700\n");
  EXPECT_EQ(argv.find("allow-file-access"), std::string::npos) << argv;
  EXPECT_EQ(argv.find("--no-sandbox") != std::string::npos, geteuid() == 0) << argv;
  if (geteuid() == 0) {
    EXPECT_NE(run.err.find("without its sandbox"), std::string::npos) << run.err;
  }
  // Script off in the profile, and the copy forbids script and every load.
  EXPECT_NE(Rec("prefs").find("\"javascript\":2"), std::string::npos);
  const std::string page = Rec("page.html");
  EXPECT_NE(page.find("Content-Security-Policy"), std::string::npos);
  EXPECT_NE(page.find("script-src 'none'"), std::string::npos);
  EXPECT_NE(page.find("SN-PDF-4711"), std::string::npos);
}

// A TMPDIR others may write in (not sticky): another user could rename the
// private folder and put a link in its place, so /tmp is used instead.
TEST_F(HostilePdf, ATmpdirOthersCanWriteInIsNotUsed) {
  FakeChromium(kWritePdf);
  ASSERT_EQ(chmod(tmp_.c_str(), 0777), 0);
  auto run = Report(dir_.File("r.html"), dir_.File("cert.pdf"));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(Rec("argv").find("--user-data-dir=/tmp/abical-pdf-"), std::string::npos) << Rec("argv");
  ExpectTmpEmpty();
  run = test::RunCli("report '" + result_ + "' -o '" + dir_.File("e.html") + "' --pdf ''");
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.err.find("'--pdf': empty"), std::string::npos) << run.err;
}

// Class 2: nothing is written by name beside the PDF: a planted link, an
// input or a FIFO at cert.pdf.partial stay as they are, and a link or FIFO
// at cert.pdf itself is refused before any work.
TEST_F(HostilePdf, PlantedPartialNamesAreNeverTouched) {
  FakeChromium(kWritePdf);
  const std::string victim = dir_.File("victim.txt");
  test::WriteText(victim, "precious\n");
  const std::string pdf = dir_.File("cert.pdf");
  ASSERT_EQ(symlink(victim.c_str(), (pdf + ".partial").c_str()), 0);
  auto run = Report(dir_.File("a.html"), pdf);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(test::ReadText(victim), "precious\n");
  EXPECT_TRUE(IsLink(pdf + ".partial"));
  EXPECT_FALSE(IsLink(pdf));
  // An input named X.pdf.partial.
  const std::string input_partial = dir_.File("in.pdf.partial");
  test::WriteText(input_partial, test::ReadText(result_));
  result_ = input_partial;
  run = Report(dir_.File("b.html"), dir_.File("in.pdf"));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(test::ReadText(input_partial), test::ReadText(dir_.File("result.yaml")));
  // A FIFO at .partial: no hang.
  const std::string fifo_pdf = dir_.File("f.pdf");
  ASSERT_EQ(mkfifo((fifo_pdf + ".partial").c_str(), 0644), 0);
  run = Report(dir_.File("c.html"), fifo_pdf);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  // A link or a FIFO at the PDF itself: refused, left alone.
  const std::string link_pdf = dir_.File("link.pdf");
  ASSERT_EQ(symlink(victim.c_str(), link_pdf.c_str()), 0);
  run = Report(dir_.File("d.html"), link_pdf);
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.err.find("symbolic link"), std::string::npos) << run.err;
  EXPECT_EQ(test::ReadText(victim), "precious\n");
  ASSERT_EQ(mkfifo(dir_.File("fifo.pdf").c_str(), 0644), 0);
  run = Report(dir_.File("e.html"), dir_.File("fifo.pdf"));
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.err.find("FIFO"), std::string::npos) << run.err;
  // The PDF may not be the result or the page.
  run = Report(dir_.File("g.html"), result_);
  EXPECT_EQ(run.exit_code, 2);
  ExpectTmpEmpty();
}

// A Chromium that fails, writes a link instead of a PDF, or never ends: no
// PDF, a message, the private folder gone, no process left behind.
TEST_F(HostilePdf, FailureAndTimeoutLeaveNothing) {
  FakeChromium("echo '[1:1:FATAL:zygote_host_impl_linux.cc] boom-from-chromium' >&2; exit 1");
  const std::string pdf = dir_.File("cert.pdf");
  auto run = Report(dir_.File("a.html"), pdf);
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.err.find("boom-from-chromium"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("print it from a browser"), std::string::npos) << run.err;
  EXPECT_FALSE(test::FileExists(pdf));
  ExpectTmpEmpty();

  FakeChromium("ln -s /etc/passwd \"$out\"");
  run = Report(dir_.File("b.html"), pdf);
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.err.find("wrote no PDF"), std::string::npos) << run.err;
  EXPECT_FALSE(test::FileExists(pdf));
  EXPECT_FALSE(IsLink(pdf));
  ExpectTmpEmpty();

  // Never ends, with a child of its own: both stopped at the timeout.
  const std::string pid_file = dir_.File("child.pid");
  FakeChromium("sleep 300 & echo $! > '" + pid_file + "'; exec sleep 300");
  const auto t0 = std::chrono::steady_clock::now();
  run = Report(dir_.File("c.html"), pdf, "--pdf-timeout 1");
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.err.find("did not finish within 1 s"), std::string::npos) << run.err;
  EXPECT_LT(took, 30.0);
  EXPECT_FALSE(test::FileExists(pdf));
  ExpectTmpEmpty();
  const std::string child = test::ReadText(pid_file);
  ASSERT_FALSE(child.empty());
  const std::string stat = test::ReadText("/proc/" + child.substr(0, child.size() - 1) + "/stat");
  EXPECT_TRUE(stat.empty() || stat.find(") Z") != std::string::npos) << "still running: " << stat;

  for (const std::string bad : {"0", "-1", "1e9", "nan", "0x10", "abc"}) {
    run = Report(dir_.File("d.html"), pdf, "--pdf-timeout " + bad);
    EXPECT_EQ(run.exit_code, 2) << bad;
    EXPECT_NE(run.err.find("--pdf-timeout"), std::string::npos) << bad << run.err;
  }
}

// SIGTERM while Chromium prints: abical stops it and removes the folder
// before it dies of the signal.
TEST_F(HostilePdf, SignalDuringThePrintLeavesNothing) {
  const std::string pid_file = dir_.File("child.pid");
  FakeChromium("sleep 300 & echo $! > '" + pid_file + "'; exec sleep 300");
  EnvGuard path("PATH", bin_ + ":" + std::getenv("PATH"));
  EnvGuard tmpdir("TMPDIR", tmp_);
  const std::string cmd =
      "'" + std::string(ABICAL_CLI) + "' report '" + result_ + "' -o '" + dir_.File("a.html") +
      "' --pdf '" + dir_.File("cert.pdf") + "' >/dev/null 2>&1 & p=$!; while [ ! -s '" + pid_file +
      "' ]; do sleep 0.1; done; kill -TERM $p; wait $p; echo $? > '" + dir_.File("rc") + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  EXPECT_EQ(test::ReadText(dir_.File("rc")), "143\n");  // died of SIGTERM
  EXPECT_FALSE(test::FileExists(dir_.File("cert.pdf")));
  ExpectTmpEmpty();
}

// Not root: the sandbox is kept; where Chromium finds none ("No usable
// sandbox!") abical prints once more without it and says so. Run as nobody
// (setpriv) when the tests run as root.
TEST_F(HostilePdf, SandboxIsKeptUnlessChromiumHasNone) {
  std::string as_user;
  if (geteuid() == 0) {
    if (!HaveCommand("setpriv") || std::system("id nobody >/dev/null 2>&1") != 0)
      GTEST_SKIP() << "root without setpriv or user nobody: the root case is checked elsewhere";
    as_user = "setpriv --reuid=nobody --regid=nogroup --clear-groups ";
  }
  FakeChromium(
      "case \"$*\" in *--no-sandbox*) ;; *) echo '[1:1:FATAL:zygote_host_impl_linux.cc(128)] No "
      "usable sandbox! Update your kernel' >&2; exit 1;; esac\n" +
      std::string(kWritePdf));
  if (!as_user.empty()) {
    const std::string chown = "chown -R nobody '" + dir_.path() + "'";
    ASSERT_EQ(std::system(chown.c_str()), 0);
    ASSERT_EQ(chmod(dir_.path().c_str(), 0755), 0);
  }
  EnvGuard path("PATH", bin_ + ":" + std::getenv("PATH"));
  EnvGuard tmpdir("TMPDIR", tmp_);
  const std::string cmd = as_user + "'" + std::string(ABICAL_CLI) + "' report '" + result_ +
                          "' -o '" + dir_.File("a.html") + "' --pdf '" + dir_.File("cert.pdf") +
                          "' > '" + dir_.File("out") + "' 2> '" + dir_.File("err") + "'";
  const int status = std::system(cmd.c_str());
  const std::string err = test::ReadText(dir_.File("err"));
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << err;
  EXPECT_NE(err.find("no usable sandbox on this machine"), std::string::npos) << err;
  const std::string argv = Rec("argv");
  // First with the sandbox, then without.
  const size_t first = argv.find("--print-to-pdf="), no_sandbox = argv.find("--no-sandbox");
  ASSERT_NE(no_sandbox, std::string::npos) << argv;
  EXPECT_LT(argv.find("--print-to-pdf=", first + 1), no_sandbox) << argv;
  EXPECT_EQ(test::ReadText(dir_.File("cert.pdf")), "%PDF-1.4\nfake\n%%EOF\n");
  ExpectTmpEmpty();
}

TEST(PdfPrint, FileUrlEncodesEverythingButThePath) {
  EXPECT_EQ(FileUrl("/a b/c#d?e%41&f'g\"h\n"), "file:///a%20b/c%23d%3Fe%2541%26f%27g%22h%0A");
  EXPECT_EQ(FileUrl("/tmp/abical-pdf-Xy_z9/page.html"), "file:///tmp/abical-pdf-Xy_z9/page.html");
  const std::string locked = LockedDownHtml("<html><head><title>t</title></head></html>");
  EXPECT_EQ(locked.find("<html><head><meta http-equiv=\"Content-Security-Policy\""), 0u);
}

// Class 3 with the real Chromium: a name with '#', '?' and '%41' prints the
// report itself (not a planted forged.html), and in a page with script,
// frames, objects and images of a local file none of them reaches the PDF.
TEST_F(HostilePdf, RealChromiumPrintsOnlyThePageWithoutScript) {
  if (FindChromium().empty()) GTEST_SKIP() << "no chromium on PATH: checked with the fake only";
  test::WriteText(dir_.File("forged.html"), "<html><body>FORGED-PAGE</body></html>");
  const std::string html = dir_.File("forged.html#real?x=%41.html");
  const std::string pdf = dir_.File("c?d%41#e.pdf");
  EnvGuard tmpdir("TMPDIR", tmp_);
  auto run = test::RunCli("report '" + result_ + "' -o '" + html + "' --pdf '" + pdf + "'");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  ASSERT_EQ(test::ReadText(pdf).rfind("%PDF-", 0), 0u);
  ExpectTmpEmpty();
  const std::string text = PdfText(pdf);
  if (!HaveCommand("pdftotext")) GTEST_SKIP() << "no pdftotext (poppler-utils): content unchecked";
  EXPECT_NE(text.find("SN-PDF-4711"), std::string::npos) << text.substr(0, 500);
  EXPECT_EQ(text.find("FORGED-PAGE"), std::string::npos);

  const std::string secret = dir_.File("secret.txt");
  test::WriteText(secret, "SECRET-LOCAL-FILE-CONTENT\n");
  const std::string url = FileUrl(secret);
  const std::string hostile =
      "<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>t</title></head><body>"
      "<p>STATIC-TEXT</p><p id=\"x\">NOSCRIPT-TEXT</p>"
      "<script>document.getElementById('x').textContent='SCRIPT-RAN';</script>"
      "<img src=\"nothing\" onerror=\"document.body.append('HANDLER-RAN')\">"
      "<iframe src=\"" +
      url + "\"></iframe><object data=\"" + url +
      "\"></object>"
      "<embed src=\"" +
      url + "\"><link rel=\"stylesheet\" href=\"" + url +
      "\">"
      "<a href=\"javascript:document.body.append('LINK-RAN')\">l</a></body></html>";
  std::vector<std::string> notes;
  const std::string out = dir_.File("hostile.pdf");
  ASSERT_TRUE(PrintHtmlToPdf(hostile, out, {}, PdfPrintOptions(), &notes).ok());
  const std::string t2 = PdfText(out);
  EXPECT_NE(t2.find("STATIC-TEXT"), std::string::npos) << t2;
  EXPECT_NE(t2.find("NOSCRIPT-TEXT"), std::string::npos) << t2;
  EXPECT_EQ(t2.find("SCRIPT-RAN"), std::string::npos) << t2;
  EXPECT_EQ(t2.find("HANDLER-RAN"), std::string::npos) << t2;
  EXPECT_EQ(t2.find("SECRET-LOCAL-FILE"), std::string::npos) << t2;
  ExpectTmpEmpty();
}

}  // namespace
}  // namespace abical
