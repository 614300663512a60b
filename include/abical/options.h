/// \file
/// The options of a run, one struct per config section with its defaults and
/// Validate(), and the words each enumerated option accepts (abical::choices).
///
/// The words: one list per option, read both by
/// the config's validation (options.h, ingest.h) and by the command line, which
/// checks a flag's word at parse time and blames the flag.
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

inline constexpr std::array<const char*, 2> kModelType = {"full", "linear"};      ///< model.type
inline constexpr std::array<const char*, 3> kLoss = {"none", "huber", "cauchy"};  ///< robust.loss
inline constexpr std::array<const char*, 2> kGravityUnit = {"g", "m/s2"};         ///< gravity.unit
inline constexpr std::array<const char*, 2> kOrientation = {"known",
                                                            "unknown"};  ///< ingest.orientation
inline constexpr std::array<const char*, 3> kLogFormat = {"auto", "csv",
                                                          "imu_tk"};         ///< ingest.format
inline constexpr std::array<const char*, 2> kRowSigma = {"mean", "sample"};  ///< ingest.row_sigma
inline constexpr std::array<const char*, 3> kMisfit = {"estimate", "scale",
                                                       "none"};  ///< noise.misfit

/// True when `v` is one of `words`.
template <std::size_t N>
bool IsOneOf(std::string_view v, const std::array<const char*, N>& words) {
  for (const char* w : words)
    if (v == w) return true;
  return false;
}

/// The words for a message: "none, huber or cauchy".
template <std::size_t N>
std::string OrList(const std::array<const char*, N>& words) {
  std::string s;
  for (std::size_t i = 0; i < N; ++i) {
    if (i > 0) s += i + 1 == N ? " or " : ", ";
    s += words[i];
  }
  return s;
}

/// The words as strings (for the command line's choice checks).
template <std::size_t N>
std::vector<std::string> ToVector(const std::array<const char*, N>& words) {
  return std::vector<std::string>(words.begin(), words.end());
}

}  // namespace abical::choices

