/// \file
/// Reading inputs: the CSV reader, the per-position statistics of a positions
/// CSV (Dataset), the static intervals of continuous logs, and
/// LoadObservations, which reads any supported input kind.
///
/// The CSV reader streams: one pass, a fixed buffer, no per-line allocation.
/// Handles a UTF-8 BOM, CRLF line ends, blank lines and '#' comment lines.
/// CSV as users have it: the separator is sniffed from the header line (',',
/// ';' or tab: the one the header has most of, ',' on a tie; the data rows use
/// the header's); header names are matched case-insensitively and may carry a
/// unit in brackets ("vx [mA]", "Acc_X [g]"); a column mapping (CsvColumns)
/// reads another tool's names without rewriting the file. The decimal point
/// is always '.': a decimal comma ("1,23" in a ';' file) is never guessed but
/// refused, naming file:line:column.
#ifndef ABICAL_INGEST_H_
#define ABICAL_INGEST_H_

#include <Eigen/Core>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "abical/model.h"
#include "abical/status.h"

namespace abical {

/// A user's names for the columns (--columns vx=acc_x,vy=acc_y,vz=acc_z, or a
/// config's columns: section): the header column named `source` is read as
/// `target`; a column with the target's own name is then not used.
struct CsvColumnMap {
  std::string target;  ///< one of KnownCsvColumns()
  std::string source;  ///< the header's name (case-insensitive, unit in brackets allowed)
};

/// The user's column names (a mapping) and what a reader checks and reports.
struct CsvColumns {
  std::vector<CsvColumnMap> map;     ///< the mapping; default empty (the standard names)
  std::string origin = "--columns";  ///< where the map came from, for messages. Default "--columns"
  /// The unit of vx, vy, vz, sx, sy, sz (the config's sensor.output_unit when
  /// the config says it): a header unit "vx [mA]" that differs is refused.
  /// Empty: a header unit is reported in a note, not checked.
  std::string output_unit;
  /// Bytes read of the file's size, about once per MiB (ReadCsvFile only).
  /// Default empty (none).
  ProgressFn progress;
};

/// Every column name a reader of abical takes (a mapping's targets).
const std::vector<std::string>& KnownCsvColumns();

/// "vx=acc_x,vy=acc_y,vz=acc_z" -> the map. An unknown target, a target or a
/// source named twice, or an entry without '=' is an error naming it.
Expected<std::vector<CsvColumnMap>> ParseColumnMap(const std::string& text,
                                                   const std::string& origin = "--columns");
/// The same checks on a map built elsewhere (a config's columns: section).
Status ValidateColumnMap(const std::vector<CsvColumnMap>& map, const std::string& origin);

/// A header field as matched: lower case, without a trailing "[unit]", which
/// goes to *unit when not null ("Acc_X [g]" -> "acc_x", "g").
std::string NormalizeCsvHeaderName(std::string_view field, std::string* unit = nullptr);
/// The separator a header line uses: ',', ';' or a tab.
char SniffCsvSeparator(std::string_view header_line);
/// The header line's names, normalised (NormalizeCsvHeaderName).
std::vector<std::string> CsvHeaderNames(std::string_view header_line);

/// What ReadCsvFile reads: the columns and how a header may name them.
struct CsvSpec {
  /// Numeric columns that must be present.
  std::vector<std::string> required;
  /// Numeric columns that may be present (value NaN in a row when absent).
  std::vector<std::string> optional;
  /// A text column (e.g. "position"); empty for none. Required when set and
  /// text_required.
  std::string text_column;
  bool text_required = false;  ///< the text column must be present. Default false
  /// Other accepted names of a numeric column: aliases[i] for column i
  /// (required then optional), e.g. {"ax", "acc_x"} for "vx". A header may
  /// name a column once, by any of its names.
  std::vector<std::vector<std::string>> aliases;
  /// The user's names and the output unit (see CsvColumns).
  CsvColumns columns;
  /// Hand the header's other columns to the caller (CsvHeaderInfo::extra_names,
  /// CsvRow::extra) instead of ignoring them: `apply` carries them through.
  /// Default false.
  bool pass_extra = false;
};

/// One data row as ReadCsvFile hands it to the caller (valid during the call).
struct CsvRow {
  long line = 0;                   ///< 1-based line number in the file
  std::string_view text;           ///< the text column's field ("" when absent)
  const double* values = nullptr;  ///< required then optional, in spec order
  /// With CsvSpec::pass_extra: the other columns' fields as written (trimmed,
  /// still quoted when quoted), in header order; valid during the call only.
  const std::string_view* extra = nullptr;
};

/// What the header said (filled by ReadCsvFile before the first row).
struct CsvHeaderInfo {
  std::vector<bool> present;       ///< per spec column (required then optional)
  bool has_text_column = false;    ///< the spec's text column is present
  std::vector<std::string> notes;  ///< e.g. ignored extra columns
  char separator = ',';            ///< as sniffed from the header
  /// With CsvSpec::pass_extra: the other columns' header names as written
  /// (trimmed, unit brackets kept), in header order.
  std::vector<std::string> extra_names;
};

/// What ReadCsvFile calls for each data row; a status that is not OK stops the read.
using CsvRowFn = std::function<Status(const CsvRow&)>;
/// Reads `path` (or, with ParseCsvText, an in-memory text) and calls `on_row`
/// for each data row. Any bad field stops the read with a message naming
/// file:line:column, the column and the text. NaN and Inf are refused.
/// `header` (may be null) receives what the header said.
Status ReadCsvFile(const std::string& path, const CsvSpec& spec, const CsvRowFn& on_row,
                   CsvHeaderInfo* header);
/// ReadCsvFile on an in-memory `text`; messages name `source`.
Status ParseCsvText(std::string_view text, const std::string& source, const CsvSpec& spec,
                    const CsvRowFn& on_row, CsvHeaderInfo* header);

}  // namespace abical

