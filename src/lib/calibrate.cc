#include "abical/calibrate.h"

#include "abical/fit.h"
#include "abical/linear_fit.h"
#include "abical/thermal.h"

namespace abical {

Expected<CalibrationResult> FitWithConfig(const Dataset& data, const Config& c) {
  if (c.thermal.orders.Any()) return FitThermal(data, ThermalFitOptionsFromConfig(c));
  if (c.model.type == "linear") {
    LinearFitOptions o;
    o.noise = c.noise;
    o.outlier_threshold = c.robust.outlier_threshold;
    o.output_unit = c.sensor.output_unit;
    o.nominal_scale = c.sensor.nominal_scale;
    return FitLinear(data, o);
  }
  FullFitOptions o;
  o.noise = c.noise;
  o.turntable = c.model.turntable;
  o.nonlinearity = c.model.nonlinearity;
  o.hold_unobservable = c.model.hold_unobservable;
  o.held = c.model.held;
  o.robust = c.robust;
  o.output_unit = c.sensor.output_unit;
  o.nominal_scale = c.sensor.nominal_scale;
  return FitFull(data, o);
}

}  // namespace abical
