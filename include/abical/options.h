// The options of each part of a run (one struct per config section, each with
// Validate()), after the words each enumerated option accepts.
//
// The words each enumerated option accepts: one list per option, read both by
// the config's validation (options.h, ingest.h) and by the command line, which
// checks a flag's word at parse time and blames the flag.
#ifndef ABICAL_OPTIONS_H_
#define ABICAL_OPTIONS_H_

#include <array>
#include <cmath>
#include <cstddef>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "abical/model.h"
#include "abical/status.h"

namespace abical::choices {

inline constexpr std::array<const char*, 2> kModelType = {"full", "linear"};      // model.type
inline constexpr std::array<const char*, 3> kLoss = {"none", "huber", "cauchy"};  // robust.loss
inline constexpr std::array<const char*, 2> kGravityUnit = {"g", "m/s2"};         // gravity.unit
inline constexpr std::array<const char*, 2> kOrientation = {"known",
                                                            "unknown"};  // ingest.orientation
inline constexpr std::array<const char*, 3> kLogFormat = {"auto", "csv",
                                                          "imu_tk"};         // ingest.format
inline constexpr std::array<const char*, 2> kRowSigma = {"mean", "sample"};  // ingest.row_sigma
inline constexpr std::array<const char*, 3> kMisfit = {"estimate", "scale",
                                                       "none"};  // noise.misfit

template <std::size_t N>
bool IsOneOf(std::string_view v, const std::array<const char*, N>& words) {
  for (const char* w : words)
    if (v == w) return true;
  return false;
}

// "none, huber or cauchy"
template <std::size_t N>
std::string OrList(const std::array<const char*, N>& words) {
  std::string s;
  for (std::size_t i = 0; i < N; ++i) {
    if (i > 0) s += i + 1 == N ? " or " : ", ";
    s += words[i];
  }
  return s;
}

template <std::size_t N>
std::vector<std::string> ToVector(const std::array<const char*, N>& words) {
  return std::vector<std::string>(words.begin(), words.end());
}

}  // namespace abical::choices

