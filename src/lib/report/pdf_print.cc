// Printing an HTML page to a PDF with headless Chromium in a private folder
// (declared in report.h): a bounded wait, the folder removed on every path.
#include "abical/report.h"

#include <fcntl.h>
#include <ftw.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "abical/status.h"
#include "util/io_util.h"

extern char** environ;

namespace abical {
namespace {

// The policy of the printed copy: no script of any kind (inline, handlers,
// javascript: URLs), no frame, object or embed (no other local file shown),
// no load but the page's own inline styles and data: images and fonts.
constexpr char kPolicy[] =
    "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; "
    "script-src 'none'; object-src 'none'; frame-src 'none'; child-src 'none'; "
    "style-src 'unsafe-inline'; img-src data:; font-src data:; base-uri 'none'; "
    "form-action 'none'\">";

// The profile's preferences: JavaScript blocked for every site (Chromium's
// content setting 2 = block). --blink-settings=scriptEnabled=false would be
// the flag, but Chromium 156's headless print then writes no PDF at all and
// still exits 0 (measured): the profile setting disables script and prints.
constexpr char kPreferences[] =
    "{\"profile\":{\"default_content_setting_values\":{\"javascript\":2}}}\n";

// TMPDIR when it is a folder no one else can rename our folder in (ours or
// root's, and not writable by others unless sticky, as /tmp is), else /tmp.
std::string TempBase() {
  const char* t = std::getenv("TMPDIR");
  struct stat st;
  if (t == nullptr || t[0] != '/' || ::stat(t, &st) != 0 || !S_ISDIR(st.st_mode)) return "/tmp";
  const bool owner_ok = st.st_uid == ::geteuid() || st.st_uid == 0;
  const bool others_cannot_rename =
      (st.st_mode & (S_IWGRP | S_IWOTH)) == 0 || (st.st_mode & S_ISVTX);
  return owner_ok && others_cannot_rename ? t : "/tmp";
}

// A fresh folder (mkdtemp, mode 0700) under TempBase(), removed with
// everything in it when the object goes away. Links inside are removed, never
// followed.
class PrivateDir {
 public:
  PrivateDir() {
    const std::string base = TempBase();
    std::string tmpl = base + "/abical-pdf-XXXXXX";
    std::vector<char> name(tmpl.begin(), tmpl.end());
    name.push_back('\0');
    if (::mkdtemp(name.data()) != nullptr) path_ = name.data();
    error_ = path_.empty() ? errno : 0;
  }
  ~PrivateDir() { Remove(); }
  PrivateDir(const PrivateDir&) = delete;
  PrivateDir& operator=(const PrivateDir&) = delete;
  const std::string& path() const { return path_; }
  int error() const { return error_; }
  std::string File(const std::string& name) const { return path_ + "/" + name; }
  // True when the folder is gone (or was never made).
  bool Remove() {
    if (path_.empty()) return true;
    for (int attempt = 0; attempt < 20; ++attempt) {
      ::nftw(
          path_.c_str(),
          [](const char* p, const struct stat*, int, struct FTW*) {
            ::remove(p);
            return 0;
          },
          16, FTW_DEPTH | FTW_PHYS);
      struct stat st;
      if (::lstat(path_.c_str(), &st) != 0) {
        path_.clear();
        return true;
      }
      ::usleep(50 * 1000);  // a killed child may still be closing its files
    }
    return false;
  }

 private:
  std::string path_;
  int error_ = 0;
};

// Creates `path` (never an existing file or a link) with `text`.
Status WriteNewFile(const std::string& path, const std::string& text) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0600);
  if (fd < 0) return IoError(path + ": cannot create: " + std::strerror(errno));
  size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = errno;
      ::close(fd);
      return IoError(path + ": write failed: " + std::strerror(err));
    }
    done += static_cast<size_t>(n);
  }
  if (::close(fd) != 0) return IoError(path + ": write failed: " + std::strerror(errno));
  return Status::Ok();
}

