#include "util/io_util.h"

#include <fcntl.h>
#include <limits.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <mutex>

#include "util/sha256.h"

namespace abical {
namespace {

std::string KindOf(mode_t m) {
  if (S_ISDIR(m)) return "a directory";
  if (S_ISFIFO(m)) return "a FIFO (pipe)";
  if (S_ISCHR(m)) return "a character device";
  if (S_ISBLK(m)) return "a block device";
  if (S_ISSOCK(m)) return "a socket";
  if (S_ISLNK(m)) return "a symbolic link";
  return "not a regular file";
}

// Opens `path` for reading without blocking on a FIFO and without becoming
// a controlling terminal, then refuses anything that is not a regular file
// (checked on the open descriptor, so a swap after the check cannot fool it).
Expected<int> OpenRegular(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return IoError(path + ": cannot open for reading: " + std::strerror(errno));
  struct stat st;
  if (::fstat(fd, &st) != 0) {
    const std::string why = std::strerror(errno);
    ::close(fd);
    return IoError(path + ": cannot stat: " + why);
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd);
    return InvalidInput(path + ": is " + KindOf(st.st_mode) +
                        ", not a regular file; abical reads its inputs from regular files "
                        "(save a stream to a file first)");
  }
  const int flags = ::fcntl(fd, F_GETFL);
  if (flags >= 0) ::fcntl(fd, F_SETFL, flags & ~O_NONBLOCK);
  return fd;
}

// The temporaries being written, removed by the signal handler. Plain
// fixed-size storage: the handler may only use async-signal-safe calls.
constexpr int kMaxTemps = 8;
char g_temps[kMaxTemps][PATH_MAX];
std::atomic<bool> g_temp_used[kMaxTemps];
std::mutex g_temp_mutex;

extern "C" void RemoveTempsAndReraise(int sig) {
  for (int i = 0; i < kMaxTemps; ++i) {
    if (g_temp_used[i].load()) ::unlink(g_temps[i]);
  }
  ::signal(sig, SIG_DFL);
  ::raise(sig);
}

// Installs the cleanup handler for the signals that end a process, where the
// program has not installed its own; SIGXFSZ is ignored so that a file-size
// limit makes the write fail (and the temporary be removed) instead of
// killing the process.
void InstallSignalCleanup() {
  static std::once_flag once;
  std::call_once(once, [] {
    for (int sig : {SIGINT, SIGTERM, SIGHUP, SIGPIPE, SIGQUIT}) {
      struct sigaction old;
      if (::sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_DFL) {
        struct sigaction sa;
        std::memset(&sa, 0, sizeof(sa));
        sa.sa_handler = RemoveTempsAndReraise;
        sigemptyset(&sa.sa_mask);
        ::sigaction(sig, &sa, nullptr);
      }
    }
    struct sigaction old;
    if (::sigaction(SIGXFSZ, nullptr, &old) == 0 && old.sa_handler == SIG_DFL) {
      ::signal(SIGXFSZ, SIG_IGN);
    }
  });
}

// Registers a temporary for the signal handler; -1 when the table is full
// (the file is still removed on every ordinary failure path).
int RegisterTemp(const std::string& path) {
  std::lock_guard<std::mutex> lock(g_temp_mutex);
  if (path.size() >= PATH_MAX) return -1;
  for (int i = 0; i < kMaxTemps; ++i) {
    if (!g_temp_used[i].load()) {
      std::memcpy(g_temps[i], path.c_str(), path.size() + 1);
      g_temp_used[i].store(true);
      return i;
    }
  }
  return -1;
}

// Holds off the cleanup signals while a temporary exists but is not yet
// registered: a SIGTERM between mkostemp and RegisterTemp would otherwise
// leave the file behind (seen under load). A signal that arrives meanwhile is
// delivered when the scope ends, when the handler can remove the file.
class HoldCleanupSignals {
 public:
  HoldCleanupSignals() {
    sigset_t block;
    sigemptyset(&block);
    for (int sig : {SIGINT, SIGTERM, SIGHUP, SIGPIPE, SIGQUIT}) sigaddset(&block, sig);
    ::pthread_sigmask(SIG_BLOCK, &block, &old_);
  }
  ~HoldCleanupSignals() { ::pthread_sigmask(SIG_SETMASK, &old_, nullptr); }
  HoldCleanupSignals(const HoldCleanupSignals&) = delete;
  HoldCleanupSignals& operator=(const HoldCleanupSignals&) = delete;