// =============================================================================
/// \file
/// \details Calibration data: per-position statistics of a CSV, computed in one pass.
///
/// CSV columns (any order, header row first): position, tilt_deg, rotary_deg,
/// vx, vy, vz (or ax, ay, az); optional time_s, temp_c; other columns are
/// ignored with a note. Many rows per position (a raw log) or one row per
/// position (averaged). Averaged rows may carry their own sigma per axis in
/// columns sx, sy, sz, and the samples each row averages in a column n; what
/// the sigma is (of the row's mean, or of one sample) is declared, never
/// guessed: ApplyRowSigma.
// =============================================================================
namespace abical {

/// Numerically stable running mean and scatter (Welford), per axis.
struct RunningStats {
  long count = 0;                                  ///< samples added
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();  ///< their mean
  Eigen::Vector3d m2 = Eigen::Vector3d::Zero();    ///< sum of squared deviations

  /// Adds one sample.
  void Add(const Eigen::Vector3d& v) {
    ++count;
    const Eigen::Vector3d d = v - mean;
    mean += d / static_cast<double>(count);
    m2 += d.cwiseProduct(v - mean);
  }
  /// Sample standard deviation (n - 1); zero for a single sample.
  Eigen::Vector3d Stddev() const {
    if (count < 2) return Eigen::Vector3d::Zero();
    return (m2 / static_cast<double>(count - 1)).cwiseSqrt();
  }
};

/// The statistics of one position of a dataset.
struct PositionData {
  std::string label;                                 ///< the CSV's position field
  double tilt_deg = 0.0;                             ///< commanded
  double rotary_deg = 0.0;                           ///< commanded
  long count = 0;                                    ///< samples
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();    ///< output units
  Eigen::Vector3d stddev = Eigen::Vector3d::Zero();  ///< per-sample scatter
  Eigen::Vector3d mean_var =
      Eigen::Vector3d::Zero();  ///< variance of `mean` from the samples' correlation (0: unknown)
  double temp_mean_c = 0.0;     ///< NaN when the CSV has no temp_c
  /// The lowest temp_c of the position's rows, degC ...
  double temp_min_c = 0.0, temp_max_c = 0.0;  ///< ... and the highest (NaN without temp_c)
  /// The first row's time_s, s ...
  double time_first_s = 0.0, time_last_s = 0.0;  ///< ... and the last row's (NaN without time_s)
  /// The position's first line in the file ...
  long first_line = 0, last_line = 0;  ///< ... and its last
  /// An averaged row's sigma per axis and sample count as the file gives them
  /// (columns sx, sy, sz and n); 0 when absent.
  Eigen::Vector3d row_sigma = Eigen::Vector3d::Zero();
  long row_samples = 0;  ///< the n column's value (0 when absent)
  /// The variance of `mean` per axis as given (row sigma declared of the
  /// mean); 0: not given, the noise model comes from the samples.
  Eigen::Vector3d given_mean_var = Eigen::Vector3d::Zero();
};

/// Per-position statistics of a positions CSV (or of a log's intervals).
struct Dataset {
  std::string source;                   ///< the file's path (for messages)
  std::vector<PositionData> positions;  ///< in order of first appearance
  long total_samples = 0;               ///< samples over all positions
  std::vector<std::string> notes;       ///< things the user should know (ignored columns...)
  /// The header named sx, sy, sz (some of them) ...
  bool row_sigma_columns = false, row_sigma_columns_complete = false;  ///< ... all three
  bool row_samples_column = false;                                     ///< the header named n
  /// How ApplyRowSigma read sx, sy, sz: "" (not yet), "mean" or "sample".
  std::string row_sigma;
  /// One row per position everywhere and no sigma given: uncertainty must
  /// come from residuals.
  bool SingleSamplePositions() const;
};

/// Reads a positions CSV (the columns of the section's top) into per-position
/// statistics, in one pass; errors name the file, line and column.
Expected<Dataset> ReadDatasetCsv(const std::string& path, const CsvColumns& columns = {});
/// ReadDatasetCsv on an in-memory `text`; messages name `source`.
Expected<Dataset> ParseDatasetCsv(const std::string& text, const std::string& source);

/// Reads the sx, sy, sz (and n) columns as `kind` says: "mean" (the sigma of
/// each row's mean: the variance of the mean is given, n is only recorded)
/// or "sample" (the sigma of one of the row's n samples: it weighs the row as
/// the scatter of n samples would, n >= 2). Refuses an undeclared or unknown
/// kind when the columns are present, a kind without the columns, "sample"
/// without n, and a sigma <= 0, naming the file and line.
Status ApplyRowSigma(const std::string& kind, Dataset* data);

}  // namespace abical

