// LOG.csv: create, append a hold with fsync, resume after a crash.
#include "lab/run_log.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "util/io_util.h"

namespace abical::lab {
namespace {

const char kMagic[] = "# abical run log:";

Status WriteAll(int fd, const std::string& s, const std::string& path) {
  size_t done = 0;
  while (done < s.size()) {
    const ssize_t n = ::write(fd, s.data() + done, s.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return IoError(path + ": write: " + std::strerror(errno));
    done += static_cast<size_t>(n);
  }
  return Status::Ok();
}

void SyncFolder(const std::string& path) {
  const size_t slash = path.rfind('/');
  const std::string dir = slash == std::string::npos ? "." : path.substr(0, slash + 1);
  const int d = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (d >= 0) {
    ::fsync(d);
    ::close(d);
  }
}

std::string Num(double v, const char* fmt) {
  char b[64];
  std::snprintf(b, sizeof(b), fmt, v);
  return b;
}

}  // namespace

std::string LogHeaderLine(const RunIdentity& id) {
  return std::string(kMagic) + " config_sha256=" + id.config_sha256 +
         " plan_sha256=" + id.plan_sha256 + " positions=" + std::to_string(id.positions);
}

std::string LogColumnLine(const CsvColumns& columns, bool temp) {
  std::string line;
  for (const char* c : {"position", "tilt_deg", "rotary_deg", "time_s", "vx", "vy", "vz", "temp_c",
                        "table_tilt_deg", "table_rotary_deg"}) {
    if (!temp && std::string(c) == "temp_c") continue;
    std::string name = c;
    for (const CsvColumnMap& m : columns.map)
      if (m.target == c) name = m.source;
    line += (line.empty() ? "" : ",") + name;
  }
  return line;
}

RunLog::~RunLog() {
  if (fd_ >= 0) ::close(fd_);
}

Expected<std::unique_ptr<RunLog>> RunLog::Create(const std::string& path, const RunIdentity& id,
                                                 const CsvColumns& columns, bool temp) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) {
    if (errno == EEXIST)
      return InvalidInput(path + " exists: continue it with --resume, or choose another -o");
    return IoError(path + ": " + std::strerror(errno));
  }
  std::unique_ptr<RunLog> log(new RunLog());
  log->path_ = path;
  log->fd_ = fd;
  log->positions_ = id.positions;
  log->temp_ = temp;
  const std::string head = LogHeaderLine(id) + "\n" + LogColumnLine(columns, temp) + "\n";
  if (Status s = WriteAll(fd, head, path); !s.ok()) return s;
  ::fsync(fd);
  SyncFolder(path);
  return log;
}

Expected<std::unique_ptr<RunLog>> RunLog::Resume(const std::string& path, const RunIdentity& id,
                                                 const CsvColumns& columns, int* completed) {
  auto text = ReadWholeFile(path);
  if (!text.ok()) return text.status();
  const std::string& t = *text;
  size_t eol = t.find('\n');
  const std::string first = t.substr(0, eol);
  if (first.rfind(kMagic, 0) != 0)
    return InvalidInput(path + ":1: not a log of abical run (no '" + std::string(kMagic) +
                        "' line)");
  if (first != LogHeaderLine(id)) {
    const bool config = first.find("config_sha256=" + id.config_sha256) == std::string::npos;
    return InvalidInput(path + ":1: the log was made with another " +
                        std::string(config ? "config" : "plan") +
                        " (its header: " + Printable(first.substr(sizeof(kMagic))) +
                        "...); resume it with the config that made it");
  }
  if (eol == std::string::npos) return InvalidInput(path + ": no column line after the header");
  const size_t cols_end = t.find('\n', eol + 1);
  if (cols_end == std::string::npos) return InvalidInput(path + ":2: the column line is torn");
  const std::string cols = t.substr(eol + 1, cols_end - eol - 1);
  if (cols != LogColumnLine(columns, true) && cols != LogColumnLine(columns, false))
    return InvalidInput(path +
                        ":2: the columns are not those abical run writes with this config (" +
                        LogColumnLine(columns, true) + ")");
  size_t keep = cols_end + 1;
  int done = 0;
  long line_no = 2;
  for (size_t pos = keep; pos < t.size();) {
    const size_t end = t.find('\n', pos);
    if (end == std::string::npos) break;  // a torn last line
    ++line_no;
    const std::string line = t.substr(pos, end - pos);
    pos = end + 1;
    if (line.rfind("# hold ", 0) != 0) continue;
    int k = 0, n = 0;
    if (std::sscanf(line.c_str(), "# hold %d of %d complete", &k, &n) != 2 || n != id.positions ||
        k != done + 1)
      return InvalidInput(path + ":" + std::to_string(line_no) + ": hold line '" + Printable(line) +
                          "' out of order (expected hold " + std::to_string(done + 1) + " of " +
                          std::to_string(id.positions) + ")");
    done = k;
    keep = pos;
  }
  const int fd = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd < 0) return IoError(path + ": " + std::strerror(errno));
  if (keep < t.size() && ::ftruncate(fd, static_cast<off_t>(keep)) != 0) {
    const Status s = IoError(path + ": truncate: " + std::strerror(errno));
    ::close(fd);
    return s;
  }
  ::fsync(fd);
  std::unique_ptr<RunLog> log(new RunLog());
  log->path_ = path;
  log->fd_ = fd;
  log->positions_ = id.positions;
  log->temp_ = cols == LogColumnLine(columns, true);
  *completed = done;
  return log;
}

Status RunLog::AppendHold(int position, const std::vector<LogRow>& rows) {
  std::string s;
  s.reserve(rows.size() * 120 + 64);
  for (const LogRow& r : rows) {
    s += std::to_string(r.position) + "," + Num(r.tilt_deg, "%.10g") + "," +
         Num(r.rotary_deg, "%.10g") + "," + Num(r.time_s, "%.6f");
    for (double v : r.v) s += "," + FormatDouble(v);
    if (temp_) s += "," + (r.has_temp ? Num(r.temp_c, "%.6g") : std::string("nan"));
    s += "," + (r.has_table ? Num(r.table_tilt_deg, "%.10g") : std::string("nan"));
    s += "," + (r.has_table ? Num(r.table_rotary_deg, "%.10g") : std::string("nan"));
    s += "\n";
  }
  s += "# hold " + std::to_string(position) + " of " + std::to_string(positions_) +
       " complete: " + std::to_string(rows.size()) + " samples\n";
  if (Status w = WriteAll(fd_, s, path_); !w.ok()) return w;
  if (::fsync(fd_) != 0) return IoError(path_ + ": fsync: " + std::strerror(errno));
  return Status::Ok();
}

}  // namespace abical::lab
