/// \file
/// The QA verdict of a result: one list of checks, each with pass/fail and
/// why, that `calibrate --report`, `report` and `compare` all use (exit 1 when
/// one fails). QA passes only when no check fails:
/// \verbatim
///   convergence   the solver ended in CONVERGENCE (the linear fit: closed form)
///   chi2          the p-value of chi2 with the noise model as given (before any
///                 noise.misfit handling) is above qa.min_p; a fit that needed a
///                 misfit component passes only when the config accepts one
///                 (qa.max_misfit) and the estimate is below it
///   outliers      at most qa.max_outliers positions flagged
///   limits        every parameter within its qa.NAME.min/max
///   units         the config's sensor.output_unit, sensor.nominal_scale and
///                 gravity.unit are the result's; else the limits are refused
///   observability nothing held because the positions cannot observe it
/// \endverbatim
/// Besides the checks, notices: the turntable errors the positions cannot see
/// (not estimated, not held at a measured value) and how much 1 arcsec of
/// each moves the estimated parameters (their alias, design.h).
#ifndef ABICAL_QA_H_
#define ABICAL_QA_H_

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "abical/options.h"
#include "abical/result.h"

namespace abical {

/// A parameter against its configured range (qa.NAME.min/max).
struct QaCheck {
  ParamId id = ParamId::kBiasX;  ///< the parameter
  double value = 0.0;            ///< its estimate, file units
  QaLimit limit;                 ///< its configured limits, file units
  bool pass = false;             ///< value within [limit.min, limit.max]
  /// Margin to the nearer limit, sigma and percent of the limit's half-width
  /// (or of the one-sided limit's magnitude): >= 0 inside, < 0 outside.
  double margin_sigma = 0.0;    ///< the margin in sigma of the estimate
  double margin_percent = 0.0;  ///< the margin in percent (see above)
};

/// The state of one verdict item.
enum class QaState {
  kPass,          ///< the check passes
  kFail,          ///< the check fails: the verdict fails
  kNotApplicable  ///< nothing to check (e.g. no limits given): neither passes nor fails
};

/// One check of the verdict.
struct QaItem {
  std::string name;  ///< convergence, chi2, misfit, outliers, limits, units, observability
  QaState state = QaState::kNotApplicable;  ///< pass, fail or not applicable
  std::string detail;                       ///< the numbers and the reason, for people
};

/// An unobserved turntable error and its alias per arcsec.
struct TableAlias {
  ParamId error = ParamId::kTiltZero;  ///< the turntable error
  std::vector<std::pair<ParamId, double>>
      per_arcsec;          ///< estimated parameter, file units per arcsec
                           ///< (per ppm of a step size: IsStepSize)
  bool invisible = false;  ///< leaves no residual: chi2 cannot show it
  /// How many sigma 1 arcsec of the error shows in the fit's residuals
  /// (|W^1/2 r|, AliasColumn::residual_chi).
  double residual_chi_per_arcsec = 0.0;
};

/// What the verdict checks a result against (QaInputsFromConfig makes one from a config).
struct QaInputs {
  std::map<ParamId, QaLimit> limits;  ///< qa.NAME.min/max, file units; empty: no limit checks
  QaPolicy policy;                    ///< qa.min_p, qa.max_outliers, ...
  /// The units of the config the limits come from; nullopt: no config (units n/a).
  std::optional<std::string> output_unit, gravity_unit;  ///< gravity.unit; nullopt: no config
  std::optional<double> nominal_scale;  ///< sensor.nominal_scale; nullopt: no config
  std::string limits_source;            ///< the config's name, for messages
};

/// The QA verdict of a result (EvaluateQa).
struct QaVerdict {
  std::vector<QaItem> items;    ///< one per check, in the order of the top
  std::vector<QaCheck> limits;  ///< evaluated (empty when refused for units)
  std::vector<TableAlias>
      table_aliases;                 ///< the unobserved turntable errors (UnobservedTableErrors)
  std::vector<std::string> notices;  ///< one line per invisible table error
  bool Passed() const;               ///< no item fails
  int Failed() const;                ///< the number of items that fail
  std::string Summary()
      const;  ///< "QA PASS: 6 checks pass" / "QA FAIL: 2 of 6 checks fail (chi2, outliers)"
};

/// QaInputs from a config (its qa section, policy and units).
struct Config;
/// QaInputs from a config: its qa section, policy and units.
QaInputs QaInputsFromConfig(const Config& c);

/// The verdict of `r` against `in`: every check of the top, and the notices.
QaVerdict EvaluateQa(const CalibrationResult& r, const QaInputs& in);

/// The unobserved turntable errors of a turntable result (empty for gravity_norm
/// or when the design analysis cannot be made): not estimated, not in r.held.
std::vector<TableAlias> UnobservedTableErrors(const CalibrationResult& r);

/// The GUM budget of `r` with what `policy` declares (qa.*_uncertainty_*),
/// in file units per estimated parameter; replaces r->budget.
void ComputeBudget(const QaPolicy& policy, CalibrationResult* r);

/// Text for calibrate and the summary: the verdict's items and the notices.
std::string FormatVerdict(const QaVerdict& v);
/// Text for people: the unobserved turntable errors and their aliases.
std::string FormatTableNotices(const std::vector<TableAlias>& aliases, const CalibrationResult& r);

}  // namespace abical