// =============================================================================
/// \file
/// \details Continuous logs into positions: find the intervals where the table (or a
/// hand) held the triad still, match them in order to a scheme's positions,
/// and average each one.
///
/// The log (columns vx, vy, vz, with the aliases ax, ay, az or acc_x, acc_y,
/// acc_z; optional time_s and temp_c; no position column) is cut into
/// consecutive windows of `window_s`. Without a time column the time is the
/// sample index over `rate_hz`. An interval grows window by window while the
/// next window agrees with it against the interval's OWN noise (robust local
/// scale, not one threshold for the log): on every axis the window's variance
/// is within a factor `threshold_factor` (either way) of the interval's pooled
/// within-window variance s2, and its mean differs from the previous window's
/// and from the interval's by at most `jump_factor` standard errors of s2. A
/// window that fails starts the next interval, so holds that follow each other
/// with no motion between them are split at the jump in the mean. An interval
/// lasting at least `min_dwell_s` is a candidate, unless it is shorter than
/// `min_dwell_fraction` of the log's typical hold (the duration-weighted median
/// of the candidates: a moving hand's pauses); a candidate whose noise is
/// more than `max_noise_ratio` times the `noise_quantile` quantile of all
/// candidates' noise is rejected (vibration, not a hold). `settle_s` (default 0:
/// the windows' own tests find the settling) is cut at each end before
/// averaging. Every rejected candidate is kept with its reason and line range.
///
/// Time: non-decreasing; repeated stamps (a coarse clock) are accepted and
/// grouped (the samples keep their stamps: a window ends at its first stamp
/// window_s after its start). A step longer than `max_gap_factor` times the
/// median step is a gap: it is reported with its lines and ends any interval.
///
/// Memory: the current window, one summary per window of the open interval and
/// one summary per interval: independent of the length of the log.
///
/// Matching is in order, one interval per scheme position. The order check
/// compares each interval's mean output direction with the ideal specific
/// force of its position (docs/model.md): it assumes positive scales and biases and
/// misalignments small against the scale, as for any triad worth calibrating.
// =============================================================================
namespace abical {

/// How still intervals are found in a continuous log (config section static:;
/// the section's top describes the method).
struct StaticDetectOptions {
  /// The variance window, s (static.window_s); it must hold at least
  /// min_window_samples samples. Default 0.2.
  double window_s = 0.2;
  /// Fewer samples make the variance too noisy to judge; >= 2. Default 10.
  int min_window_samples = 10;
  /// A window's variance must be within this factor (either way) of the
  /// interval's. Default 10.
  double threshold_factor = 10.0;
  /// Window means agree to this many standard errors. Default 10.
  double jump_factor = 10.0;
  /// Still runs shorter than this, s, are motion pauses or vibration nulls.
  /// Default 0.3.
  double min_dwell_s = 0.3;
  /// ... as are runs shorter than this fraction of the log's typical hold, in
  /// [0, 1). Default 0.2.
  double min_dwell_fraction = 0.2;
  /// An extra cut at each end of an interval, s; >= 0 (the window tests
  /// already cut motion). Default 0.
  double settle_s = 0.0;
  /// The quantile, in (0, 1), of the candidates' noise taken as the log's
  /// reference still noise. Default 0.5 (the median).
  double noise_quantile = 0.5;
  /// Candidates noisier than this times the reference are rejected; > 1.
  /// Default 10.
  double max_noise_ratio = 10.0;
  /// A time step above this times the median step is a gap; > 1. Default 5.
  double max_gap_factor = 5.0;
  /// The sample rate, Hz, of a log with no time column. Default 0 (none
  /// given: the log needs time_s).
  double rate_hz = 0.0;
  /// The largest angle, deg, between an interval's mean output and its
  /// position's gravity direction (the order check). Default 15.
  double max_direction_error_deg = 15.0;
  /// More candidate intervals than this: not a calibration log, refused.
  /// Default 100000.
  int max_intervals = 100000;
  /// DetectStaticIntervals (a tumble log, no commanded angles) refuses fewer
  /// distinct orientations: the gravity-norm fit needs 9. One for a log that
  /// is only searched for its still stretches (abical noise --longest-still).
  /// Default 9.
  int min_orientations = 9;