// =============================================================================
// The options of each part of a run, one struct per config section, each
// next to nothing but the model types (layer 1: an estimator, the noise model
// or a report includes this, never config.h). Every field has its default
// here; every struct checks itself with Validate() (one line per bad key,
// without the file: Config::Validate, config.h, prefixes the source). The
// bodies of the Validate()s are in config.cc, with the loader.
//
// What configures what:
//   PlanOptions      simulate, design, montecarlo (the plan of a run)
//   NoiseOptions     the noise model (noise.h) of every fit; the plan's prediction
//   ModelOptions     which estimator and which parameters (calibrate.h dispatches)
//   RobustOptions    the loss and outlier threshold of every fit
//   SensorOptions    units of the result, summaries and reports
//   GravityOptions   the gravity-norm fit (gravity_fit.h)
//   ThermalOptions   the thermal fit (thermal.h)
//   QaLimit          the pass/fail and drift limits of report.h and compare.h
//   QaPolicy         the verdict's other checks and the declared uncertainties (qa.h)
//   UnitInfo         the unit under test and the lab (unit:), recorded in the result
// (ingest.* and static.* are IngestOptions, ingest.h, and
// StaticDetectOptions, static_detect.h.)
// =============================================================================
namespace abical {

struct NoiseModel;  // allan.h: a noise model, held here by pointer only

// The plan of a run: what simulate, design and montecarlo use.
struct PlanOptions {
  std::string scheme = "eight";       // eight | twelve | path to a scheme YAML
  double tilt_deg = kOptimalTiltDeg;  // theta1 of the eight scheme
  int samples_per_position = 100;     // samples averaged at each position
  Status Validate() const;            // one line per bad key; Config::Validate adds the source
};

struct NoiseOptions {
  double sigma = 1e-5;              // per-sample output noise, output units (plan, prediction)
  double sigma_floor = 0.0;         // lower bound on each axis' per-sample scatter in the fit
  double angle_sigma_arcsec = 0.0;  // table angle-setting error per position, 1 sigma
  bool angle_sigma_auto = false;    // angle_sigma_arcsec: auto (estimated by REML)
  // Correlated samples: a position mean's variance from batch means is used
  // when its per-axis ratio to s^2/n exceeds this (docs/estimators.md).
  double correlation_ratio = 1.5;
  std::string misfit = "estimate";  // estimate | scale | none, when chi2 rejects at misfit_p
  double misfit_p = 0.01;
  // A noise model (abical noise -o; allan.h), from noise.model (a path relative
  // to the config) or calibrate --noise: a position mean's variance is at least
  // the model's Allan variance at its dwell (docs/estimators.md). Null: none.
  std::string model_path;
  std::shared_ptr<const NoiseModel> model;
  Status Validate() const;  // one line per bad key; Config::Validate adds the source
};

struct ModelOptions {
  std::string type = "full";       // full | linear
  std::vector<ParamId> turntable;  // turntable errors to estimate (model.h ids)
  bool nonlinearity = false;       // estimate k2_x, k2_y, k2_z
  // none | bias: estimate a linear bias drift in time, bias_x_dt.. (output
  // units per second about the mean time of the positions; the positions need
  // their times). The full fit only (DriftCompatibility).
  std::string drift = "none";
  bool hold_unobservable = false;  // hold, rather than refuse, what cannot be estimated
  std::map<ParamId, double> held;  // values of parameters not estimated (default 0)
  Status Validate() const;         // one line per bad key; Config::Validate adds the source
};

struct RobustOptions {
  std::string loss = "none";       // none | huber | cauchy
  double loss_scale = 3.0;         // in sigma units of the whitened residual
  double outlier_threshold = 4.0;  // a position whose normalised residual exceeds this is listed
  Status Validate() const;         // one line per bad key; Config::Validate adds the source
};

struct SensorOptions {
  std::string output_unit = "g";  // V, mA, counts or g: for people only
  double nominal_scale = 1.0;     // output units per g; ppm deviations are against it
  Status Validate() const;        // one line per bad key; Config::Validate adds the source
};

// The field calibration without known orientations (model gravity_norm):
// every still interval's |f_b| equals the local gravity, which is an input
// (it cannot be estimated: it is indistinguishable from a common scale).
struct GravityOptions {
  double local = 1.0;       // magnitude of local gravity, in `unit`
  std::string unit = "g";   // g (scales per that g) | m/s2 (scales per 9.80665 m/s^2)
  Status Validate() const;  // one line per bad key; Config::Validate adds the source
};

// Temperature dependence of the triad (thermal_model.h, issue 9): each
// group's parameters are polynomials in T - t_ref_c; all orders 0 = the
// isothermal fit.
struct ThermalOptions {
  double t_ref_c = NAN;  // reference temperature, degC; NaN (absent) = mean plateau temperature
  ThermalOrders orders;  // keys bias, scale, mis, k2: order 0..3 of each group (default 0)
  double plateau_tolerance_c =
      2.0;                   // positions whose mean temperatures differ less are one plateau
  double max_drift_c = 1.0;  // a position whose temp_c spans more during its dwell is flagged
  Status Validate() const;   // one line per bad key; Config::Validate adds the source
};

// model.drift bias with what cannot fit it: the linear model, a thermal
// model, a tumble log (orientation unknown). One line, without the file.
Status DriftCompatibility(const ModelOptions& model, const ThermalOptions& thermal,
                          const std::string& orientation);

struct QaLimit {
  double min = -1e300;  // allowed range of the value, file units
  double max = 1e300;
  double drift = 0.0;  // allowed |change| between calibrations (0: none set)
  bool HasMin() const { return min > -1e299; }
  bool HasMax() const { return max < 1e299; }
  // min <= max, both finite when set (NaN is refused), drift >= 0 and finite.
  Status Validate() const;
};

// The qa.* keys that are not parameter names (docs/qa.md, "The verdict"):
// what the verdict (qa.h) checks beyond the parameter limits, and what the
// lab declares for the uncertainty budget (type B, as standard uncertainties).
struct QaPolicy {
  double min_p = 1e-3;      // qa.min_p: chi2's p-value (before any misfit handling) must exceed it
  double max_misfit = 0.0;  // qa.max_misfit: accepted misfit component, arcsec (angle
                            // setting) or ug (gravity norm); 0: a needed misfit fails
  int max_outliers = 0;     // qa.max_outliers
  double coverage_factor = 2.0;                 // qa.coverage_factor: U = k u
  double table_angle_uncertainty_arcsec = 0.0;  // qa.table_angle_uncertainty_arcsec, 1 sigma
  // qa.table_step_uncertainty_ppm, 1 sigma: the encoders' step-size accuracy
  // (tilt_scale, rotary_scale), where table_angle_uncertainty_arcsec bounds
  // the angle errors (zero, level, non-orthogonality, harmonics).
  double table_step_uncertainty_ppm = 0.0;
  double gravity_uncertainty_ppm = 0.0;    // qa.gravity_uncertainty_ppm, 1 sigma
  double temperature_uncertainty_c = 0.0;  // qa.temperature_uncertainty_c, 1 sigma
  Status Validate() const;
};

// The unit under test and the lab's set-up (config section unit:): every
// field optional ("" / NaN: not given), printed and recorded when present.
struct UnitInfo {
  std::string serial, model, operator_name, turntable_id, gravity_source;
  double local_gravity = NAN;   // local gravity as the lab knows it, in gravity_unit
  std::string gravity_unit;     // of local_gravity: g or m/s2 ("" when not given)
  double ambient_temp_c = NAN;  // ambient temperature during the run, degC
  bool Empty() const;
  Status Validate() const;
};

}  // namespace abical

#endif  // ABICAL_OPTIONS_H_