 private:
  sigset_t old_;
};

void UnregisterTemp(int slot) {
  if (slot < 0) return;
  std::lock_guard<std::mutex> lock(g_temp_mutex);
  g_temp_used[slot].store(false);
}

mode_t CurrentUmask() {
  static const mode_t mask = [] {
    const mode_t m = ::umask(022);
    ::umask(m);
    return m;
  }();
  return mask;
}

std::string DirName(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

std::string BaseName(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

// Refuses an output target that exists and is not a regular file.
Status CheckOutputTarget(const std::string& path, const std::string& flag) {
  const std::string who = flag.empty() ? path : path + " (" + flag + ")";
  if (path.empty() || path.back() == '/') return InvalidInput(who + ": not a file name");
  struct stat st;
  if (::lstat(path.c_str(), &st) == 0) {
    if (S_ISLNK(st.st_mode)) {
      return InvalidInput(who +
                          ": is a symbolic link; abical does not write through links or "
                          "replace them (name the file itself)");
    }
    if (!S_ISREG(st.st_mode)) {
      return InvalidInput(who + ": is " + KindOf(st.st_mode) +
                          ", not a regular file; abical only writes regular files and never "
                          "replaces anything else");
    }
  } else if (errno != ENOENT && errno != ENOTDIR) {
    return IoError(who + ": cannot write: " + std::strerror(errno));
  }
  struct stat dst;
  const std::string dir = DirName(path);
  if (::stat(dir.c_str(), &dst) != 0 || !S_ISDIR(dst.st_mode)) {
    return IoError(who + ": cannot write: '" + dir + "' is not an existing folder");
  }
  return Status::Ok();
}

// The live digest scope (InputDigestScope), guarded by g_digest_mutex.
std::mutex g_digest_mutex;
InputDigestScope* g_digest_scope = nullptr;

bool DigestsWanted() {
  std::lock_guard<std::mutex> lock(g_digest_mutex);
  return g_digest_scope != nullptr;
}

void RecordDigest(const std::string& canonical, long long size, const std::string& sha256) {
  std::lock_guard<std::mutex> lock(g_digest_mutex);
  if (g_digest_scope != nullptr) g_digest_scope->Record(canonical, size, sha256);
}

// A stream over a descriptor that hashes every byte it hands to stdio's
// buffer, i.e. exactly the bytes the reader parses (fopencookie).
struct HashedFile {
  int fd = -1;
  std::string canonical;
  Sha256 sha;
  long long size = 0;
  bool eof = false, error = false;
};

ssize_t HashedRead(void* cookie, char* buf, size_t n) {
  auto* h = static_cast<HashedFile*>(cookie);
  for (;;) {
    const ssize_t r = ::read(h->fd, buf, n);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) {
      h->error = true;
      return -1;
    }
    if (r == 0) h->eof = true;
    h->sha.Update(buf, static_cast<size_t>(r));
    h->size += r;
    return r;
  }
}

int HashedClose(void* cookie) {
  auto* h = static_cast<HashedFile*>(cookie);
  if (h->eof && !h->error) RecordDigest(h->canonical, h->size, h->sha.HexDigest());
  const int rc = ::close(h->fd);
  delete h;
  return rc;
}

FILE* OpenHashed(int fd, const std::string& path) {
  auto* h = new HashedFile;
  h->fd = fd;
  h->canonical = CanonicalPath(path);
  cookie_io_functions_t io{};
  io.read = HashedRead;
  io.close = HashedClose;
  FILE* f = ::fopencookie(h, "rb", io);
  if (f == nullptr) {
    delete h;
    return nullptr;
  }
  std::setvbuf(f, nullptr, _IOFBF, 1 << 20);
  return f;
}

}  // namespace

Status CheckRegularInput(const std::string& path) {
  auto fd = OpenRegular(path);
  if (!fd.ok()) return fd.status();
  ::close(*fd);
  return Status::Ok();
}

Expected<std::string> ReadWholeFile(const std::string& path) {
  auto fd = OpenRegular(path);
  if (!fd.ok()) return fd.status();
  struct stat st;
  if (::fstat(*fd, &st) == 0 && st.st_size > kMaxWholeFileBytes) {
    ::close(*fd);
    return InvalidInput(path + ": " + std::to_string(st.st_size) + " bytes is over the " +
                        std::to_string(kMaxWholeFileBytes >> 20) +
                        " MiB that abical reads of a YAML file");
  }
  std::string out;
  char buf[1 << 16];
  const bool hash = DigestsWanted();
  while (true) {
    const ssize_t n = ::read(*fd, buf, sizeof(buf));
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string why = std::strerror(errno);
      ::close(*fd);
      return IoError(path + ": read error: " + why);
    }
    if (n == 0) break;
    out.append(buf, static_cast<size_t>(n));
    if (static_cast<long long>(out.size()) > kMaxWholeFileBytes) {
      ::close(*fd);
      return InvalidInput(path + ": over the " + std::to_string(kMaxWholeFileBytes >> 20) +
                          " MiB that abical reads of a YAML file");
    }
  }
  ::close(*fd);
  if (hash) RecordDigest(CanonicalPath(path), static_cast<long long>(out.size()), Sha256Hex(out));
  return out;
}