  /// Every bad field, one line each, named by its config key (`static.min_dwell_s`...).
  Status Validate() const;
};

/// One static interval: where it was found and the part that was averaged.
struct StaticInterval {
  int position = -1;  ///< index into the scheme, -1 if unmatched
  /// The quiet run's start, s ...
  double detected_start_s = 0.0, detected_end_s = 0.0;  ///< ... and end, s
  /// The averaged part's start, s (after the settling cut) ...
  double used_start_s = 0.0, used_end_s = 0.0;  ///< ... and end, s
  /// The first line of the used samples ...
  long first_line = 0, last_line = 0;                ///< ... and the last
  long count = 0;                                    ///< used samples
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();    ///< their mean, output units
  Eigen::Vector3d stddev = Eigen::Vector3d::Zero();  ///< their per-sample scatter, output units
  Eigen::Vector3d mean_var =
      Eigen::Vector3d::Zero();       ///< variance of `mean` by batch means (0: unknown)
  double direction_error_deg = 0.0;  ///< angle between the mean output and the ideal f_b
  /// Empty for a used interval. A rejected candidate (position -1) says why,
  /// e.g. "shorter than static.min_dwell_s (0.42 s < 0.50 s)"; its times and
  /// lines are those of the whole still run.
  std::string rejected;
};

/// The static intervals of a log, and the positions they make.
struct StaticDetection {
  Dataset data;  ///< one position per scheme position, labels "1".."n"
  /// Per position, in scheme order; then every rejected candidate (position
  /// -1, `rejected` set), in time order.
  std::vector<StaticInterval> intervals;
  Eigen::Vector3d noise_sigma = Eigen::Vector3d::Zero();  ///< per-sample, from the noise level
  Eigen::Vector3d threshold_var =
      Eigen::Vector3d::Zero();  ///< noise limit: max_noise_ratio^2 x reference
  /// Time steps above the gap limit ...
  long gaps = 0, repeated_stamps = 0;  ///< ... and rows with a repeated stamp
};

/// Reads a continuous log and returns the positions of `scheme`. Refuses, with
/// the number of intervals found, their times and the positions missing or
/// out of order, when the log does not fit the scheme.
/// `columns`: the user's column names and output unit (CsvColumns).
Expected<StaticDetection> DetectStaticCsv(const std::string& path, const Scheme& scheme,
                                          const StaticDetectOptions& options,
                                          const CsvColumns& columns = {});
/// DetectStaticCsv on an in-memory `text`; messages name `source`.
Expected<StaticDetection> DetectStaticText(const std::string& text, const std::string& source,
                                           const Scheme& scheme,
                                           const StaticDetectOptions& options);

/// A reader of a continuous log: calls the row callback for each row and
/// fills the header info (ContinuousCsvReader).
using ContinuousReadFn = std::function<Status(const CsvRowFn&, CsvHeaderInfo*)>;
/// Every static interval of a log with no scheme to match (a handheld tumble):
/// each interval becomes its own position, in time order, its (tilt, rotary)
/// the direction of its mean output (nominal model), `*scheme` those
/// positions. `read` feeds rows of (time_s, vx, vy, vz, temp_c or NaN), as
/// ReadCsvFile does for the continuous CSV columns.
Expected<StaticDetection> DetectStaticIntervals(const std::string& source,
                                                const StaticDetectOptions& options,
                                                const ContinuousReadFn& read, Scheme* scheme);
/// The continuous CSV columns (vx, vy, vz or their aliases, optional time_s and
/// temp_c) as a ContinuousReadFn; time NaN in a row when there is no time_s.
ContinuousReadFn ContinuousCsvReader(const std::string& path, const CsvColumns& columns = {});
/// The CSV spec of those columns (vx, vy, vz required, aliases ax, ay, az and
/// acc_x, acc_y, acc_z; time_s and temp_c optional, in that order).
CsvSpec ContinuousCsvSpec();

/// Whether the CSV's header row names a `position` column, by that name or
/// the one `columns` maps to it (reads only up to the header).
Expected<bool> CsvHasPositionColumn(const std::string& path, const CsvColumns& columns = {});

/// "position 3 (tilt 35.26, rotary 180): 41.20-59.80 s, 18600 samples" for people.
std::string DescribeInterval(const StaticInterval& interval, const Scheme& scheme);
/// The rejected candidates of `intervals` for stderr: a count per reason and
/// the first few with their lines ("" when none was rejected).
std::string SummariseRejected(const std::vector<StaticInterval>& intervals);
/// The `static_intervals:` YAML block appended to a result file, then a
/// `rejected_intervals:` block of the rejected candidates.
std::string StaticIntervalsToYaml(const std::vector<StaticInterval>& intervals,
                                  const Scheme& scheme);

}  // namespace abical

