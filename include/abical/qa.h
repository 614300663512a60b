// Judging a calibration: the QA verdict and uncertainty budget, and the
// comparison of two calibrations (sections in that order).
//
// The QA verdict of a result: one list of checks, each with pass/fail and
// why, that `calibrate --report`, `report` and `compare` all use (exit 1 when
// one fails). QA passes only when no check fails:
//   convergence   the solver ended in CONVERGENCE (the linear fit: closed form)
//   chi2          the p-value of chi2 with the noise model as given (before any
//                 noise.misfit handling) is above qa.min_p; a fit that needed a
//                 misfit component passes only when the config accepts one
//                 (qa.max_misfit) and the estimate is below it
//   outliers      at most qa.max_outliers positions flagged
//   limits        every parameter within its qa.NAME.min/max
//   units         the config's sensor.output_unit, sensor.nominal_scale and
//                 gravity.unit are the result's; else the limits are refused
//   observability nothing held because the positions cannot observe it
// Besides the checks, notices: the turntable errors the positions cannot see
// (not estimated, not held at a measured value) and how much 1 arcsec of
// each moves the estimated parameters (their alias, design.h).
#ifndef ABICAL_QA_H_
#define ABICAL_QA_H_

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "abical/options.h"
#include "abical/result.h"

namespace abical {

struct QaCheck {  // a parameter against its configured range
  ParamId id = ParamId::kBiasX;
  double value = 0.0;
  QaLimit limit;
  bool pass = false;
  // Margin to the nearer limit, sigma and percent of the limit's half-width
  // (or of the one-sided limit's magnitude): >= 0 inside, < 0 outside.
  double margin_sigma = 0.0;
  double margin_percent = 0.0;
};

enum class QaState { kPass, kFail, kNotApplicable };

struct QaItem {
  std::string name;  // convergence, chi2, misfit, outliers, limits, units, observability
  QaState state = QaState::kNotApplicable;
  std::string detail;  // the numbers and the reason, for people
};

// An unobserved turntable error and its alias per arcsec.
struct TableAlias {
  ParamId error = ParamId::kTiltZero;
  std::vector<std::pair<ParamId, double>> per_arcsec;  // estimated parameter, file units per arcsec
                                                       // (per ppm of a step size: IsStepSize)
  bool invisible = false;                              // leaves no residual: chi2 cannot show it
  double residual_chi_per_arcsec = 0.0;
};

struct QaInputs {
  std::map<ParamId, QaLimit> limits;  // empty: no limit checks
  QaPolicy policy;
  // The units of the config the limits come from; nullopt: no config (units n/a).
  std::optional<std::string> output_unit, gravity_unit;
  std::optional<double> nominal_scale;
  std::string limits_source;  // the config's name, for messages
};

struct QaVerdict {
  std::vector<QaItem> items;
  std::vector<QaCheck> limits;  // evaluated (empty when refused for units)
  std::vector<TableAlias> table_aliases;
  std::vector<std::string> notices;  // one line per invisible table error
  bool Passed() const;               // no item fails
  int Failed() const;
  std::string Summary()
      const;  // "QA PASS: 6 checks pass" / "QA FAIL: 2 of 6 checks fail (chi2, outliers)"
};

// QaInputs from a config (its qa section, policy and units).
struct Config;
QaInputs QaInputsFromConfig(const Config& c);

QaVerdict EvaluateQa(const CalibrationResult& r, const QaInputs& in);

// The unobserved turntable errors of a turntable result (empty for gravity_norm
// or when the design analysis cannot be made): not estimated, not in r.held.
std::vector<TableAlias> UnobservedTableErrors(const CalibrationResult& r);

// The GUM budget of `r` with what `policy` declares (qa.*_uncertainty_*),
// in file units per estimated parameter; replaces r->budget.
void ComputeBudget(const QaPolicy& policy, CalibrationResult* r);

// Text for calibrate and the summary: the verdict's items and the notices.
std::string FormatVerdict(const QaVerdict& v);
std::string FormatTableNotices(const std::vector<TableAlias>& aliases, const CalibrationResult& r);

}  // namespace abical

// =============================================================================
// Recalibration drift: two results of the same instrument compared
// parameter by parameter.
//   change = new - old,  sigma_change = sqrt(sigma_old^2 + sigma_new^2)
// (independent calibrations), z = change / sigma_change. A parameter drifts
// significantly when |z| > z_threshold, and beyond its limit when a
// configured drift limit (qa.NAME.drift, file units) is exceeded.
// Over the parameters estimated in both, d^T (C_old + C_new)^-1 d is
// chi2(p) without drift: reported with its p-value for a joint view.
// =============================================================================
namespace abical {

struct DriftOptions {
  double z_threshold = 3.0;           // |z| above this is significant
  std::map<ParamId, QaLimit> limits;  // qa section of a config (drift > 0 used)
  QaInputs qa;                        // the verdict (qa.h) applied to each result
  // z_threshold finite and > 0 (named by its flag, --z): the CLI and the
  // Python module check through this one function; CompareResults too.
  Status Validate() const;
};

struct ParamDrift {
  ParamId id = ParamId::kBiasX;
  double old_value = 0.0, new_value = 0.0, change = 0.0;
  double old_sigma = 0.0, new_sigma = 0.0, sigma = 0.0;  // sigma of the change
  double z = 0.0;                                        // 0 when sigma is 0
  double limit = 0.0;                                    // configured drift limit (0: none)
  bool in_old = false, in_new = false;                   // estimated there (else held)
  bool significant = false;                              // |z| > threshold
  bool beyond_limit = false;                             // limit > 0 and |change| > limit
  // A turntable error estimated in only one of the two: a property of the
  // table (or of the positions), not of the sensor: never counted as drift.
  bool table_property = false;
};

struct DriftReport {
  std::vector<ParamDrift> params;  // every parameter estimated in either, canonical order
  double z_threshold = 3.0;
  double chi2 = 0.0;  // joint, over the sensor parameters estimated in both
  int chi2_dof = 0;
  double chi2_p_value = 1.0;
  std::vector<std::string> notes;  // e.g. a model change between the two
  QaVerdict old_verdict, new_verdict;
  // Any sensor parameter significant or beyond its limit. The turntable
  // errors (Block::kTable) are properties of the table, not of the sensor:
  // they are listed, flagged "(table)", and counted by TableChanged, not here.
  // The in-run bias drift rates (Block::kDrift, bias_x_dt..) are the run's
  // warm-up: listed, flagged "(run: in-run drift)", never counted.
  bool Drift() const;
  bool TableChanged() const;  // any turntable error significant or beyond its limit
  bool Failed() const;        // drift, or either result fails its QA verdict (exit 1)
};

// Refuses (kInvalidInput) two results of different units of measure (output
// unit, gravity unit); a note warns when their serial numbers differ.
// Fails closed: refuses (kInvalidInput) when either result cannot be judged
// (ValidateResult: sigmas missing or zero, a covariance that is not
// symmetric positive semi-definite, ...), naming "old result"/"new result".
Expected<DriftReport> CompareResults(const CalibrationResult& old_result,
                                     const CalibrationResult& new_result,
                                     const DriftOptions& options);

std::string FormatDrift(const DriftReport& d, const CalibrationResult& new_result);
std::string DriftToYaml(const DriftReport& d);

}  // namespace abical

#endif  // ABICAL_QA_H_