Expected<FilePtr> OpenInputFile(const std::string& path) {
  auto fd = OpenRegular(path);
  if (!fd.ok()) return fd.status();
  FILE* f = DigestsWanted() ? OpenHashed(*fd, path) : ::fdopen(*fd, "rb");
  if (f == nullptr) {
    const std::string why = std::strerror(errno);
    ::close(*fd);
    return IoError(path + ": cannot open for reading: " + why);
  }
  return FilePtr(f, &std::fclose);
}

std::string CanonicalPath(const std::string& path) {
  if (path.empty()) return "";
  char buf[PATH_MAX];
  struct stat st;
  const bool exists = ::lstat(path.c_str(), &st) == 0;
  if (exists && (S_ISLNK(st.st_mode) || S_ISDIR(st.st_mode))) {
    if (::realpath(path.c_str(), buf) != nullptr) return buf;
  }
  const std::string base = BaseName(path);
  if (base.empty() || base == "." || base == "..") {
    return ::realpath(path.c_str(), buf) != nullptr ? std::string(buf) : std::string();
  }
  if (::realpath(DirName(path).c_str(), buf) == nullptr) return "";
  std::string dir = buf;
  return (dir == "/" ? dir : dir + "/") + base;
}

bool SamePath(const std::string& a, const std::string& b) {
  if (a == b) return true;
  const std::string ca = CanonicalPath(a), cb = CanonicalPath(b);
  if (!ca.empty() && ca == cb) return true;
  struct stat sa, sb;
  if (::stat(a.c_str(), &sa) != 0 || ::stat(b.c_str(), &sb) != 0) return false;
  return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

Status CheckOutputs(const std::vector<std::string>& outputs, const std::vector<std::string>& flags,
                    const std::vector<std::string>& inputs) {
  for (size_t i = 0; i < outputs.size(); ++i) {
    const std::string& out = outputs[i];
    if (out.empty()) continue;
    const std::string flag = i < flags.size() ? flags[i] : std::string();
    const std::string who = flag.empty() ? out : out + " (" + flag + ")";
    for (const std::string& in : inputs) {
      if (!in.empty() && SamePath(out, in)) {
        return InvalidInput(who + ": is also an input (" + in + "); refusing to overwrite it");
      }
    }
    for (size_t j = 0; j < i; ++j) {
      if (!outputs[j].empty() && SamePath(out, outputs[j])) {
        const std::string other = j < flags.size() ? flags[j] : outputs[j];
        return InvalidInput(who + ": names the same file as " + other + " (" + outputs[j] +
                            "); give each output its own file");
      }
    }
    if (Status s = CheckOutputTarget(out, flag); !s.ok()) return s;
  }
  return Status::Ok();
}

Status WriteFileAtomic(const std::string& path, const std::string& contents,
                       const std::vector<std::string>& inputs) {
  return WriteFileAtomicStreamed(
      path, [&](const std::function<void(std::string_view)>& sink) { sink(contents); }, inputs);
}

Status WriteFileAtomicStreamed(
    const std::string& path,
    const std::function<void(const std::function<void(std::string_view)>&)>& produce,
    const std::vector<std::string>& inputs) {
  return WriteFileAtomicChecked(
      path,
      [&](const std::function<void(std::string_view)>& sink) {
        produce(sink);
        return Status::Ok();
      },
      inputs);
}

Status WriteFileAtomicChecked(
    const std::string& path,
    const std::function<Status(const std::function<void(std::string_view)>&)>& produce,
    const std::vector<std::string>& inputs) {
  if (Status s = CheckOutputs({path}, {""}, inputs); !s.ok()) return s;
  InstallSignalCleanup();
  // mkstemp: a fresh, unpredictable name created with O_EXCL in the output's
  // own folder (so the rename stays on one file system).
  std::string tmpl = DirName(path) + "/." + BaseName(path) + ".tmp.XXXXXX";
  std::vector<char> name(tmpl.begin(), tmpl.end());
  name.push_back('\0');
  int fd = -1, slot = -1;
  std::string tmp;
  {
    const HoldCleanupSignals hold;  // created and registered as one step
    fd = ::mkostemp(name.data(), O_CLOEXEC);
    if (fd < 0) {
      return IoError(path + ": cannot create a temporary file beside it: " + std::strerror(errno));
    }
    tmp = name.data();
    slot = RegisterTemp(tmp);
  }
  auto fail = [&](const std::string& what, int err) {
    ::unlink(tmp.c_str());
    UnregisterTemp(slot);
    return IoError(path + ": " + what + (err ? std::string(": ") + std::strerror(err) : ""));
  };
  ::fchmod(fd, 0666 & ~CurrentUmask());
  FILE* f = ::fdopen(fd, "wb");
  if (f == nullptr) {
    const int err = errno;
    ::close(fd);
    return fail("cannot write", err);
  }
  bool written = true;
  int err = 0;
  const Status produced = produce([&](std::string_view piece) {
    if (!written) return;
    if (std::fwrite(piece.data(), 1, piece.size(), f) != piece.size()) {
      written = false;
      err = errno;
    }
  });
  if (!produced.ok()) {
    std::fclose(f);
    ::unlink(tmp.c_str());
    UnregisterTemp(slot);
    return produced;
  }
  if (written && std::fflush(f) != 0) {
    written = false;
    err = errno;
  }
  if (written && ::fsync(fileno(f)) != 0 && errno != EINVAL) {
    written = false;
    err = errno;
  }
  if (std::fclose(f) != 0 && written) {
    written = false;
    err = errno;
  }
  if (!written) return fail("write failed", err);
  // The target may have changed while we wrote: check it once more.
  if (Status s = CheckOutputTarget(path, ""); !s.ok()) {
    ::unlink(tmp.c_str());
    UnregisterTemp(slot);
    return s;
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    return fail("cannot move the finished file into place", errno);
  }
  UnregisterTemp(slot);
  return Status::Ok();
}

std::string JoinLines(const std::vector<std::string>& lines) {
  std::string s;
  for (size_t i = 0; i < lines.size(); ++i) {
    if (i) s += "\n";
    s += lines[i];
  }
  return s;
}

namespace {

// The length of the valid UTF-8 sequence at s[i] (1..4), or 0 (RFC 3629:
// no overlong form, no surrogate, nothing above U+10FFFF).
size_t Utf8Length(std::string_view s, size_t i) {
  const unsigned char c = static_cast<unsigned char>(s[i]);
  if (c < 0x80) return 1;
  size_t n = 0;
  unsigned char lo = 0x80, hi = 0xBF;  // the second byte's range
  if (c >= 0xC2 && c <= 0xDF) {
    n = 2;
  } else if (c >= 0xE0 && c <= 0xEF) {
    n = 3;
    if (c == 0xE0) lo = 0xA0;
    if (c == 0xED) hi = 0x9F;
  } else if (c >= 0xF0 && c <= 0xF4) {
    n = 4;
    if (c == 0xF0) lo = 0x90;
    if (c == 0xF4) hi = 0x8F;
  } else {
    return 0;
  }
  if (i + n > s.size()) return 0;
  for (size_t k = 1; k < n; ++k) {
    const unsigned char b = static_cast<unsigned char>(s[i + k]);
    if (b < (k == 1 ? lo : 0x80) || b > (k == 1 ? hi : 0xBF)) return 0;
  }
  return n;
}

}  // namespace

std::string EscapeNonUtf8(std::string_view s) {
  std::string o;
  o.reserve(s.size());
  for (size_t i = 0; i < s.size();) {
    const size_t n = Utf8Length(s, i);
    if (n > 0) {
      o.append(s.substr(i, n));
      i += n;
      continue;
    }
    char b[8];
    std::snprintf(b, sizeof(b), "\\x%02x", static_cast<unsigned char>(s[i]));
    o += b;
    ++i;
  }
  return o;
}

std::string QuoteYamlString(const std::string& raw) {
  const std::string s = EscapeNonUtf8(raw);
  std::string o = "\"";
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') {
      o += '\\';
      o += static_cast<char>(c);
    } else if (c == '\n') {
      o += "\\n";
    } else if (c == '\t') {
      o += "\\t";
    } else if (c == '\r') {
      o += "\\r";
    } else if (c < 0x20 || c == 0x7f) {
      char b[8];
      std::snprintf(b, sizeof(b), "\\x%02x", c);
      o += b;
    } else {
      o += static_cast<char>(c);
    }
  }
  return o + "\"";
}