// =============================================================================
/// \file
/// \details Any supported input file into the positions a fit uses ("observations"):
///   - a positions CSV (a `position` column; ReadDatasetCsv): positions from its angles;
///   - a continuous turntable log (no position column): its static intervals
/// \verbatim
///     (DetectStaticCsv) matched in order to the scheme `scheme` names;
/// \endverbatim
///   - a handheld tumble log (orientation unknown), CSV (with or without
/// \verbatim
///     time_s: without it, static.rate_hz from sensor.rate_hz or --rate) or
///     imu_tk `t x y z` text: every still interval is a position of unknown
///     orientation, for the gravity-norm fit;
/// \endverbatim
///   - a pre-segmented tumble log (orientation unknown, a `position` column,
/// \verbatim
///     vx, vy, vz or ax, ay, az; tilt_deg, rotary_deg ignored): each position
///     is one interval of unknown orientation, in order of first appearance,
///     its mean_var by batch means over blocks of 10 consecutive rows.
/// \endverbatim
/// calibrate.h turns observations into a calibration.
// =============================================================================
namespace abical {

/// How to read an input file. Config keys `ingest.orientation`,
/// `ingest.format` and `static.*` (docs/formats.md); `scheme` and `tilt_deg`
/// are the config's plan.scheme and plan.tilt_deg (copied by the loader).
struct IngestOptions {
  /// known (a turntable log) | unknown (a handheld tumble)
  /// (choices::kOrientation). Default "known".
  std::string orientation = "known";
  /// Orientation unknown: auto | csv | imu_tk (t x y z text)
  /// (choices::kLogFormat). Default "auto".
  std::string format = "auto";
  /// Continuous log: eight | twelve | path to a scheme YAML. Default "eight".
  std::string scheme = "eight";
  /// Tilt theta1 of the eight scheme, deg. Default kOptimalTiltDeg.
  double tilt_deg = kOptimalTiltDeg;
  /// Continuous and tumble logs: finding the static intervals (static.*).
  StaticDetectOptions static_detect;
  /// Averaged rows with columns sx, sy, sz: their sigma is of the row's mean
  /// ("mean") or of one of its n samples ("sample", column n); "" refuses
  /// such a file until it is said (ApplyRowSigma). Default "".
  std::string row_sigma;
  /// The user's names for the CSV columns (config columns:, --columns) and
  /// the output unit a header's "[unit]" is checked against. Default: the
  /// standard names, no unit check.
  CsvColumns columns;

