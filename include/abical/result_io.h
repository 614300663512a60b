// The result file: CalibrationResult (result.h) to and from YAML, and the
// checks a reader applies before anything is judged from it. Used by the CLI,
// report, compare, apply and montecarlo; no estimator includes it.
#ifndef ABICAL_RESULT_IO_H_
#define ABICAL_RESULT_IO_H_

#include <string>

#include "abical/result.h"
#include "abical/status.h"

namespace abical {

// Fail closed: every number a consumer (report, compare, apply) relies on is
// checked, so that none of them can judge from a result it cannot trust.
// Refuses (kInvalidInput, "SOURCE: KEY: problem") a nominal_scale that is not
// finite and non-zero, chi2 < 0 or not finite, a p-value outside [0, 1], a
// covariance (estimated, and predicted when present) that is not of the
// estimated parameters' size, not finite, not symmetric or not positive
// semi-definite, and an estimated parameter whose variance is not > 0.
Status ValidateResult(const CalibrationResult& r, const std::string& source);

std::string ResultToYaml(const CalibrationResult& r);
Expected<CalibrationResult> ParseResultYaml(const std::string& text, const std::string& source);
Expected<CalibrationResult> LoadResultFile(const std::string& path);

}  // namespace abical

#endif  // ABICAL_RESULT_IO_H_
