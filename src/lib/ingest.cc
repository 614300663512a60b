#include "abical/ingest.h"

#include <utility>

#include "abical/gravity_fit.h"
#include "abical/io_util.h"

namespace abical {

Status IngestOptions::Validate() const {
  std::vector<std::string> e;
  if (orientation != "known" && orientation != "unknown")
    e.push_back("ingest.orientation must be known or unknown, not '" + orientation + "'");
  if (format != "auto" && format != "csv" && format != "imu_tk")
    e.push_back("ingest.format must be auto, csv or imu_tk, not '" + format + "'");
  if (Status s = static_detect.Validate(); !s.ok()) e.push_back(s.message());
  if (!e.empty()) return InvalidInput(JoinLines(e));
  return Status::Ok();
}

Expected<Observations> LoadObservations(const std::string& path, const IngestOptions& options) {
  if (Status s = options.Validate(); !s.ok()) return s;
  // Read before the kind is chosen, so that a missing file is one message
  // whatever the options.
  auto has_position = CsvHasPositionColumn(path);
  if (!has_position.ok()) return has_position.status();
  Observations obs;
  if (options.orientation == "unknown") {
    auto log = DetectTumbleLog(path, options.format, options.static_detect);
    if (!log.ok()) return log.status();
    obs.kind = InputKind::kTumbleLog;
    obs.scheme = std::move(log->scheme);
    obs.intervals = std::move(log->detection.intervals);
    obs.data = std::move(log->detection.data);
    obs.format = log->format;
    return obs;
  }
  if (*has_position) {
    auto data = ReadDatasetCsv(path);
    if (!data.ok()) return data.status();
    obs.kind = InputKind::kPositions;
    obs.data = std::move(*data);
    return obs;
  }
  auto scheme = ResolveScheme(options.scheme, options.tilt_deg);
  if (!scheme.ok()) return scheme.status();
  auto detected = DetectStaticCsv(path, *scheme, options.static_detect);
  if (!detected.ok()) return detected.status();
  obs.kind = InputKind::kContinuousLog;
  obs.scheme = std::move(*scheme);
  obs.intervals = std::move(detected->intervals);
  obs.data = std::move(detected->data);
  return obs;
}

}  // namespace abical