  /// Every bad field, one line each, named by its config key.
  Status Validate() const;
};

/// The kind of input file LoadObservations read.
enum class InputKind {
  kPositions,      ///< a positions CSV
  kContinuousLog,  ///< a turntable log matched to a scheme
  kTumbleLog,      ///< orientations unknown
};

/// What a fit needs from an input, and what a person or the result file is
/// told about how it was read.
struct Observations {
  InputKind kind = InputKind::kPositions;  ///< what the file was
  Dataset data;                            ///< per-position statistics; data.notes: for people
  Scheme scheme;  ///< logs: the scheme matched (a tumble: the intervals' directions)
  /// Logs: per position, in data order, then the rejected still runs
  /// (position -1, `rejected` set); empty for a positions CSV.
  std::vector<StaticInterval> intervals;
  std::string format;  ///< tumble logs: csv | imu_tk, as read

  /// The positions have commanded angles (not a tumble log).
  bool OrientationKnown() const { return kind != InputKind::kTumbleLog; }
};

/// Reads `path` as `options` say: orientation unknown is a tumble log;
/// otherwise a CSV with a position column is a positions CSV and one without
/// is a continuous log. Errors name the file (and line, column).
Expected<Observations> LoadObservations(const std::string& path, const IngestOptions& options);

}  // namespace abical

#endif  // ABICAL_INGEST_H_