std::string FormatDouble(double v) {
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, r.ptr);
}

std::string Printable(std::string_view s) {
  std::string out;
  for (unsigned char c : s.substr(0, 40)) {
    if (c >= 32 && c < 127) {
      out += static_cast<char>(c);
    } else {
      char buf[8];
      std::snprintf(buf, sizeof(buf), "\\x%02x", c);
      out += buf;
    }
  }
  if (s.size() > 40) out += "...";
  return out;
}

namespace {

// The length of the valid UTF-8 sequence at s[i] (1..4) and its code point,
// or 0 when the byte there does not start one.
size_t Utf8At(std::string_view s, size_t i, char32_t* cp) {
  const auto b = [&](size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = b(i);
  if (c < 0x80) {
    *cp = c;
    return 1;
  }
  size_t n = 0;
  char32_t v = 0, min = 0;
  if (c >= 0xc2 && c <= 0xdf) {
    n = 2, v = c & 0x1f, min = 0x80;
  } else if (c >= 0xe0 && c <= 0xef) {
    n = 3, v = c & 0x0f, min = 0x800;
  } else if (c >= 0xf0 && c <= 0xf4) {
    n = 4, v = c & 0x07, min = 0x10000;
  } else {
    return 0;
  }
  if (i + n > s.size()) return 0;
  for (size_t k = 1; k < n; ++k) {
    if ((b(i + k) & 0xc0) != 0x80) return 0;
    v = (v << 6) | (b(i + k) & 0x3f);
  }
  if (v < min || v > 0x10ffff || (v >= 0xd800 && v <= 0xdfff)) return 0;
  *cp = v;
  return n;
}

bool NeedsEscape(char32_t cp) {
  return cp < 0x20 || cp == 0x7f || (cp >= 0x80 && cp <= 0x9f) || cp == 0x2028 || cp == 0x2029 ||
         (cp >= 0x202a && cp <= 0x202e) || (cp >= 0x2066 && cp <= 0x2069);
}

}  // namespace

bool IsValidUtf8(std::string_view s) {
  for (size_t i = 0; i < s.size();) {
    char32_t cp = 0;
    const size_t n = Utf8At(s, i, &cp);
    if (n == 0) return false;
    i += n;
  }
  return true;
}

std::string EscapeText(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (size_t i = 0; i < s.size();) {
    char32_t cp = 0;
    size_t n = Utf8At(s, i, &cp);
    if (n != 0 && !NeedsEscape(cp)) {
      out.append(s.substr(i, n));
      i += n;
      continue;
    }
    for (size_t k = 0; k < std::max<size_t>(n, 1); ++k) {
      char buf[8];
      std::snprintf(buf, sizeof(buf), "\\x%02x", static_cast<unsigned char>(s[i + k]));
      out += buf;
    }
    i += std::max<size_t>(n, 1);
  }
  return out;
}

}  // namespace abical

