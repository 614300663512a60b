// The end of every fit, shared by the estimators (internal: not installed);
// defined in estimation/diagnostics.cc.
#ifndef ABICAL_ESTIMATION_DIAGNOSTICS_H_
#define ABICAL_ESTIMATION_DIAGNOSTICS_H_

#include <string>

#include "abical/result.h"

namespace abical {

// The diagnostics every estimator ends with, written once: raises
// sigma_rel_diff to at least its value from cov_estimated / cov_predicted, and warns when chi2's
// p-value is below 0.001 (only where sigma came from the scatter), when the
// reported and predicted sigmas differ by more than 5%, and for each outlier.
// `item` names what a residual belongs to ("position", "still interval");
// `chi2_hint` says what may be wrong when chi2 is too large.
void FinishFitDiagnostics(const std::string& item, const std::string& chi2_hint,
                          CalibrationResult* r);

}  // namespace abical

#endif  // ABICAL_ESTIMATION_DIAGNOSTICS_H_