// Up to `max` bytes of a regular file that is not a link; "" on any problem.
std::string ReadSmall(const std::string& path, long long max, bool* too_big = nullptr) {
  if (too_big != nullptr) *too_big = false;
  const int fd = ::open(path.c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return "";
  struct stat st;
  std::string out;
  if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode)) {
    if (st.st_size > max && too_big != nullptr) *too_big = true;
    char buf[1 << 16];
    for (ssize_t n; static_cast<long long>(out.size()) < max &&
                    ((n = ::read(fd, buf, sizeof(buf))) > 0 || (n < 0 && errno == EINTR));) {
      if (n > 0) out.append(buf, static_cast<size_t>(n));
    }
    if (static_cast<long long>(out.size()) > max) {
      out.resize(static_cast<size_t>(max));
      if (too_big != nullptr) *too_big = true;
    }
  }
  ::close(fd);
  return out;
}

// The line of Chromium's log that says why it failed: the last FATAL or
// ERROR line that is not about D-Bus, else the last line; printable, short.
std::string WhyFromLog(const std::string& log) {
  std::string best, last;
  size_t b = 0;
  while (b < log.size()) {
    size_t e = log.find('\n', b);
    if (e == std::string::npos) e = log.size();
    const std::string line = log.substr(b, e - b);
    if (!line.empty()) last = line;
    if ((line.find("FATAL") != std::string::npos || line.find("ERROR") != std::string::npos) &&
        line.find("dbus") == std::string::npos)
      best = line;
    b = e + 1;
  }
  const std::string& pick = best.empty() ? last : best;
  std::string out;
  for (unsigned char c : pick.substr(0, 300)) {
    if (c >= 32 && c < 127) {
      out += static_cast<char>(c);
    } else {
      char x[8];
      std::snprintf(x, sizeof(x), "\\x%02x", c);
      out += x;
    }
  }
  return out;
}

// The environment of Chromium: ours, with HOME, TMPDIR and the XDG folders in
// the private folder (so nothing it writes outlives the print).
std::vector<std::string> ChildEnvironment(const PrivateDir& dir) {
  std::vector<std::string> env;
  for (char** e = environ; e != nullptr && *e != nullptr; ++e) {
    const std::string v = *e;
    const std::string name = v.substr(0, v.find('='));
    if (name == "HOME" || name == "TMPDIR" || name.rfind("XDG_", 0) == 0) continue;
    env.push_back(v);
  }
  env.push_back("HOME=" + dir.path());
  env.push_back("TMPDIR=" + dir.path());
  env.push_back("XDG_CONFIG_HOME=" + dir.File("config"));
  env.push_back("XDG_CACHE_HOME=" + dir.File("cache"));
  env.push_back("XDG_DATA_HOME=" + dir.File("data"));
  return env;
}

struct RunOutcome {
  bool started = false;
  bool timed_out = false;
  int status = 0;  // waitpid's
  int signal = 0;  // a signal that ended our wait (re-raised by the caller)
};

// The cleanup signals, and SIGCHLD to wake the wait.
sigset_t WaitSignals() {
  sigset_t set;
  sigemptyset(&set);
  for (int sig : {SIGCHLD, SIGINT, SIGTERM, SIGHUP, SIGQUIT}) sigaddset(&set, sig);
  return set;
}