// =============================================================================
/// \file
/// \details The options of each part of a run, one struct per config section, each
/// next to nothing but the model types (layer 1: an estimator, the noise model
/// or a report includes this, never config.h). Every field has its default
/// here; every struct checks itself with Validate() (one line per bad key,
/// without the file: Config::Validate, config.h, prefixes the source). The
/// bodies of the Validate()s are in config.cc, with the loader.
///
/// What configures what:
/// \verbatim
///   PlanOptions      simulate, design, montecarlo (the plan of a run)
///   NoiseOptions     the noise model (noise.h) of every fit; the plan's prediction
///   ModelOptions     which estimator and which parameters (calibrate.h dispatches)
///   RobustOptions    the loss and outlier threshold of every fit
///   SensorOptions    units of the result, summaries and reports
///   GravityOptions   the gravity-norm fit (a tumble log)
///   ThermalOptions   the thermal fit (thermal orders set)
///   QaLimit          the pass/fail and drift limits of report.h and qa.h
///   QaPolicy         the verdict's other checks and the declared uncertainties (qa.h)
///   UnitInfo         the unit under test and the lab (unit:), recorded in the result
/// \endverbatim
/// (ingest.* and static.* are IngestOptions, ingest.h, and
/// StaticDetectOptions, both in ingest.h.)
// =============================================================================
namespace abical {

struct NoiseModel;  ///< noise.h: a noise model, held here by pointer only

/// The plan of a run: what simulate, design and montecarlo use (config
/// section plan:).
struct PlanOptions {
  /// The calibration scheme: `eight` (the eight-position scheme at
  /// `tilt_deg`), `twelve`, or the path of a scheme YAML. Default "eight".
  std::string scheme = "eight";
  /// Tilt theta1 of the eight-position scheme, deg. Default kOptimalTiltDeg
  /// (35.26 deg = atan(1/sqrt 2), the D-optimal tilt of the linear model).
  double tilt_deg = kOptimalTiltDeg;
  /// Samples averaged at each position (simulated, or assumed by design's
  /// prediction), 1 to limits::kMaxSamplesPerPosition. Default 100.
  int samples_per_position = 100;
  Status Validate() const;  ///< one line per bad key; Config::Validate adds the source
};

/// The noise model of every fit and of the plan's prediction (config section
/// noise:).
struct NoiseOptions {
  /// Per-sample output noise (1 sigma, per axis), output units: what simulate
  /// adds and what design and montecarlo's prediction assume. A fit uses the
  /// scatter it observes instead. Must be >= 0. Default 1e-5 (output units).
  double sigma = 1e-5;
  /// Lower bound on each axis' per-sample scatter in the fit, output units: a
  /// quantised output with zero scatter, or a position with a single sample,
  /// is fitted at this sigma instead of being refused. Must be >= 0. Default 0
  /// (no floor).
  double sigma_floor = 0.0;
  /// The table's angle-setting error per position, arcsec, 1 sigma: added to
  /// each position mean's covariance through the model's angle derivatives.
  /// Must be >= 0. Default 0 (the angles are exact).
  double angle_sigma_arcsec = 0.0;
  /// True when the config says `angle_sigma_arcsec: auto`: the angle-setting
  /// sigma is estimated by REML (whatever chi2 says). Default false.
  bool angle_sigma_auto = false;
  /// Correlated samples: a position mean's variance from batch means is used
  /// when its per-axis ratio to s^2/n exceeds this (docs/estimators.md).
  /// Must be >= 1. Default 1.5.
  double correlation_ratio = 1.5;
  /// What a fit does when chi2 rejects the noise model at `misfit_p`:
  /// `estimate` adds a misfit component estimated by REML (an angle-setting
  /// error per position in the turntable fits, an error of each interval's
  /// |f| in the gravity-norm fit; not with a robust loss), `scale` multiplies
  /// the covariance by chi2 / dof, `none` only warns (choices::kMisfit). The
  /// thermal fit scales for both `estimate` and `scale`; the linear fit does
  /// not read this option. Default "estimate".
  std::string misfit = "estimate";
  /// The p-value below which chi2 rejects the noise model (`misfit`), in
  /// (0, 1). Default 0.01.
  double misfit_p = 0.01;
  /// The path of a noise model (abical noise -o; noise.h) as given by
  /// noise.model (relative to the config) or calibrate --noise. Default ""
  /// (none).
  std::string model_path;
  /// The noise model read from `model_path`: a position mean's variance is at
  /// least the model's Allan variance at its dwell (docs/estimators.md).
  /// Default null (none).
  std::shared_ptr<const NoiseModel> model;
  Status Validate() const;  ///< one line per bad key; Config::Validate adds the source
};

/// Which estimator, and which parameters it estimates (config section model:).
struct ModelOptions {
  /// The estimator for positions of known orientation: `full` (nonlinear) or
  /// `linear` (choices::kModelType). Default "full".
  std::string type = "full";
  /// Turntable errors to estimate besides the triad's parameters (model.h ids,
  /// e.g. from ParseTurntableList). Default empty (none).
  std::vector<ParamId> turntable;
  /// Estimate the second-order terms k2_x, k2_y, k2_z. Default false.
  bool nonlinearity = false;
  /// none | bias: estimate a linear bias drift in time, bias_x_dt.. (output
  /// units per second about the mean time of the positions; the positions need
  /// their times). The full fit only (DriftCompatibility). Default "none".
  std::string drift = "none";
  /// Hold, rather than refuse, the turntable and k2 parameters the positions
  /// cannot estimate (at their `held` value; a warning says so). An
  /// unobservable bias, scale or misalignment is refused either way. Default
  /// false: an unobservable parameter is an error (kUnobservable).
  bool hold_unobservable = false;
  /// Values of parameters not estimated, in file units (model.h's FileUnit).
  /// A parameter not listed is held at 0. Default empty.
  std::map<ParamId, double> held;
  Status Validate() const;  ///< one line per bad key; Config::Validate adds the source
};

/// The loss and the outlier threshold of every fit (config section robust:).
struct RobustOptions {
  /// The loss on the whitened residuals: `none` (least squares), `huber` or
  /// `cauchy` (choices::kLoss); a robust loss gets a sandwich covariance.
  /// Default "none".
  std::string loss = "none";
  /// The robust loss's scale, in sigma units of the whitened residual; > 0.
  /// Default 3.
  double loss_scale = 3.0;
  /// A position whose normalised residual exceeds this is listed as an
  /// outlier (it stays in the fit); > 0. Default 4.
  double outlier_threshold = 4.0;
  Status Validate() const;  ///< one line per bad key; Config::Validate adds the source
};

/// The sensor's units (config section sensor:).
struct SensorOptions {
  /// The name of the output unit (V, mA, counts or g), for people and for
  /// checking a CSV header's `vx [unit]`; it changes no number. Default "g".
  std::string output_unit = "g";
  /// Nominal scale, output units per g: ppm deviations of the scales are
  /// against it. Finite and non-zero. Default 1.
  double nominal_scale = 1.0;
  Status Validate() const;  ///< one line per bad key; Config::Validate adds the source
};

/// The field calibration without known orientations (model gravity_norm):
/// every still interval's |f_b| equals the local gravity, which is an input
/// (it cannot be estimated: it is indistinguishable from a common scale).
/// Config section gravity:.
struct GravityOptions {
  /// Magnitude of local gravity, in `unit`; finite and > 0. Default 1 (g).
  double local = 1.0;
  /// The unit of `local` and of the result's scales: `g` (scales per that g)
  /// or `m/s2` (scales per 9.80665 m/s^2) (choices::kGravityUnit). Default "g".
  std::string unit = "g";
  Status Validate() const;  ///< one line per bad key; Config::Validate adds the source
};

/// Temperature dependence of the triad (model.h's thermal model): each
/// group's parameters are polynomials in T - t_ref_c; all orders 0 = the
/// isothermal fit. Config section thermal:.
struct ThermalOptions {
  /// Reference temperature, degC. Default NaN (absent): the mean plateau
  /// temperature.
  double t_ref_c = NAN;
  /// Keys bias, scale, mis, k2: the polynomial order, 0 to kMaxThermalOrder, of
  /// each group. Default 0 for every group (no thermal model).
  ThermalOrders orders;
  /// Positions whose mean temperatures differ by less than this, degC, are one
  /// plateau; > 0. Default 2.
  double plateau_tolerance_c = 2.0;
  /// A position whose temp_c spans more than this, degC, during its dwell is
  /// flagged; > 0. Default 1.
  double max_drift_c = 1.0;
  Status Validate() const;  ///< one line per bad key; Config::Validate adds the source
};

/// model.drift bias with what cannot fit it: the linear model, a thermal
/// model, a tumble log (orientation unknown). One line, without the file.
Status DriftCompatibility(const ModelOptions& model, const ThermalOptions& thermal,
                          const std::string& orientation);

/// The QA limits of one parameter (config keys qa.NAME.min, qa.NAME.max,
/// qa.NAME.drift), in file units: the pass/fail of report.h and the drift
/// check of qa.h.
struct QaLimit {
  /// The smallest allowed value, file units. Default -1e300 (no minimum).
  double min = -1e300;
  /// The largest allowed value, file units. Default 1e300 (no maximum).
  double max = 1e300;
  /// The allowed |change| between calibrations, file units. Default 0 (no
  /// drift limit set).
  double drift = 0.0;
  bool HasMin() const { return min > -1e299; }  ///< a minimum was set
  bool HasMax() const { return max < 1e299; }   ///< a maximum was set
  /// min <= max and neither NaN; drift >= 0 and finite.
  Status Validate() const;
};

/// The qa.* keys that are not parameter names (docs/qa.md, "The verdict"):
/// what the verdict (qa.h) checks beyond the parameter limits, and what the
/// lab declares for the uncertainty budget (type B, as standard uncertainties).
struct QaPolicy {
  /// qa.min_p: chi2's p-value (before any misfit handling) must exceed it, in
  /// [0, 1). Default 1e-3.
  double min_p = 1e-3;
  /// qa.max_misfit: the accepted misfit component, arcsec (angle setting) or
  /// ug (gravity norm). Default 0: a fit that needed a misfit component fails.
  double max_misfit = 0.0;
  /// qa.max_outliers: the number of outlier positions allowed. Default 0.
  int max_outliers = 0;
  /// qa.coverage_factor: k of the expanded uncertainty U = k u; > 0.
  /// Default 2.
  double coverage_factor = 2.0;
  /// qa.table_angle_uncertainty_arcsec, 1 sigma: the table's angle errors
  /// (zero, level, non-orthogonality, harmonics). Default 0 (not declared).
  double table_angle_uncertainty_arcsec = 0.0;
  /// qa.table_step_uncertainty_ppm, 1 sigma: the encoders' step-size accuracy
  /// (tilt_scale, rotary_scale), where table_angle_uncertainty_arcsec bounds
  /// the angle errors (zero, level, non-orthogonality, harmonics). Default 0
  /// (not declared).
  double table_step_uncertainty_ppm = 0.0;
  /// qa.gravity_uncertainty_ppm, 1 sigma: of the local gravity. Default 0
  /// (not declared).
  double gravity_uncertainty_ppm = 0.0;
  /// qa.temperature_uncertainty_c, 1 sigma, degC: of the temperature sensor.
  /// Default 0 (not declared).
  double temperature_uncertainty_c = 0.0;
  /// Every value finite and >= 0 (min_p in [0, 1), coverage_factor > 0).
  Status Validate() const;
};

/// The unit under test and the lab's set-up (config section unit:): every
/// field optional ("" / NaN: not given), printed and recorded when present.
struct UnitInfo {
  ///@{
  /// Free text as given (unit.serial, unit.model, unit.operator,
  /// unit.turntable_id, unit.gravity_source). Default "" (not given).
  std::string serial, model, operator_name, turntable_id, gravity_source;
  ///@}
  /// Local gravity as the lab knows it, in gravity_unit; > 0. Default NaN (not
  /// given).
  double local_gravity = NAN;
  /// The unit of local_gravity: g or m/s2. Default "" (not given).
  std::string gravity_unit;
  /// Ambient temperature during the run, degC. Default NaN (not given).
  double ambient_temp_c = NAN;
  bool Empty() const;       ///< no field given
  Status Validate() const;  ///< local_gravity > 0 and gravity_unit g or m/s2, when given
};

// =============================================================================
/// \file
/// \details The options of `abical run` (docs/lab.md): the config's table:, stream:
/// and run: sections.
// =============================================================================

/// table: the turntable's remote language as a line-protocol template
/// (docs/formats.md). Commands come only from here; nothing a reply says is
/// ever executed.
struct TableOptions {
  std::string connect;            ///< tcp://HOST:PORT | serial:///dev/X?baud=..; "" = no table:
  std::string eol = "\r\n";       ///< written after every command; replies end with it or "\n"
  double timeout_s = 5.0;         ///< for each reply (and the connection)
  std::vector<std::string> init;  ///< sent once after connecting, each acked
  std::vector<std::string> move;  ///< templates with {tilt} {rotary} (degrees), each acked
  std::string ack;                ///< PCRE2 pattern every command's reply must match; "": none
  std::string error;              ///< PCRE2 pattern of an error reply, group (?P<message>) optional
  std::string position_query;     ///< position.query: the table's own angles; "": not asked
  std::string position_reply;     ///< position.reply: groups (?P<tilt>) and (?P<rotary>)
  std::string in_position_query;  ///< in_position.query; "": the move's ack means arrived
  std::string in_position_reply;  ///< in_position.reply: the pattern of "arrived"
  double in_position_poll_s = 0.2;       ///< in_position.poll_s
  double in_position_timeout_s = 120.0;  ///< in_position.timeout_s: at most this per move
  std::string stop;                ///< sent on SIGINT, SIGTERM, any error while moving, at exit
  double tilt_min_deg = -400.0;    ///< limits.tilt_deg[0]: a plan below is refused
  double tilt_max_deg = 400.0;     ///< limits.tilt_deg[1]
  double rotary_min_deg = -400.0;  ///< limits.rotary_deg[0]
  double rotary_max_deg = 400.0;   ///< limits.rotary_deg[1]
  /// A table: section was given.
  bool present() const { return !connect.empty(); }
  /// Every bad key, one line each (patterns compiled, templates checked).
  Status Validate() const;
};

/// stream: the triad's lines.
struct StreamOptions {
  std::string connect;  ///< tcp://, udp://, serial://; "" with exec; "" and no exec = none
  std::vector<std::string> exec;  ///< exec: [prog, arg...]: the program's standard output
  /// Positional fields of a header-less line: vx vy vz (required), temp_c,
  /// time_s, "-" (ignored). Empty with header: true.
  std::vector<std::string> fields;
  bool header = false;     ///< the first line names the fields (columns: applies)
  std::string separator;   ///< "," ";" "\t" " "; "" = sniffed from the first line
  double rate_hz = 0.0;    ///< nominal sample rate (> 0): time-outs and the progress
  int skip_invalid = 10;   ///< unparsable lines skipped per hold before it is an error
  double timeout_s = 2.0;  ///< no line for this long is a stopped stream
  /// A stream: section was given.
  bool present() const { return !connect.empty() || !exec.empty(); }
  /// Every bad key, one line each.
  Status Validate() const;
};

/// run: what is done at each position.
struct RunOptions {
  double settle_s = 2.0;           ///< after in_position, before the still check
  double settle_timeout_s = 30.0;  ///< still not still after this long: an error
  double still_window_s = 0.5;     ///< the still check compares two windows this long
  double still_factor = 5.0;       ///< still: window means within this many sigma of each other
  double dwell_s = 30.0;           ///< recorded per position (seconds of samples)
  double direction_tolerance_deg = 5.0;  ///< a hold's gravity direction against the plan's
  /// Every bad key, one line each.
  Status Validate() const;
};

}  // namespace abical

#endif  // ABICAL_OPTIONS_H_
