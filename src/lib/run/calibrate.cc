#include "abical/calibrate.h"

#include "abical/ingest.h"
#include "abical/qa.h"
#include "abical/result.h"
#include "estimation/fit.h"
#include "estimation/gravity_fit.h"
#include "estimation/linear_fit.h"
#include "estimation/thermal.h"
#include "util/io_util.h"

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
  o.drift = c.model.drift == "bias";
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

// No residual degree of freedom: the fit passes through the data, and
// neither chi2 nor the outlier test nor a residual sigma exists. Refused
// with the count (issue 14).
Expected<CalibrationResult> RefuseNoDof(Expected<CalibrationResult> r, const std::string& source,
                                        const std::string& item) {
  if (!r.ok() || r->fit.dof > 0) return r;
  const int params = static_cast<int>(r->estimated.size());
  return InvalidInput(source + ": " + std::to_string(r->fit.positions) + " " + item + "s give " +
                      std::to_string(r->fit.dof + params) + " readings for " +
                      std::to_string(params) + " parameters: " + std::to_string(r->fit.dof) +
                      " residual degrees of freedom; at least 1 is needed to check the fit: "
                      "add " +
                      item + "s or estimate fewer parameters");
}

}  // namespace

namespace {

Expected<CalibrationResult> Dispatch(const Observations& obs, const Config& c) {
  if (obs.OrientationKnown()) return FitWithConfig(obs.data, c);
  if (c.model.drift == "bias") {
    return InvalidInput(obs.data.source +
                        ": a tumble log (model gravity_norm) fits no bias drift (--drift bias): "
                        "it needs a turntable run with known positions");
  }
  if (c.model.nonlinearity || !c.model.turntable.empty() || c.thermal.orders.Any()) {
    return InvalidInput(obs.data.source +
                        ": a tumble log (model gravity_norm) estimates no k2, no turntable "
                        "errors and no thermal model");
  }
  return RefuseNoDof(FitGravityNorm(obs.data, GravityFitOptionsFromConfig(c)), obs.data.source,
                     "still interval");
}

}  // namespace

Expected<CalibrationResult> Calibrate(const Observations& obs, const Config& c) {
  if (Status s = c.Validate(); !s.ok()) return s;
  auto r = Dispatch(obs, c);
  if (!r.ok()) return r;
  r->gravity_unit = c.gravity.unit;
  // The uncertainty budget (qa.h) with what the config declares.
  ComputeBudget(c.qa_policy, &*r);
  return r;
}

// No Validate() here, as before Calibrate existed: montecarlo calls it per
// trial with a config validated once.
Expected<CalibrationResult> FitWithConfig(const Dataset& data, const Config& c) {
  return FitWithConfig(data, c, /*diagnostics=*/true);
}

Expected<CalibrationResult> FitWithConfig(const Dataset& data, const Config& c, bool diagnostics) {
  if (c.thermal.orders.Any()) {
    return RefuseNoDof(FitThermal(data, ThermalFitOptionsFromConfig(c)), data.source, "position");
  }
  if (c.model.type == "linear") {
    auto r = RefuseNoDof(FitLinear(data, LinearFitOptionsFromConfig(c)), data.source, "position");
    // The linear fit weights each axis alone: the angle noise's correlation
    // across axes is left out (issue 14, measured by Monte Carlo).
    if (r.ok() && c.noise.angle_sigma_arcsec > 0.0) {
      r->warnings.push_back(
          "model linear with noise.angle_sigma_arcsec " + FormatDouble(c.noise.angle_sigma_arcsec) +
          ": the linear fit weights each axis alone and leaves out the correlation the angle "
          "noise puts across the axes; its sigma are consistent with its own scatter but above "
          "the Cramer-Rao bound (measured on the eight scheme at 5 arcsec: 11-14x on the "
          "biases, 1.2-2.2x on the others), which the full model reaches: use model.type full "
          "(--model full)");
    }
    return r;
  }
  FullFitOptions o = FullFitOptionsFromConfig(c);
  o.diagnostics = diagnostics;
  return RefuseNoDof(FitFull(data, o), data.source, "position");
}

std::string ResultFileText(const CalibrationResult& result, const Observations& obs) {
  return ResultToYaml(result) + StaticIntervalsToYaml(obs.intervals, obs.scheme);
}

}  // namespace abical