// Runs argv in a process group of its own, output to `log`, for at most
// `timeout_s`; the group is killed afterwards (stragglers included) on every
// path. SIGINT, SIGTERM, SIGHUP and SIGQUIT meanwhile end the wait (and are
// returned for the caller to re-raise once it has cleaned up).
RunOutcome RunBounded(const std::vector<std::string>& argv, const std::vector<std::string>& env,
                      const std::string& log, double timeout_s) {
  RunOutcome out;
  std::vector<char*> a, e;
  for (const auto& x : argv) a.push_back(const_cast<char*>(x.c_str()));
  a.push_back(nullptr);
  for (const auto& x : env) e.push_back(const_cast<char*>(x.c_str()));
  e.push_back(nullptr);
  const sigset_t set = WaitSignals();
  sigset_t old;
  ::pthread_sigmask(SIG_BLOCK, &set, &old);
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid == 0) {  // only async-signal-safe calls from here to exec
    ::setpgid(0, 0);
    // Killed too if abical is (SIGKILL leaves abical no chance to clean up).
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(125);
    ::signal(SIGPIPE, SIG_DFL);
    ::signal(SIGXFSZ, SIG_DFL);
    ::pthread_sigmask(SIG_SETMASK, &old, nullptr);
    const int in = ::open("/dev/null", O_RDONLY);
    const int lf = ::open(log.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW, 0600);
    if (in < 0 || lf < 0) ::_exit(126);
    ::dup2(in, 0);
    ::dup2(lf, 1);
    ::dup2(lf, 2);
    ::execve(a[0], a.data(), e.data());
    ::_exit(127);
  }
  if (pid < 0) {
    ::pthread_sigmask(SIG_SETMASK, &old, nullptr);
    return out;
  }
  out.started = true;
  ::setpgid(pid, pid);  // also here: no window where the group does not exist
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  bool reaped = false;
  while (true) {
    const pid_t r = ::waitpid(pid, &out.status, WNOHANG);
    if (r == pid) {
      reaped = true;
      break;
    }
    if (r < 0 && errno != EINTR) break;
    const auto left = deadline - std::chrono::steady_clock::now();
    if (left <= std::chrono::steady_clock::duration::zero()) {
      out.timed_out = true;
      break;
    }
    const auto ns = std::min<long long>(
        std::chrono::duration_cast<std::chrono::nanoseconds>(left).count(), 100'000'000LL);
    const struct timespec ts = {0, static_cast<long>(ns)};
    const int sig = ::sigtimedwait(&set, nullptr, &ts);
    if (sig > 0 && sig != SIGCHLD) {
      out.signal = sig;
      break;
    }
  }
  ::kill(-pid, SIGKILL);
  if (!reaped) {
    while (::waitpid(pid, &out.status, 0) < 0 && errno == EINTR) {
    }
  }
  ::pthread_sigmask(SIG_SETMASK, &old, nullptr);
  return out;
}

// The PDF Chromium wrote: a regular file (not a link) that starts as a PDF
// and ends with its trailer, at most limits::kMaxPdfBytes.
Expected<std::string> ReadPrintedPdf(const std::string& path) {
  bool too_big = false;
  std::string pdf = ReadSmall(path, limits::kMaxPdfBytes, &too_big);
  if (too_big) {
    return IoError("Chromium's PDF is over the " + std::to_string(limits::kMaxPdfBytes >> 20) +
                   " MiB limit");
  }
  if (pdf.rfind("%PDF-", 0) != 0) return IoError("Chromium wrote no PDF");
  if (pdf.find("%%EOF", pdf.size() > 1024 ? pdf.size() - 1024 : 0) == std::string::npos)
    return IoError("Chromium's PDF is truncated (no %%EOF trailer)");
  return pdf;
}

std::string ExitText(const RunOutcome& r) {
  if (WIFEXITED(r.status)) return "exit status " + std::to_string(WEXITSTATUS(r.status));
  if (WIFSIGNALED(r.status)) return "killed by signal " + std::to_string(WTERMSIG(r.status));
  return "status " + std::to_string(r.status);
}

}  // namespace

std::string FindChromium() {
  const char* path = std::getenv("PATH");
  if (path == nullptr) return "";
  for (const char* name : {"chromium", "chromium-browser", "google-chrome"}) {
    const std::string dirs = path;
    for (size_t b = 0, e; b <= dirs.size(); b = e + 1) {
      e = dirs.find(':', b);
      if (e == std::string::npos) e = dirs.size();
      const std::string f = (e > b ? dirs.substr(b, e - b) : ".") + "/" + name;
      struct stat st;
      if (::stat(f.c_str(), &st) == 0 && S_ISREG(st.st_mode) && ::access(f.c_str(), X_OK) == 0)
        return f;
    }
  }
  return "";
}

std::string FileUrl(const std::string& path) {
  std::string url = "file://";
  for (unsigned char c : path) {
    const bool alnum = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9');
    if (alnum || c == '-' || c == '.' || c == '_' || c == '~' || c == '/') {
      url += static_cast<char>(c);
    } else {
      char x[4];
      std::snprintf(x, sizeof(x), "%%%02X", c);
      url += x;
    }
  }
  return url;
}

std::string LockedDownHtml(const std::string& html) {
  const size_t head = html.find("<head>");
  if (head == std::string::npos) return kPolicy + html;
  std::string out = html;
  out.insert(head + 6, kPolicy);
  return out;
}

