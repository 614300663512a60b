/// \file
/// The calibration registry (docs/registry.md): every result of a unit in a
/// real database, indexed by serial and time, with the full result YAML kept
/// beside the indexed columns; and the trend of each parameter over a unit's
/// history (drift rate with its sigma, a chi2 test of no drift, the date it
/// is predicted to leave its QA limit, a recalibration interval).
///
/// URLs: a path or sqlite:///path is a SQLite file (WAL journal, busy
/// timeout); postgresql://... (or postgres://) is a PostgreSQL server (libpq
/// connection URI), when abical was built with libpq. Both have the same
/// schema, with a schema_version table and migrations. Every write is one
/// transaction; a result whose text (SHA-256) is already stored is refused.
#ifndef ABICAL_REGISTRY_H_
#define ABICAL_REGISTRY_H_

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "abical/model.h"
#include "abical/options.h"
#include "abical/qa.h"
#include "abical/status.h"

namespace abical {

/// The registry used when none is given: this file in the working folder.
constexpr const char* kDefaultRegistryPath = "abical-registry.sqlite";

/// One stored parameter of a calibration.
struct RegistryParam {
  ParamId id = ParamId::kBiasX;  ///< the parameter
  double value = 0.0;            ///< file units (docs/model.md)
  double sigma = 0.0;            ///< 1 sigma, file units
};

/// One stored calibration.
struct RegistryRecord {
  int64_t id = 0;         ///< the registry's id of the calibration (from 1)
  std::string serial;     ///< the unit's serial number
  std::string run_utc;    ///< when the calibration ran: ISO 8601 UTC (YYYY-MM-DDTHH:MM:SSZ)
  int64_t run_epoch = 0;  ///< the same, seconds since 1970-01-01 UTC
  std::string model;      ///< linear | full | thermal | gravity_norm
  /// The result's output unit (sensor.output_unit) ...
  std::string output_unit, gravity_unit;  ///< ... and gravity unit (gravity.unit)
  double nominal_scale = 1.0;             ///< the result's nominal scale, output units per g
  std::string qa_verdict;                 ///< "pass" | "fail"
  std::string qa_summary;                 ///< "QA PASS: 5 checks pass" (qa.h QaVerdict::Summary)
  std::string content_sha256;             ///< SHA-256 of the result text as added (hex)
  std::string input_hashes;               ///< the result's inputs: "role:sha256" joined by ","
  std::string source;                     ///< the file it was added from
  std::string added_utc;                  ///< when it was added
  /// Filled by History and Previous (not by List):
  std::vector<RegistryParam> parameters;        ///< the estimated parameters, canonical order
  std::string result_yaml;                      ///< the full result file as added (Previous only)
  const RegistryParam* Find(ParamId id) const;  ///< nullptr when not estimated
};

/// How Registry::Add stores a result.
struct RegistryAddOptions {
  std::string source = "RESULT";  ///< a name for messages (the file). Default "RESULT"
  std::string serial;             ///< "" (default) or overrides the result's provenance.unit.serial
  std::string run_utc;  ///< "" (default) or overrides the result's provenance.run_utc (ISO 8601)
  /// The verdict's inputs (a config's qa section and units); nullopt: the
  /// verdict without limits (convergence, chi2, outliers, observability).
  /// Default nullopt.
  std::optional<QaInputs> qa;
  /// Tests only: called inside the transaction, just before COMMIT. Default
  /// empty.
  std::function<void()> before_commit;
};

/// How a command opens the registry: only writers may create or migrate it.
enum class RegistryAccess {
  /// list, show, trend, export, --against-registry: opened read-only (SQLite
  /// SQLITE_OPEN_READONLY, immutable on read-only media; PostgreSQL read-only
  /// transactions); the database must exist and hold abical's schema at the
  /// version this abical knows. Nothing is created, migrated or switched.
  kRead,
  /// add, init: created when absent (or an empty database) and migrated; a
  /// database with other tables, or a newer schema, is refused untouched.
  kWrite,
};

/// A calibration registry: a SQLite file or a PostgreSQL database (see the
/// top). Movable, not copyable; every write is one transaction.
class Registry {
 public:
  /// Opens the registry at `url` for `access`: kRead refuses a missing, empty
  /// or foreign database and creates nothing; kWrite creates or migrates.
  static Expected<Registry> Open(const std::string& url, RegistryAccess access);
  Registry(Registry&&) noexcept;             ///< movable
  Registry& operator=(Registry&&) noexcept;  ///< movable
  ~Registry();

