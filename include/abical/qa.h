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

#endif  // ABICAL_QA_H_
