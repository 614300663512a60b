// Recalibration drift: two results of the same instrument compared
// parameter by parameter.
//   change = new - old,  sigma_change = sqrt(sigma_old^2 + sigma_new^2)
// (independent calibrations), z = change / sigma_change. A parameter drifts
// significantly when |z| > z_threshold, and beyond its limit when a
// configured drift limit (qa.NAME.drift, file units) is exceeded.
// Over the parameters estimated in both, d^T (C_old + C_new)^-1 d is
// chi2(p) without drift: reported with its p-value for a joint view.
#ifndef ABICAL_COMPARE_H_
#define ABICAL_COMPARE_H_

#include <map>
#include <string>
#include <vector>

#include "abical/options.h"
#include "abical/qa.h"
#include "abical/result.h"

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

#endif  // ABICAL_COMPARE_H_