  /// Stores one result (its text as read): refuses (kInvalidInput) a text
  /// that is not a valid result, one without a serial or time (and no
  /// override), and one already stored (same SHA-256), naming the stored one.
  Expected<RegistryRecord> Add(const std::string& result_text, const RegistryAddOptions& o);
  /// Every calibration (of `serial`, when not empty), by serial then time;
  /// the indexed columns only (no parameters, no YAML; rows are not checked).
  Expected<std::vector<RegistryRecord>> List(const std::string& serial = "");
  /// The calibrations of `serial`, oldest first, with parameters (no YAML).
  /// Each row is checked against its stored result text, read one at a time
  /// (CheckStoredRow): memory does not grow with the length of the history.
  /// A row that fails is left out and described in `skipped` ("calibration 7:
  /// ..."); without `skipped`, the first such row is the error.
  Expected<std::vector<RegistryRecord>> History(const std::string& serial,
                                                std::vector<std::string>* skipped = nullptr);
  /// The latest calibration of `serial` that ran before `before_epoch` and is
  /// not the result with `exclude_sha256`, with its result text; nullopt when
  /// there is none. Rows that fail their check are skipped as in History.
  Expected<std::optional<RegistryRecord>> Previous(const std::string& serial, int64_t before_epoch,
                                                   const std::string& exclude_sha256,
                                                   std::vector<std::string>* skipped = nullptr);
  std::string Describe() const;  ///< the URL, without a password (RedactUrl)
  int SchemaVersion() const;     ///< the schema version this build writes

