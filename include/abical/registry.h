// The calibration registry (docs/registry.md): every result of a unit in a
// real database, indexed by serial and time, with the full result YAML kept
// beside the indexed columns; and the trend of each parameter over a unit's
// history (drift rate with its sigma, a chi2 test of no drift, the date it
// is predicted to leave its QA limit, a recalibration interval).
//
// URLs: a path or sqlite:///path is a SQLite file (WAL journal, busy
// timeout); postgresql://... (or postgres://) is a PostgreSQL server (libpq
// connection URI), when abical was built with libpq. Both have the same
// schema, with a schema_version table and migrations. Every write is one
// transaction; a result whose text (SHA-256) is already stored is refused.
// Only a writer (add, init) creates a registry; readers open it read-only
// and refuse a database without abical's schema. Every row read is checked
// against its stored result text (hash, ValidateResult, the indexed columns)
// before it is used.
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

// The registry used when none is given: this file in the working folder.
constexpr const char* kDefaultRegistryPath = "abical-registry.sqlite";

struct RegistryParam {
  ParamId id = ParamId::kBiasX;
  double value = 0.0;  // file units (docs/model.md)
  double sigma = 0.0;  // 1 sigma, file units
};

// One stored calibration.
struct RegistryRecord {
  int64_t id = 0;
  std::string serial;
  std::string run_utc;    // when the calibration ran: ISO 8601 UTC (YYYY-MM-DDTHH:MM:SSZ)
  int64_t run_epoch = 0;  // the same, seconds since 1970-01-01 UTC
  std::string model;      // linear | full | thermal | gravity_norm
  std::string output_unit, gravity_unit;
  double nominal_scale = 1.0;
  std::string qa_verdict;  // "pass" | "fail"
  std::string qa_summary;  // "QA PASS: 5 checks pass" (qa.h QaVerdict::Summary)
  std::string content_sha256;
  std::string input_hashes;  // the result's inputs: "role:sha256" joined by ","
  std::string source;        // the file it was added from
  std::string added_utc;     // when it was added
  // Filled by History and Previous (not by List):
  std::vector<RegistryParam> parameters;        // the estimated parameters, canonical order
  std::string result_yaml;                      // the full result file as added (Previous only)
  const RegistryParam* Find(ParamId id) const;  // nullptr when not estimated
};

struct RegistryAddOptions {
  std::string source = "RESULT";  // a name for messages (the file)
  std::string serial;             // overrides the result's provenance.unit.serial
  std::string run_utc;            // overrides the result's provenance.run_utc (ISO 8601)
  // The verdict's inputs (a config's qa section and units); nullopt: the
  // verdict without limits (convergence, chi2, outliers, observability).
  std::optional<QaInputs> qa;
  // Tests only: called inside the transaction, just before COMMIT.
  std::function<void()> before_commit;
};

enum class RegistryAccess {
  // list, show, trend, export, --against-registry: opened read-only (SQLite
  // SQLITE_OPEN_READONLY, immutable on read-only media; PostgreSQL read-only
  // transactions); the database must exist and hold abical's schema at the
  // version this abical knows. Nothing is created, migrated or switched.
  kRead,
  // add, init: created when absent (or an empty database) and migrated; a
  // database with other tables, or a newer schema, is refused untouched.
  kWrite,
};

class Registry {
 public:
  static Expected<Registry> Open(const std::string& url, RegistryAccess access);
  Registry(Registry&&) noexcept;
  Registry& operator=(Registry&&) noexcept;
  ~Registry();

  // Stores one result (its text as read): refuses (kInvalidInput) a text
  // that is not a valid result, one without a serial or time (and no
  // override), and one already stored (same SHA-256), naming the stored one.
  Expected<RegistryRecord> Add(const std::string& result_text, const RegistryAddOptions& o);
  // Every calibration (of `serial`, when not empty), by serial then time;
  // the indexed columns only (no parameters, no YAML; rows are not checked).
  Expected<std::vector<RegistryRecord>> List(const std::string& serial = "");
  // The calibrations of `serial`, oldest first, with parameters (no YAML).
  // Each row is checked against its stored result text, read one at a time
  // (CheckStoredRow): memory does not grow with the length of the history.
  // A row that fails is left out and described in `skipped` ("calibration 7:
  // ..."); without `skipped`, the first such row is the error.
  Expected<std::vector<RegistryRecord>> History(const std::string& serial,
                                                std::vector<std::string>* skipped = nullptr);
  // The latest calibration of `serial` that ran before `before_epoch` and is
  // not the result with `exclude_sha256`, with its result text; nullopt when
  // there is none. Rows that fail their check are skipped as in History.
  Expected<std::optional<RegistryRecord>> Previous(const std::string& serial, int64_t before_epoch,
                                                   const std::string& exclude_sha256,
                                                   std::vector<std::string>* skipped = nullptr);
  std::string Describe() const;  // the URL, without a password (RedactUrl)
  int SchemaVersion() const;

