// One call for "fit this dataset as the config says": the estimator
// (linear or full) and its options from a Config. Used by montecarlo and the
// tests so that they fit exactly as `abical calibrate` does.
#ifndef ABICAL_CALIBRATE_H_
#define ABICAL_CALIBRATE_H_

#include "abical/config.h"
#include "abical/dataset.h"
#include "abical/result.h"
#include "abical/status.h"

namespace abical {

Expected<CalibrationResult> FitWithConfig(const Dataset& data, const Config& config);

}  // namespace abical

#endif  // ABICAL_CALIBRATE_H_