namespace abical {

InputDigestScope::InputDigestScope() {
  std::lock_guard<std::mutex> lock(g_digest_mutex);
  outer_ = g_digest_scope;
  g_digest_scope = this;
}

InputDigestScope::~InputDigestScope() {
  std::lock_guard<std::mutex> lock(g_digest_mutex);
  g_digest_scope = outer_;
}

InputDigestScope* InputDigestScope::Current() {
  std::lock_guard<std::mutex> lock(g_digest_mutex);
  return g_digest_scope;
}

void InputDigestScope::Record(const std::string& canonical, long long size,
                              const std::string& sha256) {
  for (auto& [path, e] : files_) {
    if (path != canonical) continue;
    if (e.digest.sha256 != sha256 || e.digest.size != size) e.other = sha256;
    return;
  }
  files_.push_back({canonical, Entry{{size, sha256}, ""}});
}

Expected<InputDigestScope::Digest> InputDigestScope::Find(const std::string& path) const {
  const std::string canonical = CanonicalPath(path);
  std::lock_guard<std::mutex> lock(g_digest_mutex);
  for (const auto& [p, e] : files_) {
    if (p != canonical) continue;
    if (!e.other.empty()) {
      return InvalidInput(path + ": changed while abical was reading it (two reads gave SHA-256 " +
                          e.digest.sha256 + " and " + e.other +
                          "): the result would mix two files; run again on a file that is not "
                          "being written");
    }
    return e.digest;
  }
  return IoError(path +
                 ": its SHA-256 was not recorded when it was read (internal: not read "
                 "through the hashing reader)");
}

}  // namespace abical
