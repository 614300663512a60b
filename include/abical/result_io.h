// The result file: CalibrationResult (result.h) to and from YAML, and the
// checks a reader applies before anything is judged from it. Used by the CLI,
// report, compare, apply and montecarlo; no estimator includes it.
#ifndef ABICAL_RESULT_IO_H_
#define ABICAL_RESULT_IO_H_

#include <string>
#include <utility>
#include <vector>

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

// The provenance of a run (result.h): this abical's version and git hash, the
// UTC time (SOURCE_DATE_EPOCH when set, so that two runs can be byte-identical),
// `command_line`, each input (role, path) with its size and SHA-256, and the
// unit: section. `config_path` (one of the inputs, or "") gives config_sha256.
// Inside the command's input-digest scope (internal/io_util.h, as calibrate
// runs) each digest is the one recorded while the readers parsed the file, so
// it is that of the bytes the numbers came from; outside one, the files are
// read now (HashFile).
Expected<Provenance> RecordProvenance(
    const std::string& command_line, const std::vector<std::pair<std::string, std::string>>& inputs,
    const std::string& config_path, const UnitInfo& unit);
// The file's size and SHA-256 (streamed; kIoError when it cannot be read).
Expected<InputFile> HashFile(const std::string& path);
// argv joined by spaces, each argument quoted ('...') when it holds anything
// but [A-Za-z0-9_./=:,+-].
std::string JoinCommandLine(const std::vector<std::string>& argv);

}  // namespace abical

#endif  // ABICAL_RESULT_IO_H_