 private:
  struct Impl;
  explicit Registry(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// `url` for people: a PostgreSQL password, in the user-info form
// (postgresql://user:PW@host) and as a query parameter (?password=PW, also
// percent-encoded keys), replaced by ***. Use PGPASSFILE or PGPASSWORD.
std::string RedactUrl(const std::string& url);
// `message` with every password of `url` (as written and percent-decoded)
// replaced by *** (libpq can quote parts of a URL it refuses).
std::string ScrubPassword(const std::string& message, const std::string& url);
// The local files a registry URL reads and writes: a SQLite file and its
// -wal, -shm and -journal companions; none for PostgreSQL. Every command's
// output check counts them as inputs.
std::vector<std::string> RegistryFiles(const std::string& url);

// The one rule for serials, on every backend: not empty, at most 200 bytes,
// valid UTF-8 (PostgreSQL refuses other bytes), no control characters.
Status CheckRegistrySerial(const std::string& serial, const std::string& source);

// "2026-12-17T04:30:00Z" (also "...T04:30:00" and "2026-12-17") -> seconds
// since 1970 UTC; refuses anything else, naming `what`.
Expected<int64_t> ParseUtc(const std::string& text, const std::string& what);
std::string FormatUtc(int64_t epoch);     // "2026-12-17T04:30:00Z"
std::string FormatUtcDate(double epoch);  // "2026-12-17"

// A unit's history as CSV: one row per calibration (id, serial, run_utc,
// model, qa_verdict, content_sha256, then NAME and NAME_sigma of every
// parameter any calibration estimated, file units; empty where not
// estimated). Text fields are quoted (RFC 4180), and a field that starts
// with = + - @ is prefixed with ' so that a spreadsheet does not run it.
std::string HistoryCsv(const std::vector<RegistryRecord>& history);

// ---- Trend over a history (docs/registry.md, "Trend statistics") ----

struct TrendOptions {
  std::map<ParamId, QaLimit> limits;  // a config's qa section; empty: no crossing dates
  // 0: linear; quadratic when there are at least quadratic_min_points
  // calibrations, the line's chi2 p is below linear_reject_p (the history
  // rejects it) and the curvature is significant (|c| >= curvature_z sigma).
  // 1 or 2: that order whenever the points allow it.
  int order = 0;
  int quadratic_min_points = 5;
  double linear_reject_p = 0.01;
  double curvature_z = 3.0;
  // The advice keeps the predicted crossing this many sigma ahead.
  double advice_k = 2.0;
  // A crossing date is predicted only for a drift rate at least this many
  // sigma from zero (else: kNotSignificant).
  double significance_z = 3.0;
};

enum class Crossing {
  kNoLimit,         // no qa limit for the parameter
  kNotSignificant,  // the drift rate is within significance_z sigma of zero: no date
  kNone,            // the fitted trend does not reach a limit after the latest calibration
  kAhead,           // it does, at crossing_epoch +- crossing_sigma_years
  kOutside,         // the trend is outside a limit at the latest calibration already
};

struct ParamTrend {
  ParamId id = ParamId::kBiasX;
  int points = 0;
  int order = 1;                         // 1 linear, 2 quadratic
  double t0_epoch = 0.0;                 // the fit's time origin (weighted mean time)
  std::vector<double> coef;              // y = sum coef[k] (t - t0)^k, t in years, file units
  std::vector<std::vector<double>> cov;  // of coef
  double latest_epoch = 0.0;
  // Drift rate at the latest calibration, file units per year, and in
  // people's units per year (ug/year, ppm/year, arcsec/year).
  double rate = 0.0, rate_sigma = 0.0;
  PeopleValue rate_people{0.0, 0.0, ""};
  // chi2 of the history against no drift (its weighted mean), and of the fit.
  double chi2_no_drift = 0.0, p_no_drift = 1.0;
  int dof_no_drift = 0;
  double chi2_fit = 0.0, p_fit = 1.0;
  int dof_fit = 0;
  Crossing crossing = Crossing::kNoLimit;
  std::string crossing_limit;  // "max" or "min"
  double limit_value = 0.0;    // file units
  double crossing_epoch = 0.0, crossing_sigma_years = 0.0;
  // The fitted value and its 1 sigma at `epoch`, file units.
  double Predict(double epoch) const;
  double PredictSigma(double epoch) const;
};

struct TrendResult {
  std::string serial;
  int calibrations = 0;
  double latest_epoch = 0.0;
  std::vector<ParamTrend> params;  // canonical order, those estimated at >= 2 distinct times
  // People's units: the latest calibration's axis scales and nominal scale.
  Calibration people_axes;
  double nominal_scale = 1.0;
  std::string output_unit = "g";
  // Recalibration interval advice, years after the latest calibration: the
  // earliest (crossing - advice_k sigma) over the parameters; NaN when no
  // parameter is predicted to leave its limits. `advice` says it in words.
  double interval_years = 0.0;
  std::string interval_param;  // the parameter that sets it
  std::string advice;
  std::vector<std::string> notes;  // parameters left out, fits that do not describe the history
};

// Refuses a history of fewer than 2 calibrations.
Expected<TrendResult> ComputeTrend(const std::string& serial,
                                   const std::vector<RegistryRecord>& history,
                                   const TrendOptions& o);
std::string FormatTrend(const TrendResult& t);  // a plain-text table for the terminal
// One self-contained HTML page: per parameter its history with 1 sigma error
// bars, the fitted trend and its 1 sigma band, and the limits (SVG). Every
// string from the database (serial, dates, sources) is escaped.
std::string TrendReportHtml(const TrendResult& t, const std::vector<RegistryRecord>& history,
                            const TrendOptions& o);

}  // namespace abical

#endif  // ABICAL_REGISTRY_H_