 private:
  struct Impl;
  explicit Registry(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// "2026-12-17T04:30:00Z" (also "...T04:30:00" and "2026-12-17") -> seconds
/// since 1970 UTC; refuses anything else, naming `what`.
/// `url` for people: a PostgreSQL password, in the user-info form
/// (postgresql://user:PW\@host) and as a query parameter (?password=PW, also
/// percent-encoded keys), replaced by ***. Use PGPASSFILE or PGPASSWORD.
std::string RedactUrl(const std::string& url);
/// `message` with every password of `url` (as written and percent-decoded)
/// replaced by *** (libpq can quote parts of a URL it refuses).
std::string ScrubPassword(const std::string& message, const std::string& url);
/// The local files a registry URL reads and writes: a SQLite file and its
/// -wal, -shm and -journal companions; none for PostgreSQL. Every command's
/// output check counts them as inputs.
std::vector<std::string> RegistryFiles(const std::string& url);
/// The one rule for serials, on every backend: not empty, at most 200 bytes,
/// valid UTF-8 (PostgreSQL refuses other bytes), no control characters.
Status CheckRegistrySerial(const std::string& serial, const std::string& source);
/// An RFC 3339 time (ParseRfc3339) as seconds since 1970 UTC; refusals name `what`.
Expected<int64_t> ParseUtc(const std::string& text, const std::string& what);
std::string FormatUtc(int64_t epoch);     ///< "2026-12-17T04:30:00Z"
std::string FormatUtcDate(double epoch);  ///< "2026-12-17"

/// A unit's history as CSV: one row per calibration (id, serial, run_utc,
/// model, qa_verdict, content_sha256, then NAME and NAME_sigma of every
/// parameter any calibration estimated, file units; empty where not
/// estimated). Text fields are quoted (RFC 4180), and a field that starts
/// with = + - @ is prefixed with ' so that a spreadsheet does not run it.
std::string HistoryCsv(const std::vector<RegistryRecord>& history);

/// ---- Trend over a history (docs/registry.md, "Trend statistics") ----

/// How ComputeTrend fits a unit's history.
struct TrendOptions {
  std::map<ParamId, QaLimit> limits;  ///< a config's qa section; empty: no crossing dates
  /// 0: linear; quadratic when there are at least quadratic_min_points
  /// calibrations, the line's chi2 p is below linear_reject_p (the history
  /// rejects it) and the curvature is significant (|c| >= curvature_z sigma).
  /// 1 or 2: that order whenever the points allow it. Default 0.
  int order = 0;
  /// order 0: the fewest calibrations for a quadratic. Default 5.
  int quadratic_min_points = 5;
  /// order 0: the line's chi2 p-value below which the history rejects it.
  /// Default 0.01.
  double linear_reject_p = 0.01;
  /// order 0: the curvature's |c| / sigma needed for a quadratic. Default 3.
  double curvature_z = 3.0;
  /// The advice keeps the predicted crossing this many sigma ahead. Default 2.
  double advice_k = 2.0;
  /// A crossing date is predicted only for a drift rate at least this many
  /// sigma from zero (else: kNotSignificant). Default 3.
  double significance_z = 3.0;
};

/// Whether and when a parameter's trend leaves its QA limits.
enum class Crossing {
  kNoLimit,         ///< no qa limit for the parameter
  kNotSignificant,  ///< the drift rate is within significance_z sigma of zero: no date
  kNone,            ///< the fitted trend does not reach a limit after the latest calibration
  kAhead,           ///< it does, at crossing_epoch +- crossing_sigma_years
  kOutside,         ///< the trend is outside a limit at the latest calibration already
};

/// The trend of one parameter over a unit's history.
struct ParamTrend {
  ParamId id = ParamId::kBiasX;          ///< the parameter
  int points = 0;                        ///< the calibrations that estimated it
  int order = 1;                         ///< 1 linear, 2 quadratic
  double t0_epoch = 0.0;                 ///< the fit's time origin (weighted mean time)
  std::vector<double> coef;              ///< y = sum coef[k] (t - t0)^k, t in years, file units
  std::vector<std::vector<double>> cov;  ///< of coef
  double latest_epoch = 0.0;             ///< the latest calibration's time, s since 1970 UTC
  /// Drift rate at the latest calibration, file units per year, and in
  /// people's units per year (ug/year, ppm/year, arcsec/year).
  double rate = 0.0, rate_sigma = 0.0;    ///< ... and its 1 sigma
  PeopleValue rate_people{0.0, 0.0, ""};  ///< the rate in people's units per year
  /// chi2 of the history against no drift (its weighted mean), and of the fit.
  double chi2_no_drift = 0.0, p_no_drift = 1.0;  ///< ... and its p-value
  int dof_no_drift = 0;                          ///< its degrees of freedom
  /// chi2 of the history against the fitted trend ...
  double chi2_fit = 0.0, p_fit = 1.0;      ///< ... and its p-value
  int dof_fit = 0;                         ///< its degrees of freedom
  Crossing crossing = Crossing::kNoLimit;  ///< whether and when it leaves its limits
  std::string crossing_limit;              ///< "max" or "min"
  double limit_value = 0.0;                ///< file units
  /// kAhead: the predicted crossing time, s since 1970 UTC ...
  double crossing_epoch = 0.0, crossing_sigma_years = 0.0;  ///< ... and its 1 sigma, years
  /// The fitted value at `epoch` (s since 1970 UTC), file units.
  double Predict(double epoch) const;
  double PredictSigma(double epoch) const;  ///< the fitted value's 1 sigma at `epoch`, file units
};

/// The trends of a unit's history and the recalibration advice (ComputeTrend).
struct TrendResult {
  std::string serial;              ///< the unit
  int calibrations = 0;            ///< calibrations in the history
  double latest_epoch = 0.0;       ///< the latest one's time, s since 1970 UTC
  std::vector<ParamTrend> params;  ///< canonical order, those estimated at >= 2 distinct times
  /// People's units: the latest calibration's axis scales and nominal scale.
  Calibration people_axes;
  double nominal_scale = 1.0;     ///< the latest calibration's, output units per g
  std::string output_unit = "g";  ///< the latest calibration's
  /// Recalibration interval advice, years after the latest calibration: the
  /// earliest (crossing - advice_k sigma) over the parameters; NaN when no
  /// parameter is predicted to leave its limits. `advice` says it in words.
  double interval_years = 0.0;
  std::string interval_param;      ///< the parameter that sets it
  std::string advice;              ///< the advice for people
  std::vector<std::string> notes;  ///< parameters left out, fits that do not describe the history
};

/// Refuses a history of fewer than 2 calibrations.
Expected<TrendResult> ComputeTrend(const std::string& serial,
                                   const std::vector<RegistryRecord>& history,
                                   const TrendOptions& o);
std::string FormatTrend(const TrendResult& t);  ///< a plain-text table for the terminal
/// One self-contained HTML page: per parameter its history with 1 sigma error
/// bars, the fitted trend and its 1 sigma band, and the limits (SVG). Every
/// string from the database (serial, dates, sources) is escaped.
std::string TrendReportHtml(const TrendResult& t, const std::vector<RegistryRecord>& history,
                            const TrendOptions& o);

}  // namespace abical

#endif  // ABICAL_REGISTRY_H_
