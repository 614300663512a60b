// The full fit's output-unit normalisation (unit_scaling.cc; internal).
#ifndef ABICAL_ESTIMATION_UNIT_SCALING_H_
#define ABICAL_ESTIMATION_UNIT_SCALING_H_

#include "abical/ingest.h"
#include "abical/model.h"
#include "abical/result.h"
#include "estimation/fit.h"

namespace abical {
namespace estimation {

// A power of two near the linear start's mean |scale| (1 when none is finite):
// the unit the full fit runs in (unit_scaling.cc says why).
double NormalisingUnit(const Calibration& linear_start);
// Multiplies everything in output units by `f` (a power of two: exact): the
// calibration's bias, scale, k2 and drift; a result's covariances, rms, noise
// sigma and residuals too; a dataset's means and scatter; the options' sigma
// floor, noise model and held values.
void ScaleCalibration(double f, Calibration* c);
void ScaleResult(double f, CalibrationResult* r);
Dataset ScaledDataset(const Dataset& data, double f);
FullFitOptions ScaledOptions(const FullFitOptions& options, double f);

}  // namespace estimation
}  // namespace abical

#endif  // ABICAL_ESTIMATION_UNIT_SCALING_H_
