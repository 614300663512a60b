// Continuous logs into positions: find the intervals where the table stood
// still, match them in order to a scheme's positions, and average each one.
//
// The log (columns time_s, vx, vy, vz, optional temp_c; no position column)
// is cut into consecutive windows of `window_s`. A window is quiet when, on
// every axis, its sample variance is at most `threshold_factor` times the
// noise level q_i, the `noise_quantile` quantile of all window variances seen
// so far (a fixed log-spaced histogram: the threshold comes from the data, in
// bounded memory), and its mean differs from the previous window's by at most
// `jump_factor` standard errors. A run of quiet windows lasting at least
// `min_dwell_s` is a static interval; `settle_s` is cut at each end before
// averaging. One pass, memory independent of the number of samples: only the
// current window, the last `settle_s` of window summaries and one summary per
// interval are kept.
//
// Matching is in order, one interval per scheme position. The order check
// compares each interval's mean output direction with the ideal specific
// force of its position (docs/model.md): it assumes positive scales and biases and
// misalignments small against the scale, as for any triad worth calibrating.
#ifndef ABICAL_STATIC_DETECT_H_
#define ABICAL_STATIC_DETECT_H_

#include <functional>
#include <string>
#include <vector>

#include "abical/csv.h"
#include "abical/dataset.h"
#include "abical/scheme.h"
#include "abical/status.h"

namespace abical {

struct StaticDetectOptions {
  double window_s = 0.2;            // variance window; at least min_window_samples samples
  int min_window_samples = 10;      // fewer samples make the variance too noisy to judge
  double noise_quantile = 0.1;      // of window variances: the noise level, if >= 10% of the log is static
  double threshold_factor = 10.0;   // quiet when var <= factor * q: false alarms < 1e-12 per window
  double jump_factor = 10.0;        // quiet windows of one interval agree on the mean to this many std errors
  double min_dwell_s = 3.0;         // shorter quiet runs are table motion pauses or vibration nulls
  double settle_s = 0.5;            // cut at each end: overshoot and ramp tails
  double max_direction_error_deg = 15.0;  // interval output vs its position's gravity direction
  int max_intervals = 100000;       // more candidate intervals: not a calibration log

  // Every bad field, one line each, named by its config key (`static.min_dwell_s`...).
  Status Validate() const;
};

// One static interval: where it was found and the part that was averaged.
struct StaticInterval {
  int position = -1;                // index into the scheme, -1 if unmatched
  double detected_start_s = 0.0, detected_end_s = 0.0;  // quiet run
  double used_start_s = 0.0, used_end_s = 0.0;          // after the settling cut
  long first_line = 0, last_line = 0;                   // of the used samples
  long count = 0;                                       // used samples
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Vector3d stddev = Eigen::Vector3d::Zero();
  double direction_error_deg = 0.0;  // angle between the mean output and the ideal f_b
};

struct StaticDetection {
  Dataset data;                           // one position per scheme position, labels "1".."n"
  std::vector<StaticInterval> intervals;  // per position, in scheme order
  Eigen::Vector3d noise_sigma = Eigen::Vector3d::Zero();  // per-sample, from the noise level
  Eigen::Vector3d threshold_var = Eigen::Vector3d::Zero();  // window variance threshold per axis
};

// Reads a continuous log and returns the positions of `scheme`. Refuses, with
// the number of intervals found, their times and the positions missing or
// out of order, when the log does not fit the scheme.
Expected<StaticDetection> DetectStaticCsv(const std::string& path, const Scheme& scheme,
                                          const StaticDetectOptions& options);
Expected<StaticDetection> DetectStaticText(const std::string& text, const std::string& source,
                                           const Scheme& scheme,
                                           const StaticDetectOptions& options);

// Every static interval of a log with no scheme to match (a handheld tumble):
// each interval becomes its own position, in time order, its (tilt, rotary)
// the direction of its mean output (nominal model), `*scheme` those
// positions. `read` feeds rows of (time_s, vx, vy, vz, temp_c or NaN), as
// ReadCsvFile does for the continuous CSV columns.
using ContinuousReadFn = std::function<Status(const CsvRowFn&, CsvHeaderInfo*)>;
Expected<StaticDetection> DetectStaticIntervals(const std::string& source,
                                                const StaticDetectOptions& options,
                                                const ContinuousReadFn& read, Scheme* scheme);
// The continuous CSV columns (time_s, vx, vy, vz, optional temp_c) as a ContinuousReadFn.
ContinuousReadFn ContinuousCsvReader(const std::string& path);

// Whether the CSV's header row names a `position` column (reads only up to
// the header).
Expected<bool> CsvHasPositionColumn(const std::string& path);

// "position 3 (tilt 35.26, rotary 180): 41.20-59.80 s, 18600 samples" for people.
std::string DescribeInterval(const StaticInterval& interval, const Scheme& scheme);
// The `static_intervals:` YAML block appended to a result file.
std::string StaticIntervalsToYaml(const std::vector<StaticInterval>& intervals,
                                  const Scheme& scheme);

}  // namespace abical

#endif  // ABICAL_STATIC_DETECT_H_
