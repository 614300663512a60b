// "Calibrate this file" as `abical calibrate` does it, in two calls:
//
//   auto obs = LoadObservations(path, config.ingest);   // ingest.h: any input kind
//   auto result = Calibrate(*obs, config);               // the estimator the config chooses
//   std::string text = ResultFileText(*result, *obs);    // the -o file's content
//
// Calibrate dispatches to the four estimators: a tumble log (orientation
// unknown) to the gravity-norm fit (gravity_fit.h), otherwise as
// FitWithConfig does: thermal when the config has thermal orders, else linear
// or full by model.type.
#ifndef ABICAL_CALIBRATE_H_
#define ABICAL_CALIBRATE_H_

#include <string>

#include "abical/config.h"
#include "abical/dataset.h"
#include "abical/ingest.h"
#include "abical/result.h"
#include "abical/status.h"

namespace abical {

// Fits `observations` as `config` says; refuses a config that does not
// validate, and k2, turntable or thermal terms for a tumble (gravity_norm
// estimates none of them).
Expected<CalibrationResult> Calibrate(const Observations& observations, const Config& config);

// Positions of known orientation (linear, full or thermal by the config).
// Used by montecarlo and the tests so that they fit exactly as
// `abical calibrate` does.
Expected<CalibrationResult> FitWithConfig(const Dataset& data, const Config& config);

// The result file of a calibration: ResultToYaml, then (logs only) the
// `static_intervals:` block of the observations.
std::string ResultFileText(const CalibrationResult& result, const Observations& observations);

}  // namespace abical

#endif  // ABICAL_CALIBRATE_H_
