#include "abical/calibrate.h"

#include "abical/fit.h"
#include "abical/gravity_fit.h"
#include "abical/linear_fit.h"
#include "abical/result_io.h"
#include "abical/static_detect.h"
#include "abical/thermal.h"

namespace abical {
namespace {

// Each estimator takes its own options; these are the only places where a
// Config becomes them.
LinearFitOptions LinearFitOptionsFromConfig(const Config& c) {
  LinearFitOptions o;
  o.noise = c.noise;
  o.outlier_threshold = c.robust.outlier_threshold;
  o.output_unit = c.sensor.output_unit;
  o.nominal_scale = c.sensor.nominal_scale;
  return o;
}

FullFitOptions FullFitOptionsFromConfig(const Config& c) {
  FullFitOptions o;
  o.noise = c.noise;
  o.turntable = c.model.turntable;
  o.nonlinearity = c.model.nonlinearity;
  o.hold_unobservable = c.model.hold_unobservable;
  o.held = c.model.held;
  o.robust = c.robust;
  o.output_unit = c.sensor.output_unit;
  o.nominal_scale = c.sensor.nominal_scale;
  return o;
}

ThermalFitOptions ThermalFitOptionsFromConfig(const Config& c) {
  ThermalFitOptions o;
  o.base = FullFitOptionsFromConfig(c);
  o.thermal = c.thermal;
  return o;
}

GravityFitOptions GravityFitOptionsFromConfig(const Config& c) {
  GravityFitOptions o;
  o.gravity = c.gravity;
  o.noise = c.noise;
  o.robust = c.robust;
  o.output_unit = c.sensor.output_unit;
  o.nominal_scale = c.sensor.nominal_scale;
  return o;
}

}  // namespace

Expected<CalibrationResult> Calibrate(const Observations& obs, const Config& c) {
  if (Status s = c.Validate(); !s.ok()) return s;
  if (obs.OrientationKnown()) return FitWithConfig(obs.data, c);
  if (c.model.nonlinearity || !c.model.turntable.empty() || c.thermal.orders.Any()) {
    return InvalidInput(obs.data.source +
                        ": a tumble log (model gravity_norm) estimates no k2, no turntable "
                        "errors and no thermal model");
  }
  return FitGravityNorm(obs.data, GravityFitOptionsFromConfig(c));
}

// No Validate() here, as before Calibrate existed: montecarlo calls it per
// trial with a config validated once.
Expected<CalibrationResult> FitWithConfig(const Dataset& data, const Config& c) {
  if (c.thermal.orders.Any()) return FitThermal(data, ThermalFitOptionsFromConfig(c));
  if (c.model.type == "linear") return FitLinear(data, LinearFitOptionsFromConfig(c));
  return FitFull(data, FullFitOptionsFromConfig(c));
}

std::string ResultFileText(const CalibrationResult& result, const Observations& obs) {
  return ResultToYaml(result) + StaticIntervalsToYaml(obs.intervals, obs.scheme);
}

}  // namespace abical