Status PrintHtmlToPdf(const std::string& html, const std::string& pdf_path,
                      const std::vector<std::string>& inputs, const PdfPrintOptions& options,
                      std::vector<std::string>* notes) {
  if (Status s = CheckOutputs({pdf_path}, {"--pdf"}, inputs); !s.ok()) return s;
  if (!(options.timeout_s > 0 && options.timeout_s <= limits::kMaxPdfTimeoutS))
    return InvalidInput("the PDF timeout must be in (0, " + FormatDouble(limits::kMaxPdfTimeoutS) +
                        "] s");
  const std::string chromium = options.chromium.empty() ? FindChromium() : options.chromium;
  if (chromium.empty()) {
    return IoError(
        "--pdf needs headless Chromium (chromium, chromium-browser or google-chrome on PATH; on "
        "Debian: apt-get install chromium)");
  }
  PrivateDir dir;
  if (dir.path().empty())
    return IoError("cannot make a private folder for Chromium: " +
                   std::string(std::strerror(dir.error())));
  const std::string page = dir.File("page.html"), pdf = dir.File("page.pdf");
  if (Status s = WriteNewFile(page, LockedDownHtml(html)); !s.ok()) return s;
  const bool root = ::geteuid() == 0;
  bool no_sandbox = root;
  if (root)
    notes->push_back(
        "Chromium runs as root without its sandbox (it refuses the sandbox as root); the page "
        "it prints is abical's own copy, with script and every load forbidden");
  RunOutcome run;
  std::string log;
  for (int attempt = 0; attempt < 2; ++attempt) {
    const std::string profile = dir.File("profile" + std::to_string(attempt));
    if (::mkdir(profile.c_str(), 0700) != 0 || ::mkdir((profile + "/Default").c_str(), 0700) != 0)
      return IoError("cannot make Chromium's profile in " + dir.path());
    if (Status s = WriteNewFile(profile + "/Default/Preferences", kPreferences); !s.ok()) return s;
    std::vector<std::string> argv = {chromium,
                                     "--headless",
                                     "--disable-gpu",
                                     "--disable-dev-shm-usage",
                                     "--disable-extensions",
                                     "--disable-background-networking",
                                     "--disable-component-update",
                                     "--disable-sync",
                                     "--no-first-run",
                                     "--no-default-browser-check",
                                     "--host-resolver-rules=MAP * ~NOTFOUND",
                                     "--no-pdf-header-footer",
                                     "--user-data-dir=" + profile,
                                     "--print-to-pdf=" + pdf};
    if (no_sandbox) argv.push_back("--no-sandbox");
    argv.push_back(FileUrl(page));
    const std::string log_path = dir.File("chromium" + std::to_string(attempt) + ".log");
    run = RunBounded(argv, ChildEnvironment(dir), log_path, options.timeout_s);
    log = ReadSmall(log_path, 1 << 20);
    if (run.signal != 0) {
      dir.Remove();
      ::raise(run.signal);  // the default action or io_util's cleanup: the process ends
      return IoError("interrupted while Chromium printed");
    }
    if (run.timed_out || no_sandbox || log.find("No usable sandbox") == std::string::npos) break;
    no_sandbox = true;
    notes->push_back(
        "Chromium has no usable sandbox on this machine (the kernel allows no unprivileged user "
        "namespaces and there is no setuid chrome-sandbox); printed without it: the page is "
        "abical's own copy, with script and every load forbidden");
  }
  if (!run.started) return IoError("cannot start Chromium (" + chromium + ")");
  if (run.timed_out) {
    return IoError("Chromium (" + chromium + ") did not finish within " +
                   FormatDouble(options.timeout_s) + " s and was stopped; no PDF was written");
  }
  auto bytes = ReadPrintedPdf(pdf);
  if (!WIFEXITED(run.status) || WEXITSTATUS(run.status) != 0 || !bytes.ok()) {
    const std::string why = WhyFromLog(log);
    return IoError("Chromium (" + chromium + ") did not print the page to a PDF (" + ExitText(run) +
                   (bytes.ok() ? "" : "; " + bytes.status().message()) +
                   (why.empty() ? "" : "; it said: " + why) + ")");
  }
  if (Status s = WriteFileAtomic(pdf_path, *bytes, inputs); !s.ok()) return s;
  if (!dir.Remove()) notes->push_back("could not remove Chromium's folder " + dir.path());
  return Status::Ok();
}

}  // namespace abical
