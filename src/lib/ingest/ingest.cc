#include "abical/ingest.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

#include "abical/model.h"
#include "abical/options.h"
#include "ingest/dataset_read.h"
#include "ingest/tumble_log.h"
#include "util/io_util.h"

namespace abical {
namespace {

// A CSV with a position column and no known orientations: each position is
// one still interval of unknown orientation (gravity-norm fit). tilt_deg and
// rotary_deg, when present, are ignored.
Expected<Observations> LoadSegmentedLog(const std::string& path, const std::string& row_sigma,
                                        const CsvColumns& columns) {
  auto data = ReadPositionsCsv(path, PositionAngles::kIgnored, columns);
  if (!data.ok()) return data.status();
  if (Status s = ApplyRowSigma(row_sigma, &*data); !s.ok()) return s;
  Observations obs;
  obs.kind = InputKind::kTumbleLog;
  obs.format = "csv";
  obs.scheme.name = "tumble";
  obs.data = std::move(*data);
  for (size_t k = 0; k < obs.data.positions.size(); ++k) {
    const PositionData& p = obs.data.positions[k];
    // The apparent direction, as for a detected tumble interval.
    const Eigen::Vector3d d = p.mean.normalized();
    obs.scheme.positions.push_back({-std::asin(std::clamp(d.z(), -1.0, 1.0)) / kDegToRad,
                                    std::atan2(d.x(), d.y()) / kDegToRad});
    StaticInterval iv;
    iv.position = static_cast<int>(k);
    iv.detected_start_s = iv.used_start_s = std::isnan(p.time_first_s) ? 0.0 : p.time_first_s;
    iv.detected_end_s = iv.used_end_s = std::isnan(p.time_last_s) ? 0.0 : p.time_last_s;
    iv.first_line = p.first_line;
    iv.last_line = p.last_line;
    iv.count = p.count;
    iv.mean = p.mean;
    iv.stddev = p.stddev;
    iv.mean_var = p.mean_var;
    obs.intervals.push_back(iv);
  }
  obs.data.notes.push_back(path +
                           ": pre-segmented log (a position column, orientations "
                           "unknown): " +
                           std::to_string(obs.data.positions.size()) + " positions, " +
                           std::to_string(obs.data.total_samples) + " samples");
  return obs;
}

}  // namespace

Status IngestOptions::Validate() const {
  std::vector<std::string> e;
  if (!choices::IsOneOf(orientation, choices::kOrientation))
    e.push_back("ingest.orientation must be " + choices::OrList(choices::kOrientation) + ", not '" +
                orientation + "'");
  if (!choices::IsOneOf(format, choices::kLogFormat))
    e.push_back("ingest.format must be " + choices::OrList(choices::kLogFormat) + ", not '" +
                format + "'");
  if (!row_sigma.empty() && !choices::IsOneOf(row_sigma, choices::kRowSigma))
    e.push_back("ingest.row_sigma must be " + choices::OrList(choices::kRowSigma) + ", not '" +
                row_sigma + "'");
  if (Status s = static_detect.Validate(); !s.ok()) e.push_back(s.message());
  if (Status s = ValidateColumnMap(columns.map, columns.origin); !s.ok()) e.push_back(s.message());
  if (!e.empty()) return InvalidInput(JoinLines(e));
  return Status::Ok();
}

Expected<Observations> LoadObservations(const std::string& path, const IngestOptions& options) {
  if (Status s = options.Validate(); !s.ok()) return s;
  // Read before the kind is chosen, so that a missing file is one message
  // whatever the options.
  auto has_position = CsvHasPositionColumn(path, options.columns);
  if (!has_position.ok()) return has_position.status();
  Observations obs;
  if (options.orientation == "unknown" && *has_position)
    return LoadSegmentedLog(path, options.row_sigma, options.columns);
  if (options.orientation == "unknown") {
    auto log = DetectTumbleLog(path, options.format, options.static_detect, options.columns);
    if (!log.ok()) return log.status();
    obs.kind = InputKind::kTumbleLog;
    obs.scheme = std::move(log->scheme);
    obs.intervals = std::move(log->detection.intervals);
    obs.data = std::move(log->detection.data);
    obs.format = log->format;
    return obs;
  }
  if (*has_position) {
    auto data = ReadDatasetCsv(path, options.columns);
    if (!data.ok()) return data.status();
    if (Status s = ApplyRowSigma(options.row_sigma, &*data); !s.ok()) return s;
    obs.kind = InputKind::kPositions;
    obs.data = std::move(*data);
    return obs;
  }
  auto scheme = ResolveScheme(options.scheme, options.tilt_deg);
  if (!scheme.ok()) return scheme.status();
  auto detected = DetectStaticCsv(path, *scheme, options.static_detect, options.columns);
  if (!detected.ok()) return detected.status();
  obs.kind = InputKind::kContinuousLog;
  obs.scheme = std::move(*scheme);
  obs.intervals = std::move(detected->intervals);
  obs.data = std::move(detected->data);
  return obs;
}

}  // namespace abical
