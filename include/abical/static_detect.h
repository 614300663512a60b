// Continuous logs into positions: find the intervals where the table (or a
// hand) held the triad still, match them in order to a scheme's positions,
// and average each one.
//
// The log (columns vx, vy, vz, with the aliases ax, ay, az or acc_x, acc_y,
// acc_z; optional time_s and temp_c; no position column) is cut into
// consecutive windows of `window_s`. Without a time column the time is the
// sample index over `rate_hz`. An interval grows window by window while the
// next window agrees with it against the interval's OWN noise (robust local
// scale, not one threshold for the log): on every axis the window's variance
// is within a factor `threshold_factor` (either way) of the interval's pooled
// within-window variance s2, and its mean differs from the previous window's
// and from the interval's by at most `jump_factor` standard errors of s2. A
// window that fails starts the next interval, so holds that follow each other
// with no motion between them are split at the jump in the mean. An interval
// lasting at least `min_dwell_s` is a candidate, unless it is shorter than
// `min_dwell_fraction` of the log's typical hold (the duration-weighted median
// of the candidates: a moving hand's pauses); a candidate whose noise is
// more than `max_noise_ratio` times the `noise_quantile` quantile of all
// candidates' noise is rejected (vibration, not a hold). `settle_s` (default 0:
// the windows' own tests find the settling) is cut at each end before
// averaging. Every rejected candidate is kept with its reason and line range.
//
// Time: non-decreasing; repeated stamps (a coarse clock) are accepted and
// grouped (the samples keep their stamps: a window ends at its first stamp
// window_s after its start). A step longer than `max_gap_factor` times the
// median step is a gap: it is reported with its lines and ends any interval.
//
// Memory: the current window, one summary per window of the open interval and
// one summary per interval: independent of the length of the log.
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
  double window_s = 0.2;        // variance window; at least min_window_samples samples
  int min_window_samples = 10;  // fewer samples make the variance too noisy to judge
  double threshold_factor =
      10.0;                   // window variance vs the interval's: within this factor either way
  double jump_factor = 10.0;  // window means agree to this many standard errors
  double min_dwell_s = 0.3;   // shorter still runs are motion pauses or vibration nulls
  double min_dwell_fraction = 0.2;  // ... as are runs shorter than this x the log's typical hold
  double settle_s = 0.0;            // extra cut at each end (the window tests already cut motion)
  double noise_quantile = 0.5;      // of the candidates' noise: the log's reference still noise
  double max_noise_ratio = 10.0;    // candidates noisier than this times the reference: rejected
  double max_gap_factor = 5.0;      // a time step above this times the median step is a gap
  double rate_hz = 0.0;             // sample rate for a log with no time column (0: none given)
  double max_direction_error_deg = 15.0;  // interval output vs its position's gravity direction
  int max_intervals = 100000;             // more candidate intervals: not a calibration log
  // DetectStaticIntervals (a tumble log, no commanded angles) refuses fewer
  // distinct orientations: the gravity-norm fit needs 9. One for a log that
  // is only searched for its still stretches (abical noise --longest-still).
  int min_orientations = 9;

  // Every bad field, one line each, named by its config key (`static.min_dwell_s`...).
  Status Validate() const;
};

// One static interval: where it was found and the part that was averaged.
struct StaticInterval {
  int position = -1;                                    // index into the scheme, -1 if unmatched
  double detected_start_s = 0.0, detected_end_s = 0.0;  // quiet run
  double used_start_s = 0.0, used_end_s = 0.0;          // after the settling cut
  long first_line = 0, last_line = 0;                   // of the used samples
  long count = 0;                                       // used samples
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Vector3d stddev = Eigen::Vector3d::Zero();
  Eigen::Vector3d mean_var =
      Eigen::Vector3d::Zero();       // variance of `mean` by batch means (0: unknown)
  double direction_error_deg = 0.0;  // angle between the mean output and the ideal f_b
  // Empty for a used interval. A rejected candidate (position -1) says why,
  // e.g. "shorter than static.min_dwell_s (0.42 s < 0.50 s)"; its times and
  // lines are those of the whole still run.
  std::string rejected;
};

struct StaticDetection {
  Dataset data;  // one position per scheme position, labels "1".."n"
  // Per position, in scheme order; then every rejected candidate (position
  // -1, `rejected` set), in time order.
  std::vector<StaticInterval> intervals;
  Eigen::Vector3d noise_sigma = Eigen::Vector3d::Zero();  // per-sample, from the noise level
  Eigen::Vector3d threshold_var =
      Eigen::Vector3d::Zero();         // noise limit: max_noise_ratio^2 x reference
  long gaps = 0, repeated_stamps = 0;  // time steps above the gap limit; rows with a repeated stamp
};

// Reads a continuous log and returns the positions of `scheme`. Refuses, with
// the number of intervals found, their times and the positions missing or
// out of order, when the log does not fit the scheme.
// `columns`: the user's column names and output unit (csv.h).
Expected<StaticDetection> DetectStaticCsv(const std::string& path, const Scheme& scheme,
                                          const StaticDetectOptions& options,
                                          const CsvColumns& columns = {});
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
// The continuous CSV columns (vx, vy, vz or their aliases, optional time_s and
// temp_c) as a ContinuousReadFn; time NaN in a row when there is no time_s.
ContinuousReadFn ContinuousCsvReader(const std::string& path, const CsvColumns& columns = {});
// The CSV spec of those columns (vx, vy, vz required, aliases ax, ay, az and
// acc_x, acc_y, acc_z; time_s and temp_c optional, in that order).
CsvSpec ContinuousCsvSpec();

// Whether the CSV's header row names a `position` column, by that name or
// the one `columns` maps to it (reads only up to the header).
Expected<bool> CsvHasPositionColumn(const std::string& path, const CsvColumns& columns = {});

// "position 3 (tilt 35.26, rotary 180): 41.20-59.80 s, 18600 samples" for people.
std::string DescribeInterval(const StaticInterval& interval, const Scheme& scheme);
// The rejected candidates of `intervals` for stderr: a count per reason and
// the first few with their lines ("" when none was rejected).
std::string SummariseRejected(const std::vector<StaticInterval>& intervals);
// The `static_intervals:` YAML block appended to a result file, then a
// `rejected_intervals:` block of the rejected candidates.
std::string StaticIntervalsToYaml(const std::vector<StaticInterval>& intervals,
                                  const Scheme& scheme);

}  // namespace abical

#endif  // ABICAL_STATIC_DETECT_H_
