// The readers of a handheld tumble log (model gravity_norm's input): imu_tk's
// `t x y z` text, the format sniffer, and the still-interval detection of a
// whole log. Ingest code; no estimator (internal: not installed).
#ifndef ABICAL_INGEST_TUMBLE_LOG_H_
#define ABICAL_INGEST_TUMBLE_LOG_H_

#include <string>

#include "abical/ingest.h"
#include "abical/model.h"
#include "abical/status.h"

namespace abical {

// imu_tk's plain text logs: `t x y z` per line, whitespace separated, t in
// seconds, x y z raw output; blank lines and '#' comments skipped. Calls
// `on_row` with values (time_s, vx, vy, vz, NaN): the shape of
// ContinuousCsvReader, so DetectStaticIntervals reads either.
Status ReadImuTkText(const std::string& path, const CsvRowFn& on_row);

// "csv" when the first data line has a comma, "imu_tk" otherwise.
Expected<std::string> SniffLogFormat(const std::string& path);

// A handheld tumble log's still intervals (static_detect.h, no scheme to
// match). `format`: auto | csv (time_s, vx, vy, vz[, temp_c]) | imu_tk.
struct TumbleLog {
  StaticDetection detection;  // data: one position per still interval, in time order
  Scheme scheme;              // the intervals' apparent directions (for StaticIntervalsToYaml)
  std::string format;         // csv | imu_tk, as read
};
Expected<TumbleLog> DetectTumbleLog(const std::string& path, const std::string& format,
                                    const StaticDetectOptions& options,
                                    const CsvColumns& columns = {});

}  // namespace abical

#endif  // ABICAL_INGEST_TUMBLE_LOG_H_