// =============================================================================
/// \file
/// \details Recalibration drift: two results of the same instrument compared
/// parameter by parameter.
/// \verbatim
///   change = new - old,  sigma_change = sqrt(sigma_old^2 + sigma_new^2)
/// \endverbatim
/// (independent calibrations), z = change / sigma_change. A parameter drifts
/// significantly when |z| > z_threshold, and beyond its limit when a
/// configured drift limit (qa.NAME.drift, file units) is exceeded.
/// Over the parameters estimated in both, d^T (C_old + C_new)^-1 d is
/// chi2(p) without drift: reported with its p-value for a joint view.
// =============================================================================
namespace abical {

/// How CompareResults judges the change between two calibrations.
struct DriftOptions {
  /// A change with |z| above this is significant. Default 3.
  double z_threshold = 3.0;
  /// The qa section of a config: the qa.NAME.drift limits (those > 0 are
  /// used), file units. Default empty (no drift limits).
  std::map<ParamId, QaLimit> limits;
  /// The verdict's inputs, applied to each result (EvaluateQa). Default:
  /// QaInputs' defaults (no limits, no config units).
  QaInputs qa;
  /// z_threshold finite and > 0 (named by its flag, --z): the CLI and the
  /// Python module check through this one function; CompareResults too.
  Status Validate() const;
};

/// The change of one parameter between two calibrations, file units.
struct ParamDrift {
  ParamId id = ParamId::kBiasX;  ///< the parameter
  ///@{
  /// The old value, the new value, and the change new - old.
  double old_value = 0.0, new_value = 0.0, change = 0.0;
  ///@}
  ///@{
  /// The old sigma, the new sigma, and the sigma of the change
  /// sqrt(old_sigma^2 + new_sigma^2).
  double old_sigma = 0.0, new_sigma = 0.0, sigma = 0.0;
  ///@}
  double z = 0.0;      ///< 0 when sigma is 0
  double limit = 0.0;  ///< configured drift limit (0: none)
  /// Estimated in the old result (else held) ...
  bool in_old = false, in_new = false;  ///< ... and in the new
  bool significant = false;             ///< |z| > threshold
  bool beyond_limit = false;            ///< limit > 0 and |change| > limit
  /// A turntable error estimated in only one of the two: a property of the
  /// table (or of the positions), not of the sensor: never counted as drift.
  bool table_property = false;
};

/// The comparison of two calibrations of the same instrument (CompareResults).
struct DriftReport {
  std::vector<ParamDrift> params;  ///< every parameter estimated in either, canonical order
  double z_threshold = 3.0;        ///< DriftOptions::z_threshold used
  double chi2 = 0.0;               ///< joint, over the sensor parameters estimated in both
  int chi2_dof = 0;                ///< its degrees of freedom: those parameters
  double chi2_p_value = 1.0;       ///< its p-value (1 when none was compared)
  std::vector<std::string> notes;  ///< e.g. a model change between the two
  /// The old result's QA verdict (DriftOptions::qa) ...
  QaVerdict old_verdict, new_verdict;  ///< ... and the new result's
  /// Any sensor parameter significant or beyond its limit. The turntable
  /// errors (Block::kTable) are properties of the table, not of the sensor:
  /// they are listed, flagged "(table)", and counted by TableChanged, not here.
  /// The in-run bias drift rates (Block::kDrift, bias_x_dt..) are the run's
  /// warm-up: listed, flagged "(run: in-run drift)", never counted.
  bool Drift() const;
  bool TableChanged() const;  ///< any turntable error significant or beyond its limit
  bool Failed() const;        ///< drift, or either result fails its QA verdict (exit 1)
};

/// Refuses (kInvalidInput) two results of different units of measure (output
/// unit, gravity unit); a note warns when their serial numbers differ.
/// Fails closed: refuses (kInvalidInput) when either result cannot be judged
/// (ValidateResult: sigmas missing or zero, a covariance that is not
/// symmetric positive semi-definite, ...), naming "old result"/"new result".
Expected<DriftReport> CompareResults(const CalibrationResult& old_result,
                                     const CalibrationResult& new_result,
                                     const DriftOptions& options);

/// The comparison for people, values in `new_result`'s people's units.
std::string FormatDrift(const DriftReport& d, const CalibrationResult& new_result);
/// The comparison as YAML (compare -o).
std::string DriftToYaml(const DriftReport& d);

}  // namespace abical

#endif  // ABICAL_QA_H_
