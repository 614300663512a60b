#include "abical/ingest.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

#include "abical/csv.h"
#include "abical/model.h"
#include "internal/gravity_fit.h"
#include "internal/io_util.h"

namespace abical {
namespace {

// Samples per block of a pre-segmented position, for its batch means.
constexpr long kSegmentBlock = 10;

// One position of a pre-segmented log, accumulated row by row.
struct SegmentAccumulator {
  std::string label;
  RunningStats stats;
  std::vector<SampleBlock> blocks;
  SampleBlock open;
  double temp_sum = 0.0, temp_min = INFINITY, temp_max = -INFINITY;
  long temp_n = 0;
  double t0 = NAN, t1 = NAN;
  long line0 = 0, line1 = 0;

  void Add(long line, double t, const Eigen::Vector3d& v, double temp) {
    if (stats.count == 0) {
      line0 = line;
      t0 = t;
    }
    line1 = line;
    t1 = t;
    stats.Add(v);
    open.mean = (open.mean * static_cast<double>(open.n) + v) / static_cast<double>(open.n + 1);
    if (++open.n == kSegmentBlock) EndBlock();
    if (!std::isnan(temp)) {
      temp_sum += temp;
      ++temp_n;
      temp_min = std::min(temp_min, temp);
      temp_max = std::max(temp_max, temp);
    }
  }
  // Blocks are consecutive rows of this position: one ends at a label change.
  void EndBlock() {
    if (open.n > 0) blocks.push_back(open);
    open = SampleBlock();
  }
};

// A CSV with a position column and no known orientations: each position is
// one still interval of unknown orientation (gravity-norm fit). tilt_deg and
// rotary_deg, when present, are ignored.
Expected<Observations> LoadSegmentedLog(const std::string& path) {
  CsvSpec spec = ContinuousCsvSpec();
  spec.text_column = "position";
  spec.text_required = true;
  std::vector<SegmentAccumulator> segs;
  std::map<std::string, size_t, std::less<>> index;
  size_t current = SIZE_MAX;
  CsvHeaderInfo header;
  Status s = ReadCsvFile(
      path, spec,
      [&](const CsvRow& r) {
        auto it = index.find(r.text);
        if (it == index.end()) {
          it = index.emplace(std::string(r.text), segs.size()).first;
          segs.emplace_back();
          segs.back().label = std::string(r.text);
        }
        if (current != SIZE_MAX && current != it->second) segs[current].EndBlock();
        current = it->second;
        segs[current].Add(r.line, r.values[3],
                          Eigen::Vector3d(r.values[0], r.values[1], r.values[2]), r.values[4]);
        return Status::Ok();
      },
      &header);
  if (!s.ok()) return s;
  Observations obs;
  obs.kind = InputKind::kTumbleLog;
  obs.format = "csv";
  obs.scheme.name = "tumble";
  obs.data.source = path;
  obs.data.notes = header.notes;
  for (size_t k = 0; k < segs.size(); ++k) {
    SegmentAccumulator& a = segs[k];
    a.EndBlock();
    PositionData p;
    p.label = a.label;
    p.count = a.stats.count;
    p.mean = a.stats.mean;
    p.stddev = a.stats.Stddev();
    p.mean_var = BatchMeansVariance(a.blocks);
    p.temp_mean_c = a.temp_n > 0 ? a.temp_sum / static_cast<double>(a.temp_n) : NAN;
    p.temp_min_c = a.temp_n > 0 ? a.temp_min : NAN;
    p.temp_max_c = a.temp_n > 0 ? a.temp_max : NAN;
    p.time_first_s = a.t0;
    p.time_last_s = a.t1;
    p.first_line = a.line0;
    p.last_line = a.line1;
    // The apparent direction, as for a detected tumble interval.
    const Eigen::Vector3d d = p.mean.normalized();
    obs.scheme.positions.push_back({-std::asin(std::clamp(d.z(), -1.0, 1.0)) / kDegToRad,
                                    std::atan2(d.x(), d.y()) / kDegToRad});
    StaticInterval iv;
    iv.position = static_cast<int>(k);
    iv.detected_start_s = iv.used_start_s = std::isnan(a.t0) ? 0.0 : a.t0;
    iv.detected_end_s = iv.used_end_s = std::isnan(a.t1) ? 0.0 : a.t1;
    iv.first_line = a.line0;
    iv.last_line = a.line1;
    iv.count = p.count;
    iv.mean = p.mean;
    iv.stddev = p.stddev;
    iv.mean_var = p.mean_var;
    obs.intervals.push_back(iv);
    obs.data.positions.push_back(p);
    obs.data.total_samples += p.count;
  }
  obs.data.notes.push_back(path +
                           ": pre-segmented log (a position column, orientations "
                           "unknown): " +
                           std::to_string(segs.size()) + " positions, " +
                           std::to_string(obs.data.total_samples) + " samples");
  return obs;
}

}  // namespace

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
  if (options.orientation == "unknown" && *has_position) return LoadSegmentedLog(path);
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
