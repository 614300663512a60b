// Any supported input file into the positions a fit uses ("observations"):
//   - a positions CSV (a `position` column; dataset.h): positions from its angles;
//   - a continuous turntable log (no position column): its static intervals
//     (static_detect.h) matched in order to the scheme `scheme` names;
//   - a handheld tumble log (orientation unknown), CSV (with or without
//     time_s: without it, static.rate_hz from sensor.rate_hz or --rate) or
//     imu_tk `t x y z` text: every still interval is a position of unknown
//     orientation, for the gravity-norm fit (gravity_fit.h);
//   - a pre-segmented tumble log (orientation unknown, a `position` column,
//     vx, vy, vz or ax, ay, az; tilt_deg, rotary_deg ignored): each position
//     is one interval of unknown orientation, in order of first appearance,
//     its mean_var by batch means over blocks of 10 consecutive rows.
// calibrate.h turns observations into a calibration.
#ifndef ABICAL_INGEST_H_
#define ABICAL_INGEST_H_

#include <string>
#include <vector>

#include "abical/dataset.h"
#include "abical/scheme.h"
#include "abical/static_detect.h"
#include "abical/status.h"

namespace abical {

// How to read an input file. Config keys `ingest.orientation`,
// `ingest.format` and `static.*` (docs/formats.md); `scheme` and `tilt_deg`
// are the config's plan.scheme and plan.tilt_deg (copied by the loader).
struct IngestOptions {
  std::string orientation = "known";  // known (a turntable log) | unknown (a handheld tumble)
  std::string format = "auto";        // orientation unknown: auto | csv | imu_tk (t x y z text)
  std::string scheme = "eight";       // continuous log: eight | twelve | path to a scheme YAML
  double tilt_deg = kOptimalTiltDeg;  // theta1 of the eight scheme
  StaticDetectOptions static_detect;  // continuous and tumble logs: finding the static intervals
  // Averaged rows with columns sx, sy, sz: their sigma is of the row's mean
  // ("mean") or of one of its n samples ("sample", column n); "" refuses
  // such a file until it is said (dataset.h, ApplyRowSigma).
  std::string row_sigma;
  // The user's names for the CSV columns (config columns:, --columns) and
  // the output unit a header's "[unit]" is checked against (csv.h).
  CsvColumns columns;

  // Every bad field, one line each, named by its config key.
  Status Validate() const;
};

enum class InputKind {
  kPositions,      // a positions CSV
  kContinuousLog,  // a turntable log matched to a scheme
  kTumbleLog,      // orientations unknown
};

// What a fit needs from an input, and what a person or the result file is
// told about how it was read.
struct Observations {
  InputKind kind = InputKind::kPositions;
  Dataset data;   // per-position statistics; data.notes: for people
  Scheme scheme;  // logs: the scheme matched (a tumble: the intervals' directions)
  // Logs: per position, in data order, then the rejected still runs
  // (position -1, `rejected` set); empty for a positions CSV.
  std::vector<StaticInterval> intervals;
  std::string format;  // tumble logs: csv | imu_tk, as read

  bool OrientationKnown() const { return kind != InputKind::kTumbleLog; }
};

// Reads `path` as `options` say: orientation unknown is a tumble log;
// otherwise a CSV with a position column is a positions CSV and one without
// is a continuous log. Errors name the file (and line, column).
Expected<Observations> LoadObservations(const std::string& path, const IngestOptions& options);

}  // namespace abical

#endif  // ABICAL_INGEST_H_
