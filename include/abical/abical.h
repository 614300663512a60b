// The whole public API of the abical library, in one include.
//
//   #include "abical/abical.h"
//   auto config = abical::LoadConfigFile("configs/eight_position.yaml");
//   auto obs = abical::LoadObservations("datasets/abi_eight.csv", config->ingest);
//   auto result = abical::Calibrate(*obs, *config);
//
// Every header here is installed; the library's internals (src/lib/internal,
// src/lib/estimation) are not. docs/architecture.md draws the layers.
#ifndef ABICAL_ABICAL_H_
#define ABICAL_ABICAL_H_

#include "abical/version.h"  // ABICAL_VERSION, the git hash it was built from

#include "abical/allan.h"                // Allan deviation and noise terms of a static log
#include "abical/apply.h"                // readings to specific force, inclination, toolface
#include "abical/calibrate.h"            // Calibrate(observations, config)
#include "abical/choices.h"              // the words each enumerated option accepts
#include "abical/compare.h"              // two calibrations: drift
#include "abical/config.h"               // a run's config file
#include "abical/csv.h"                  // the CSV reader the inputs share
#include "abical/dataset.h"              // per-position statistics of a positions CSV
#include "abical/design.h"               // what a set of positions can estimate, and how well
#include "abical/design_dwell.h"         // how long to hold each position, from a noise model
#include "abical/design_optimize.h"      // optimal positions
#include "abical/export.h"               // a calibration in imu_tk's and imucal's formats
#include "abical/ingest.h"               // any input to Observations
#include "abical/json.h"                 // every file as JSON
#include "abical/limits.h"               // the bounds every input is held to
#include "abical/model.h"                // parameters (ParamId), the measurement model
#include "abical/montecarlo.h"           // Monte Carlo check of the reported sigma
#include "abical/options.h"              // the options of each part, with their defaults
#include "abical/progress.h"             // ProgressFn: how far a long computation is
#include "abical/qa.h"                   // the QA verdict, table-error notices, uncertainty budget
#include "abical/report.h"               // the HTML report and its QA verdict
#include "abical/result.h"               // CalibrationResult
#include "abical/result_io.h"            // its YAML file
#include "abical/scheme.h"               // position schemes (eight, twelve, files)
#include "abical/simulate.h"             // simulated positions CSVs
#include "abical/simulate_continuous.h"  // simulated continuous logs
#include "abical/split_check.h"          // two halves of a log, calibrated and compared
#include "abical/static_detect.h"        // still intervals of a continuous log
#include "abical/status.h"               // Status, Expected<T>, exit codes
#include "abical/summary.h"              // the text summary of a result
#include "abical/thermal_model.h"        // temperature polynomials of the parameters
#include "abical/units.h"                // people's units: ug, ppm, arcsec

#endif  // ABICAL_ABICAL_H_
