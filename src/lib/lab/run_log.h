// LOG.csv of abical run: a header comment naming the config's and the plan's
// SHA-256, the column line, then each complete hold's rows followed by a
// "# hold K of N complete" line; written with one append, fflush and fsync
// per hold, so that after any crash the file ends in a complete hold or in a
// torn tail that --resume cuts off.
#ifndef ABICAL_LAB_RUN_LOG_H_
#define ABICAL_LAB_RUN_LOG_H_

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "abical/ingest.h"
#include "abical/status.h"

namespace abical::lab {

// What identifies a run: a log resumes only with the same both.
struct RunIdentity {
  std::string config_sha256;
  std::string plan_sha256;  // of the positions in run order, as text
  int positions = 0;
};

// One sample row.
struct LogRow {
  int position = 0;                         // 1-based, plan order
  double tilt_deg = 0.0, rotary_deg = 0.0;  // commanded
  double time_s = 0.0;
  double v[3] = {0.0, 0.0, 0.0};
  double temp_c = 0.0;
  bool has_temp = false;
  double table_tilt_deg = 0.0, table_rotary_deg = 0.0;
  bool has_table = false;
};

class RunLog {
 public:
  ~RunLog();
  // A new log (refused when `path` exists): header and column line, synced.
  static Expected<std::unique_ptr<RunLog>> Create(const std::string& path, const RunIdentity& id,
                                                  const CsvColumns& columns, bool temp);
  // An existing log of the same identity: the holds it completed (1..k in
  // order); the torn tail after the last complete hold is cut off (truncate
  // + fsync) so that appends continue it.
  static Expected<std::unique_ptr<RunLog>> Resume(const std::string& path, const RunIdentity& id,
                                                  const CsvColumns& columns, int* completed);
  // A hold's rows and its completion line, appended, flushed, fsync'd.
  Status AppendHold(int position, const std::vector<LogRow>& rows);
  bool temp() const { return temp_; }

 private:
  RunLog() = default;
  std::string path_;
  int fd_ = -1;
  int positions_ = 0;
  bool temp_ = true;
};

std::string LogHeaderLine(const RunIdentity& id);
// The column line: position, tilt_deg, rotary_deg, time_s, vx, vy, vz,
// [temp_c,] table_tilt_deg, table_rotary_deg, each under the header name the
// config's columns: map gives it (so that calibrate with that config reads it).
std::string LogColumnLine(const CsvColumns& columns, bool temp);

}  // namespace abical::lab

#endif  // ABICAL_LAB_RUN_LOG_H_
