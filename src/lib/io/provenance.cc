// The provenance of a result (result_io.h): version, time, command line and
// the inputs' digests.
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>

#include "abical/result.h"
#include "abical/status.h"
#include "abical/version.h"
#include "util/io_util.h"
#include "util/sha256.h"

namespace abical {
namespace {

// SOURCE_DATE_EPOCH (reproducible-builds.org) when set, else now; a value
// that is not a whole number of seconds in 0..9999-12-31 is an error naming
// the variable (never a silent fall back to the clock).
Expected<std::string> RunTimeUtc() {
  auto fixed = SourceDateEpoch();
  if (!fixed.ok()) return fixed.status();
  const std::time_t t = *fixed ? static_cast<std::time_t>(**fixed) : std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char b[32];
  std::strftime(b, sizeof(b), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return std::string(b);
}

bool Plain(const std::string& a) {
  if (a.empty()) return false;
  for (char c : a) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || std::strchr("_./=:,+-", c) != nullptr))
      return false;
  }
  return true;
}

}  // namespace

std::string JoinCommandLine(const std::vector<std::string>& argv) {
  std::string o;
  for (const auto& a : argv) {
    if (!o.empty()) o += ' ';
    if (Plain(a)) {
      o += a;
      continue;
    }
    o += '\'';
    for (char c : a) o += c == '\'' ? std::string("'\\''") : std::string(1, c);
    o += '\'';
  }
  return o;
}

Expected<InputFile> HashFile(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr)
    return IoError(path + ": cannot read it to record its SHA-256: " + std::strerror(errno));
  Sha256 h;
  InputFile out;
  out.path = path;
  char buf[1 << 16];
  for (size_t n; (n = std::fread(buf, 1, sizeof(buf), f)) > 0;) {
    h.Update(buf, n);
    out.size += static_cast<long long>(n);
  }
  const bool failed = std::ferror(f) != 0;
  std::fclose(f);
  if (failed) return IoError(path + ": read error while recording its SHA-256");
  out.sha256 = h.HexDigest();
  return out;
}

Expected<Provenance> RecordProvenance(
    const std::string& command_line, const std::vector<std::pair<std::string, std::string>>& inputs,
    const std::string& config_path, const UnitInfo& unit) {
  Provenance p;
  p.present = true;
  p.abical_version = ABICAL_VERSION;
  p.git_hash = ABICAL_GIT_HASH;
  auto when = RunTimeUtc();
  if (!when.ok()) return when.status();
  p.run_utc = *when;
  p.command_line = command_line;
  p.unit = unit;
  const InputDigestScope* scope = InputDigestScope::Current();
  for (const auto& [role, path] : inputs) {
    InputFile f;
    if (scope != nullptr) {
      // The digest of the bytes the readers parsed, recorded in that read.
      auto d = scope->Find(path);
      if (!d.ok()) return d.status();
      f.path = path;
      f.size = d->size;
      f.sha256 = d->sha256;
    } else {
      auto h = HashFile(path);
      if (!h.ok()) return h.status();
      f = *h;
    }
    f.role = role;
    if (path == config_path) p.config_sha256 = f.sha256;
    p.inputs.push_back(f);
  }
  return p;
}

}  // namespace abical
