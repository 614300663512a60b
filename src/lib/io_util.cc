#include "abical/io_util.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

namespace abical {

Expected<std::string> ReadWholeFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return IoError(path + ": cannot open for reading: " + std::strerror(errno));
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) return IoError(path + ": read error");
  return ss.str();
}

bool SamePath(const std::string& a, const std::string& b) {
  if (a == b) return true;
  struct stat sa, sb;
  if (stat(a.c_str(), &sa) != 0 || stat(b.c_str(), &sb) != 0) return false;
  return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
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
  for (const std::string& in : inputs) {
    if (SamePath(path, in)) {
      return InvalidInput(path + ": output path is also an input; refusing to overwrite it");
    }
  }
  const std::string tmp = path + ".tmp." + std::to_string(getpid());
  FILE* f = std::fopen(tmp.c_str(), "wb");
  if (f == nullptr) {
    return IoError(path + ": cannot write: " + std::strerror(errno));
  }
  bool written = true;
  const Status produced = produce([&](std::string_view piece) {
    written = written && std::fwrite(piece.data(), 1, piece.size(), f) == piece.size();
  });
  const bool flushed = std::fflush(f) == 0;
  const bool closed = std::fclose(f) == 0;
  if (!produced.ok()) {
    std::remove(tmp.c_str());
    return produced;
  }
  if (!written || !flushed || !closed) {
    std::remove(tmp.c_str());
    return IoError(path + ": write failed: " + std::strerror(errno));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmp.c_str());
    return IoError(path + ": cannot move the finished file into place: " + why);
  }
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

std::string QuoteYamlString(const std::string& s) {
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

}  // namespace abical
