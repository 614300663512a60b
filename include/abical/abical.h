/// \file
/// The whole public API of the abical library, in one include.
///
/// \code
///   #include "abical/abical.h"
///   auto config = abical::LoadConfigFile("configs/eight_position.yaml");
///   auto obs = abical::LoadObservations("datasets/abi_eight.csv", config->ingest);
///   auto result = abical::Calibrate(*obs, *config);
/// \endcode
///
/// Every header here is installed; the library's internals (the headers under
/// src/lib) are not. docs/architecture.md draws the layers.
#ifndef ABICAL_ABICAL_H_
#define ABICAL_ABICAL_H_

#include "abical/version.h"  // ABICAL_VERSION, the git hash it was built from

#include "abical/apply.h"      // readings to specific force, inclination, toolface
#include "abical/calibrate.h"  // Calibrate, Monte Carlo, the split check
#include "abical/config.h"     // a run's config file
#include "abical/design.h"     // what positions determine, optimal positions, dwell, drift
#include "abical/ingest.h"     // the CSV reader, Dataset, static detection, LoadObservations
#include "abical/model.h"      // parameters, the measurement model, units, schemes, thermal model
#include "abical/noise.h"      // Allan deviation, noise terms, NoiseModel
#include "abical/options.h"    // the options of each part, with their defaults
#include "abical/qa.h"         // the QA verdict, budget, compare
#include "abical/registry.h"   // the calibration registry
#include "abical/report.h"     // the HTML report, PDF certificate, text summary
#include "abical/result.h"     // CalibrationResult, its file, JSON, exports
#include "abical/simulate.h"   // simulated runs
#include "abical/status.h"     // Status, Expected<T>, limits, progress, the file rules

/// \namespace abical
/// The abical library: every public type and function.

/// \namespace abical::choices
/// The words each enumerated option accepts (options.h).

/// \namespace abical::limits
/// Upper limits on the sizes an input can ask for (status.h).

#endif  // ABICAL_ABICAL_H_
