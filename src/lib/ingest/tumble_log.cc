// The readers of a handheld tumble log (ingest/tumble_log.h).
#include "ingest/tumble_log.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <utility>

#include "util/io_util.h"

namespace abical {

Status ReadImuTkText(const std::string& path, const CsvRowFn& on_row) {
  auto opened = OpenInputFile(path);
  if (!opened.ok()) return opened.status();
  FilePtr f = std::move(*opened);
  std::string line;
  long line_no = 0;
  double values[5];
  values[4] = NAN;  // no temperature column
  bool eof = false;
  while (!eof) {
    line.clear();
    int ch;
    while ((ch = std::fgetc(f.get())) != EOF && ch != '\n') line += static_cast<char>(ch);
    eof = ch == EOF;
    if (eof && line.empty()) break;
    ++line_no;
    size_t pos = 0;
    int field = 0;
    const auto is_space = [](char c) { return c == ' ' || c == '\t' || c == '\r'; };
    while (pos < line.size() && is_space(line[pos])) ++pos;
    if (pos == line.size() || line[pos] == '#') continue;
    while (pos < line.size()) {
      const size_t begin = pos;
      while (pos < line.size() && !is_space(line[pos])) ++pos;
      const std::string token = line.substr(begin, pos - begin);
      const std::string where =
          path + ":" + std::to_string(line_no) + ":" + std::to_string(begin + 1) + ": ";
      if (field >= 4) {
        return InvalidInput(where + "more than 4 fields; an imu_tk log has `t x y z` per line");
      }
      char* end = nullptr;
      errno = 0;
      const double v = std::strtod(token.c_str(), &end);
      if (end != token.c_str() + token.size() || errno == ERANGE || !std::isfinite(v)) {
        return InvalidInput(where + "field " + std::to_string(field + 1) + " ('" + "txyz"[field] +
                            "') is '" + Printable(token) + "', not a finite number");
      }
      values[field++] = v;
      while (pos < line.size() && is_space(line[pos])) ++pos;
    }
    if (field != 4) {
      return InvalidInput(path + ":" + std::to_string(line_no) + ": " + std::to_string(field) +
                          " fields; an imu_tk log has `t x y z` per line");
    }
    CsvRow row;
    row.line = line_no;
    row.values = values;
    Status s = on_row(row);
    if (!s.ok()) return s;
  }
  if (std::ferror(f.get())) return IoError(path + ": read error");
  return Status::Ok();
}

Expected<std::string> SniffLogFormat(const std::string& path) {
  auto opened = OpenInputFile(path);
  if (!opened.ok()) return opened.status();
  FilePtr f = std::move(*opened);
  std::string line;
  for (int c = 0; (c = std::fgetc(f.get())) != EOF;) {
    if (c != '\n') {
      if (line.size() < (1u << 16)) line += static_cast<char>(c);
      continue;
    }
    const size_t b = line.find_first_not_of(" \t\r");
    if (b != std::string::npos && line[b] != '#') break;
    line.clear();
  }
  // A CSV (',' or ';' separated; an imu_tk log is `t x y z`, blank separated).
  return std::string(line.find_first_of(",;") != std::string::npos ? "csv" : "imu_tk");
}

Expected<TumbleLog> DetectTumbleLog(const std::string& path, const std::string& format,
                                    const StaticDetectOptions& options, const CsvColumns& columns) {
  TumbleLog out;
  out.format = format;
  if (format == "auto") {
    auto sniffed = SniffLogFormat(path);
    if (!sniffed.ok()) return sniffed.status();
    out.format = *sniffed;
  }
  ContinuousReadFn read;
  if (out.format == "csv") {
    read = ContinuousCsvReader(path, columns);
  } else if (out.format == "imu_tk") {
    read = [path](const CsvRowFn& fn, CsvHeaderInfo*) { return ReadImuTkText(path, fn); };
  } else {
    return InvalidInput("unknown log format '" + format + "' (expected auto, csv or imu_tk)");
  }
  auto det = DetectStaticIntervals(path, options, read, &out.scheme);
  if (!det.ok()) return det.status();
  out.detection = std::move(*det);
  return out;
}

}  // namespace abical
