#include "abical/config.h"
#include "abical/noise.h"

#include "abical/options.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "abical/status.h"
#include "util/io_util.h"
#include "util/yaml_util.h"

namespace abical {
namespace {

class Loader {
 public:
  explicit Loader(const std::string& source) : source_(source) {}

  std::string Where(const YAML::Node& n) const {
    return source_ + ":" + std::to_string(n.Mark().line + 1);
  }

  void Error(const YAML::Node& n, const std::string& what) {
    errors_.push_back(Where(n) + ": " + what);
  }

  // Checks that `map` has only `keys`; reports each unknown one.
  void OnlyKeys(const YAML::Node& map, const std::string& section,
                const std::set<std::string>& keys) {
    if (!map.IsMap()) {
      Error(map, "'" + section + "' must be a map");
      return;
    }
    for (const auto& kv : map) {
      const std::string k = kv.first.Scalar();
      if (!keys.count(k)) {
        std::string list;
        for (const auto& s : keys) list += (list.empty() ? "" : ", ") + s;
        errors_.push_back(Where(kv.first) + ": unknown key '" +
                          (section.empty() ? k : section + "." + k) + "' (known: " + list + ")");
      }
    }
  }

  template <typename T>
  void Get(const YAML::Node& map, const std::string& key, const std::string& path, T* out) {
    const YAML::Node n = map[key];
    if (!n) return;
    try {
      *out = n.as<T>();
    } catch (const YAML::Exception&) {
      Error(n, "'" + path + "' has a value of the wrong type ('" +
                   (n.IsScalar() ? n.Scalar() : std::string("not a scalar")) + "')");
      return;
    }
    if constexpr (std::is_floating_point_v<T>) {
      if (!std::isfinite(*out)) Error(n, "'" + path + "' must be finite");
    }
  }

  // A count, checked in the type it is used in: a whole number in [min, max]
  // (4294967297 is "out of range", not wrapped or a type error).
  void GetCount(const YAML::Node& map, const std::string& key, const std::string& path, int min,
                int max, int* out) {
    const YAML::Node n = map[key];
    if (!n) return;
    long long v = 0;
    try {
      v = n.as<long long>();
    } catch (const YAML::Exception&) {
      Error(n, "'" + path + "' must be a whole number (" + std::to_string(min) + ".." +
                   std::to_string(max) + "), not '" +
                   (n.IsScalar() ? n.Scalar() : std::string("not a scalar")) + "'");
      return;
    }
    if (v < min || v > max) {
      Error(n, "'" + path + "': " + n.Scalar() + " is out of range (" + std::to_string(min) + ".." +
                   std::to_string(max) + ")");
      return;
    }
    *out = static_cast<int>(v);
  }

  std::vector<std::string> errors_;

 private:
  const std::string& source_;
};

// "tilt_zero, tilt_axis_level, ..., rotary_h1s": every name a turntable list
// takes (and 'all').
std::string ExpectedTableNames() {
  std::string names;
  for (ParamId id : TableParams()) names += std::string(ParamName(id)) + ", ";
  return "(expected " + names + "all or none)";
}

}  // namespace

Expected<std::vector<ParamId>> ParseTurntableList(const std::string& list) {
  std::vector<ParamId> ids;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item.empty() || item == "none") continue;
    if (item == "all") {
      for (ParamId t : TableParams()) {
        if (std::find(ids.begin(), ids.end(), t) == ids.end()) ids.push_back(t);
      }
      continue;
    }
    auto id = ParamIdFromName(item);
    if (!id || BlockOf(*id) != Block::kTable) {
      return InvalidInput("unknown turntable error '" + item + "' " + ExpectedTableNames());
    }
    bool dup = false;
    for (ParamId x : ids) dup |= x == *id;
    if (!dup) ids.push_back(*id);
  }
  return ids;
}

namespace {

Status Problems(const std::vector<std::string>& e) {
  return e.empty() ? Status::Ok() : InvalidInput(JoinLines(e));
}

}  // namespace

Status PlanOptions::Validate() const {
  std::vector<std::string> e;
  if (samples_per_position < 1 || samples_per_position > limits::kMaxSamplesPerPosition)
    e.push_back("plan.samples_per_position must be in 1.." +
                std::to_string(limits::kMaxSamplesPerPosition));
  return Problems(e);
}

Status NoiseOptions::Validate() const {
  std::vector<std::string> e;
  if (!(sigma >= 0.0)) e.push_back("noise.sigma must be >= 0");
  if (!(sigma_floor >= 0.0)) e.push_back("noise.sigma_floor must be >= 0");
  if (!(angle_sigma_arcsec >= 0.0)) e.push_back("noise.angle_sigma_arcsec must be >= 0");
  if (!(correlation_ratio >= 1.0)) e.push_back("noise.correlation_ratio must be >= 1");
  if (!choices::IsOneOf(misfit, choices::kMisfit))
    e.push_back("noise.misfit must be " + choices::OrList(choices::kMisfit) + ", not '" + misfit +
                "'");
  if (!(misfit_p > 0.0 && misfit_p < 1.0)) e.push_back("noise.misfit_p must be in (0, 1)");
  return Problems(e);
}

Status ModelOptions::Validate() const {
  if (!choices::IsOneOf(type, choices::kModelType))
    return InvalidInput("model.type must be " + choices::OrList(choices::kModelType) + ", not '" +
                        type + "'");
  if (drift != "none" && drift != "bias")
    return InvalidInput("model.drift must be 'none' or 'bias', not '" + drift + "'");
  return Status::Ok();
}

Status DriftCompatibility(const ModelOptions& model, const ThermalOptions& thermal,
                          const std::string& orientation) {
  if (model.drift != "bias") return Status::Ok();
  if (model.type == "linear")
    return InvalidInput(
        "model.drift: bias (--drift bias) needs the full model; use model.type: full");
  if (thermal.orders.Any())
    return InvalidInput("model.drift: bias (--drift bias) is not fitted with a thermal model");
  if (orientation == "unknown")
    return InvalidInput(
        "model.drift: bias (--drift bias) is not fitted by the gravity-norm fit "
        "(ingest.orientation unknown): it needs a turntable run");
  return Status::Ok();
}

Status RobustOptions::Validate() const {
  std::vector<std::string> e;
  if (!choices::IsOneOf(loss, choices::kLoss))
    e.push_back("robust.loss must be " + choices::OrList(choices::kLoss) + ", not '" + loss + "'");
  if (!(loss_scale > 0.0)) e.push_back("robust.loss_scale must be > 0");
  if (!(outlier_threshold > 0.0)) e.push_back("robust.outlier_threshold must be > 0");
  return Problems(e);
}

Status SensorOptions::Validate() const {
  if (!(nominal_scale != 0.0) || !std::isfinite(nominal_scale))
    return InvalidInput("sensor.nominal_scale must be a finite non-zero number");
  return Status::Ok();
}

Status GravityOptions::Validate() const {
  std::vector<std::string> e;
  if (!(local > 0.0) || !std::isfinite(local))
    e.push_back("gravity.local must be a finite number > 0");
  if (!choices::IsOneOf(unit, choices::kGravityUnit))
    e.push_back("gravity.unit must be " + choices::OrList(choices::kGravityUnit) + ", not '" +
                unit + "'");
  return Problems(e);
}

Status ThermalOptions::Validate() const {
  std::vector<std::string> e;
  for (auto [name, order] : {std::pair{"bias", orders.bias}, std::pair{"scale", orders.scale},
                             std::pair{"mis", orders.mis}, std::pair{"k2", orders.k2}}) {
    if (order < 0 || order > kMaxThermalOrder)
      e.push_back(std::string("thermal.") + name + " must be an order 0.." +
                  std::to_string(kMaxThermalOrder) + ", not " + std::to_string(order));
  }
  if (!(plateau_tolerance_c > 0.0)) e.push_back("thermal.plateau_tolerance_c must be > 0");
  if (!(max_drift_c > 0.0)) e.push_back("thermal.max_drift_c must be > 0");
  return Problems(e);
}

Status QaLimit::Validate() const {
  std::vector<std::string> e;
  if (std::isnan(min) || std::isnan(max)) e.push_back("min and max must be numbers");
  if (min > max) e.push_back("min " + FormatDouble(min) + " > max " + FormatDouble(max));
  if (!(drift >= 0.0) || !std::isfinite(drift)) e.push_back("drift must be a finite number >= 0");
  return Problems(e);
}

Status QaPolicy::Validate() const {
  std::vector<std::string> e;
  if (!(min_p >= 0.0 && min_p < 1.0)) e.push_back("qa.min_p must be in [0, 1)");
  if (!(max_misfit >= 0.0) || !std::isfinite(max_misfit))
    e.push_back("qa.max_misfit must be a finite number >= 0");
  if (max_outliers < 0) e.push_back("qa.max_outliers must be >= 0");
  if (!(coverage_factor > 0.0) || !std::isfinite(coverage_factor))
    e.push_back("qa.coverage_factor must be a finite number > 0");
  for (auto [key, v] : {std::pair{"table_angle_uncertainty_arcsec", table_angle_uncertainty_arcsec},
                        std::pair{"table_step_uncertainty_ppm", table_step_uncertainty_ppm},
                        std::pair{"gravity_uncertainty_ppm", gravity_uncertainty_ppm},
                        std::pair{"temperature_uncertainty_c", temperature_uncertainty_c}}) {
    if (!(v >= 0.0) || !std::isfinite(v))
      e.push_back(std::string("qa.") + key + " must be a finite number >= 0");
  }
  return Problems(e);
}

bool UnitInfo::Empty() const {
  return serial.empty() && model.empty() && operator_name.empty() && turntable_id.empty() &&
         gravity_source.empty() && gravity_unit.empty() && std::isnan(local_gravity) &&
         std::isnan(ambient_temp_c);
}

Status UnitInfo::Validate() const {
  std::vector<std::string> e;
  if (!std::isnan(local_gravity) && !(local_gravity > 0.0))
    e.push_back("unit.local_gravity must be > 0");
  if (!gravity_unit.empty() && gravity_unit != "g" && gravity_unit != "m/s2")
    e.push_back("unit.gravity_unit must be 'g' or 'm/s2', not '" + gravity_unit + "'");
  return Problems(e);
}

Status Config::Validate() const {
  std::vector<std::string> e;
  const std::string where = source.empty() ? "config" : source;
  // The parts' own rules, in file order; then the rules across parts.
  for (const Status& s :
       {plan.Validate(), noise.Validate(), model.Validate(), robust.Validate(), sensor.Validate(),
        gravity.Validate(), thermal.Validate(), ingest.Validate(), qa_policy.Validate(),
        unit.Validate(), table.present() ? table.Validate() : Status::Ok(),
        stream.present() ? stream.Validate() : Status::Ok(), run.Validate()}) {
    if (s.ok()) continue;
    std::stringstream lines(s.message());
    for (std::string line; std::getline(lines, line);) e.push_back(where + ": " + line);
  }
  for (const auto& [id, lim] : qa) {
    if (Status v = lim.Validate(); !v.ok())
      e.push_back(where + ": qa." + ParamName(id) + ": " + v.message());
  }
  if (thermal.orders.Any() && model.type == "linear")
    e.push_back(where + ": thermal terms need the full model; use model.type: full");
  if (thermal.orders.k2 > 0 && !model.nonlinearity)
    e.push_back(where + ": thermal.k2 > 0 needs model.nonlinearity: true (k2 estimated)");
  if (model.type == "linear" && (!model.turntable.empty() || model.nonlinearity))
    e.push_back(where + ": the linear model has no turntable errors or k2; use model.type: full");
  if (Status d = DriftCompatibility(model, thermal, ingest.orientation); !d.ok())
    e.push_back(where + ": " + d.message());
  if (ingest.orientation == "unknown" &&
      (model.nonlinearity || !model.turntable.empty() || thermal.orders.Any()))
    e.push_back(where +
                ": ingest.orientation unknown (model gravity_norm) estimates no k2, "
                "no turntable errors and no thermal model");
  return Problems(e);
}

namespace {

void ParsePlan(const YAML::Node& n, Loader& L, PlanOptions* o) {
  L.OnlyKeys(n, "plan", {"scheme", "tilt_deg", "samples_per_position"});
  if (!n.IsMap()) return;
  L.Get(n, "scheme", "plan.scheme", &o->scheme);
  L.Get(n, "tilt_deg", "plan.tilt_deg", &o->tilt_deg);
  L.GetCount(n, "samples_per_position", "plan.samples_per_position", 1,
             limits::kMaxSamplesPerPosition, &o->samples_per_position);
}

void ParseNoise(const YAML::Node& n, Loader& L, NoiseOptions* o) {
  L.OnlyKeys(n, "noise",
             {"sigma", "sigma_floor", "angle_sigma_arcsec", "correlation_ratio", "misfit",
              "misfit_p", "model"});
  if (!n.IsMap()) return;
  L.Get(n, "sigma", "noise.sigma", &o->sigma);
  L.Get(n, "sigma_floor", "noise.sigma_floor", &o->sigma_floor);
  if (n["angle_sigma_arcsec"] && n["angle_sigma_arcsec"].IsScalar() &&
      n["angle_sigma_arcsec"].Scalar() == "auto") {
    o->angle_sigma_auto = true;
  } else {
    L.Get(n, "angle_sigma_arcsec", "noise.angle_sigma_arcsec", &o->angle_sigma_arcsec);
  }
  L.Get(n, "correlation_ratio", "noise.correlation_ratio", &o->correlation_ratio);
  L.Get(n, "misfit", "noise.misfit", &o->misfit);
  L.Get(n, "misfit_p", "noise.misfit_p", &o->misfit_p);
  L.Get(n, "model", "noise.model", &o->model_path);
}

// noise.model: the noise file, relative to the config's folder, read now.
Status LoadNoiseModelOption(const std::string& source, NoiseOptions* o) {
  if (o->model_path.empty()) return Status::Ok();
  std::string path = o->model_path;
  const size_t slash = source.rfind('/');
  if (path[0] != '/' && slash != std::string::npos) path = source.substr(0, slash + 1) + path;
  auto model = LoadNoiseModelFile(path);
  if (!model.ok()) return InvalidInput(source + ": noise.model: " + model.status().message());
  o->model_path = path;
  o->model = std::make_shared<const NoiseModel>(*model);
  return Status::Ok();
}

void ParseTurntable(const YAML::Node& t, Loader& L, std::vector<ParamId>* ids) {
  if (!t.IsSequence()) {
    L.Error(t, "'model.turntable' must be a list such as [tilt_axis_level]");
    return;
  }
  for (const auto& item : t) {
    if (item.IsScalar() && item.Scalar() == "all") {
      for (ParamId x : TableParams()) ids->push_back(x);
      continue;
    }
    auto id = ParamIdFromName(item.IsScalar() ? item.Scalar() : "");
    if (!id || BlockOf(*id) != Block::kTable) {
      L.Error(item, "'model.turntable': unknown turntable error '" +
                        (item.IsScalar() ? item.Scalar() : "?") + "' " + ExpectedTableNames());
    } else {
      ids->push_back(*id);
    }
  }
}

void ParseHeld(const YAML::Node& h, Loader& L, std::map<ParamId, double>* held) {
  if (!h.IsMap()) {
    L.Error(h, "'model.held' must be a map of parameter names to values");
    return;
  }
  for (const auto& kv : h) {
    auto id = ParamIdFromName(kv.first.Scalar());
    double v = 0.0;
    if (!id) {
      L.Error(kv.first, "'model.held': unknown parameter '" + kv.first.Scalar() + "'");
      continue;
    }
    try {
      v = kv.second.as<double>();
    } catch (const YAML::Exception&) {
      L.Error(kv.second, "'model.held." + kv.first.Scalar() + "' must be a number");
      continue;
    }
    if (!std::isfinite(v)) {
      L.Error(kv.second, "'model.held." + kv.first.Scalar() + "' must be finite");
      continue;
    }
    (*held)[*id] = v;
  }
}

void ParseModel(const YAML::Node& n, Loader& L, ModelOptions* o) {
  L.OnlyKeys(n, "model",
             {"type", "turntable", "nonlinearity", "hold_unobservable", "held", "drift"});
  if (!n.IsMap()) return;
  L.Get(n, "type", "model.type", &o->type);
  L.Get(n, "drift", "model.drift", &o->drift);
  L.Get(n, "nonlinearity", "model.nonlinearity", &o->nonlinearity);
  L.Get(n, "hold_unobservable", "model.hold_unobservable", &o->hold_unobservable);
  if (const YAML::Node t = n["turntable"]) ParseTurntable(t, L, &o->turntable);
  if (const YAML::Node h = n["held"]) ParseHeld(h, L, &o->held);
}

void ParseRobust(const YAML::Node& n, Loader& L, RobustOptions* o) {
  L.OnlyKeys(n, "robust", {"loss", "loss_scale", "outlier_threshold"});
  if (!n.IsMap()) return;
  L.Get(n, "loss", "robust.loss", &o->loss);
  L.Get(n, "loss_scale", "robust.loss_scale", &o->loss_scale);
  L.Get(n, "outlier_threshold", "robust.outlier_threshold", &o->outlier_threshold);
}

// `rate_hz`: the sample rate of a log without time_s (static_detect.h).
void ParseSensor(const YAML::Node& n, Loader& L, SensorOptions* o, double* rate_hz) {
  L.OnlyKeys(n, "sensor", {"output_unit", "nominal_scale", "rate_hz"});
  if (!n.IsMap()) return;
  L.Get(n, "output_unit", "sensor.output_unit", &o->output_unit);
  L.Get(n, "nominal_scale", "sensor.nominal_scale", &o->nominal_scale);
  L.Get(n, "rate_hz", "sensor.rate_hz", rate_hz);
}

void ParseGravity(const YAML::Node& n, Loader& L, GravityOptions* o) {
  L.OnlyKeys(n, "gravity", {"local", "unit"});
  if (!n.IsMap()) return;
  L.Get(n, "local", "gravity.local", &o->local);
  L.Get(n, "unit", "gravity.unit", &o->unit);
}

void ParseThermal(const YAML::Node& n, Loader& L, ThermalOptions* o) {
  L.OnlyKeys(n, "thermal",
             {"t_ref_c", "bias", "scale", "mis", "k2", "plateau_tolerance_c", "max_drift_c"});
  if (!n.IsMap()) return;
  L.Get(n, "t_ref_c", "thermal.t_ref_c", &o->t_ref_c);
  L.Get(n, "bias", "thermal.bias", &o->orders.bias);
  L.Get(n, "scale", "thermal.scale", &o->orders.scale);
  L.Get(n, "mis", "thermal.mis", &o->orders.mis);
  L.Get(n, "k2", "thermal.k2", &o->orders.k2);
  L.Get(n, "plateau_tolerance_c", "thermal.plateau_tolerance_c", &o->plateau_tolerance_c);
  L.Get(n, "max_drift_c", "thermal.max_drift_c", &o->max_drift_c);
}

void ParseIngest(const YAML::Node& n, Loader& L, IngestOptions* o) {
  L.OnlyKeys(n, "ingest", {"orientation", "format", "row_sigma"});
  if (!n.IsMap()) return;
  L.Get(n, "orientation", "ingest.orientation", &o->orientation);
  L.Get(n, "format", "ingest.format", &o->format);
  L.Get(n, "row_sigma", "ingest.row_sigma", &o->row_sigma);
}

// columns: {vx: acc_x, ...}: the header's names of the columns (csv.h).
void ParseColumns(const YAML::Node& n, Loader& L, const std::string& source, CsvColumns* o) {
  if (!n.IsMap()) {
    L.Error(n, "'columns' must be a map of column: header name (e.g. vx: acc_x)");
    return;
  }
  for (const auto& kv : n) {
    const std::string target = kv.first.Scalar();
    if (!kv.second.IsScalar()) {
      L.Error(kv.second, "'columns." + target + "' must be a header name");
      continue;
    }
    o->map.push_back({target, kv.second.Scalar()});
  }
  o->origin = source + ": columns";
  if (Status s = ValidateColumnMap(o->map, L.Where(n) + ": columns"); !s.ok()) {
    L.errors_.push_back(s.message());
  }
}

void ParseStatic(const YAML::Node& n, Loader& L, StaticDetectOptions* o) {
  L.OnlyKeys(n, "static",
             {"window_s", "min_window_samples", "noise_quantile", "threshold_factor", "jump_factor",
              "min_dwell_s", "settle_s", "max_direction_error_deg", "max_noise_ratio",
              "max_gap_factor", "min_dwell_fraction"});
  if (!n.IsMap()) return;
  L.Get(n, "window_s", "static.window_s", &o->window_s);
  L.GetCount(n, "min_window_samples", "static.min_window_samples", 2,
             limits::kMaxSamplesPerPosition, &o->min_window_samples);
  L.Get(n, "noise_quantile", "static.noise_quantile", &o->noise_quantile);
  L.Get(n, "threshold_factor", "static.threshold_factor", &o->threshold_factor);
  L.Get(n, "jump_factor", "static.jump_factor", &o->jump_factor);
  L.Get(n, "min_dwell_s", "static.min_dwell_s", &o->min_dwell_s);
  L.Get(n, "settle_s", "static.settle_s", &o->settle_s);
  L.Get(n, "max_direction_error_deg", "static.max_direction_error_deg",
        &o->max_direction_error_deg);
  L.Get(n, "max_noise_ratio", "static.max_noise_ratio", &o->max_noise_ratio);
  L.Get(n, "max_gap_factor", "static.max_gap_factor", &o->max_gap_factor);
  L.Get(n, "min_dwell_fraction", "static.min_dwell_fraction", &o->min_dwell_fraction);
}

// qa: parameter names with {min, max, drift}, and the policy keys (QaPolicy).
void ParseQa(const YAML::Node& n, Loader& L, std::map<ParamId, QaLimit>* qa, QaPolicy* policy) {
  if (!n.IsMap()) {
    L.Error(n, "'qa' must be a map of parameter names to {min, max, drift} and policy keys");
    return;
  }
  const std::pair<const char*, double*> kNumbers[] = {
      {"min_p", &policy->min_p},
      {"max_misfit", &policy->max_misfit},
      {"coverage_factor", &policy->coverage_factor},
      {"table_angle_uncertainty_arcsec", &policy->table_angle_uncertainty_arcsec},
      {"table_step_uncertainty_ppm", &policy->table_step_uncertainty_ppm},
      {"gravity_uncertainty_ppm", &policy->gravity_uncertainty_ppm},
      {"temperature_uncertainty_c", &policy->temperature_uncertainty_c}};
  for (const auto& kv : n) {
    const std::string name = kv.first.Scalar();
    bool policy_key = false;
    for (const auto& [key, field] : kNumbers) {
      if (name != key) continue;
      L.Get(n, key, std::string("qa.") + key, field);
      policy_key = true;
    }
    if (name == "max_outliers") {
      L.GetCount(n, "max_outliers", "qa.max_outliers", 0, limits::kMaxDatasetPositions,
                 &policy->max_outliers);
      policy_key = true;
    }
    if (policy_key) continue;
    auto id = ParamIdFromName(name);
    if (!id) {
      L.Error(kv.first, "'qa': unknown parameter or key '" + name +
                            "' (keys: min_p, max_misfit, max_outliers, coverage_factor, "
                            "table_angle_uncertainty_arcsec, table_step_uncertainty_ppm, "
                            "gravity_uncertainty_ppm, "
                            "temperature_uncertainty_c, or a parameter name)");
      continue;
    }
    QaLimit lim;
    L.OnlyKeys(kv.second, "qa." + name, {"min", "max", "drift"});
    if (kv.second.IsMap()) {
      L.Get(kv.second, "min", "qa." + name + ".min", &lim.min);
      L.Get(kv.second, "max", "qa." + name + ".max", &lim.max);
      L.Get(kv.second, "drift", "qa." + name + ".drift", &lim.drift);
    }
    if (Status v = lim.Validate(); !v.ok()) L.Error(kv.second, "'qa." + name + "': " + v.message());
    (*qa)[*id] = lim;
  }
}

void ParseUnit(const YAML::Node& n, Loader& L, UnitInfo* u) {
  L.OnlyKeys(n, "unit",
             {"serial", "model", "operator", "turntable_id", "local_gravity", "gravity_unit",
              "gravity_source", "ambient_temp_c"});
  if (!n.IsMap()) return;
  L.Get(n, "serial", "unit.serial", &u->serial);
  L.Get(n, "model", "unit.model", &u->model);
  L.Get(n, "operator", "unit.operator", &u->operator_name);
  L.Get(n, "turntable_id", "unit.turntable_id", &u->turntable_id);
  L.Get(n, "local_gravity", "unit.local_gravity", &u->local_gravity);
  L.Get(n, "gravity_unit", "unit.gravity_unit", &u->gravity_unit);
  L.Get(n, "gravity_source", "unit.gravity_source", &u->gravity_source);
  L.Get(n, "ambient_temp_c", "unit.ambient_temp_c", &u->ambient_temp_c);
}

// registry.path: the calibration registry's path or URL (registry.h).
void ParseRegistry(const YAML::Node& n, Loader& L, std::string* path) {
  L.OnlyKeys(n, "registry", {"path"});
  if (!n.IsMap()) return;
  L.Get(n, "path", "registry.path", path);
}

// A list of strings (or one string) into `out`.
void GetStrings(const YAML::Node& map, const std::string& key, const std::string& path, Loader& L,
                std::vector<std::string>* out) {
  const YAML::Node n = map[key];
  if (!n) return;
  out->clear();
  if (n.IsScalar()) {
    out->push_back(n.Scalar());
    return;
  }
  if (!n.IsSequence()) {
    L.Error(n, "'" + path + "' must be a list of strings");
    return;
  }
  for (const auto& item : n) {
    if (!item.IsScalar()) {
      L.Error(item, "'" + path + "' must be a list of strings");
      continue;
    }
    out->push_back(item.Scalar());
  }
}

// limits.tilt_deg: [min, max]
void GetRange(const YAML::Node& map, const std::string& key, const std::string& path, Loader& L,
              double* lo, double* hi) {
  const YAML::Node n = map[key];
  if (!n) return;
  try {
    if (!n.IsSequence() || n.size() != 2) throw YAML::Exception(n.Mark(), "");
    *lo = n[0].as<double>();
    *hi = n[1].as<double>();
  } catch (const YAML::Exception&) {
    L.Error(n, "'" + path + "' must be [min, max] in degrees");
    return;
  }
  if (!std::isfinite(*lo) || !std::isfinite(*hi) || *lo > *hi)
    L.Error(n, "'" + path + "' must be finite with min <= max");
}

// table: (options.h, docs/formats.md)
void ParseTable(const YAML::Node& n, Loader& L, TableOptions* o) {
  L.OnlyKeys(n, "table",
             {"connect", "eol", "timeout_s", "init", "move", "ack", "error", "position",
              "in_position", "stop", "limits"});
  if (!n.IsMap()) return;
  L.Get(n, "connect", "table.connect", &o->connect);
  if (n["connect"] && o->connect.empty()) L.Error(n["connect"], "'table.connect' is empty");
  L.Get(n, "eol", "table.eol", &o->eol);
  L.Get(n, "timeout_s", "table.timeout_s", &o->timeout_s);
  GetStrings(n, "init", "table.init", L, &o->init);
  GetStrings(n, "move", "table.move", L, &o->move);
  L.Get(n, "ack", "table.ack", &o->ack);
  L.Get(n, "error", "table.error", &o->error);
  L.Get(n, "stop", "table.stop", &o->stop);
  if (const YAML::Node p = n["position"]) {
    L.OnlyKeys(p, "table.position", {"query", "reply"});
    if (p.IsMap()) {
      L.Get(p, "query", "table.position.query", &o->position_query);
      L.Get(p, "reply", "table.position.reply", &o->position_reply);
    }
  }
  if (const YAML::Node p = n["in_position"]) {
    L.OnlyKeys(p, "table.in_position", {"query", "reply", "poll_s", "timeout_s"});
    if (p.IsMap()) {
      L.Get(p, "query", "table.in_position.query", &o->in_position_query);
      L.Get(p, "reply", "table.in_position.reply", &o->in_position_reply);
      L.Get(p, "poll_s", "table.in_position.poll_s", &o->in_position_poll_s);
      L.Get(p, "timeout_s", "table.in_position.timeout_s", &o->in_position_timeout_s);
    }
  }
  if (const YAML::Node p = n["limits"]) {
    L.OnlyKeys(p, "table.limits", {"tilt_deg", "rotary_deg"});
    if (p.IsMap()) {
      GetRange(p, "tilt_deg", "table.limits.tilt_deg", L, &o->tilt_min_deg, &o->tilt_max_deg);
      GetRange(p, "rotary_deg", "table.limits.rotary_deg", L, &o->rotary_min_deg,
               &o->rotary_max_deg);
    }
  }
}

// stream: (options.h)
void ParseStream(const YAML::Node& n, Loader& L, StreamOptions* o) {
  L.OnlyKeys(
      n, "stream",
      {"connect", "exec", "fields", "header", "separator", "rate_hz", "skip_invalid", "timeout_s"});
  if (!n.IsMap()) return;
  L.Get(n, "connect", "stream.connect", &o->connect);
  if (n["connect"] && o->connect.empty()) L.Error(n["connect"], "'stream.connect' is empty");
  GetStrings(n, "exec", "stream.exec", L, &o->exec);
  GetStrings(n, "fields", "stream.fields", L, &o->fields);
  L.Get(n, "header", "stream.header", &o->header);
  L.Get(n, "separator", "stream.separator", &o->separator);
  L.Get(n, "rate_hz", "stream.rate_hz", &o->rate_hz);
  L.GetCount(n, "skip_invalid", "stream.skip_invalid", 0, 1000000, &o->skip_invalid);
  L.Get(n, "timeout_s", "stream.timeout_s", &o->timeout_s);
}

// run: (options.h)
void ParseRun(const YAML::Node& n, Loader& L, RunOptions* o) {
  L.OnlyKeys(n, "run",
             {"settle_s", "settle_timeout_s", "still_window_s", "still_factor", "dwell_s",
              "direction_tolerance_deg"});
  if (!n.IsMap()) return;
  L.Get(n, "settle_s", "run.settle_s", &o->settle_s);
  L.Get(n, "settle_timeout_s", "run.settle_timeout_s", &o->settle_timeout_s);
  L.Get(n, "still_window_s", "run.still_window_s", &o->still_window_s);
  L.Get(n, "still_factor", "run.still_factor", &o->still_factor);
  if (n["dwell_s"] && n["dwell_s"].IsScalar() && n["dwell_s"].Scalar() == "advised") {
    L.Error(n["dwell_s"],
            "'run.dwell_s: advised' is not computed by abical run yet: give the seconds "
            "'abical design CONFIG --noise NOISE.yaml --target ...' advises");
  } else {
    L.Get(n, "dwell_s", "run.dwell_s", &o->dwell_s);
  }
  L.Get(n, "direction_tolerance_deg", "run.direction_tolerance_deg", &o->direction_tolerance_deg);
}

}  // namespace

Expected<Config> ParseConfigYaml(const std::string& text, const std::string& source) {
  auto doc = yaml::Load(text, source);
  if (!doc.ok()) return doc.status();
  const YAML::Node& root = *doc;
  Config c;
  c.source = source;
  if (root.IsNull()) return c;  // an empty config: all defaults
  Loader L(source);
  if (!root.IsMap()) return InvalidInput(source + ": a config file is a YAML map");
  L.OnlyKeys(root, "",
             {"abical_config", "plan", "noise", "model", "robust", "sensor", "gravity", "thermal",
              "ingest", "static", "qa", "unit", "registry", "columns", "table", "stream", "run"});
  if (const YAML::Node n = root["plan"]) ParsePlan(n, L, &c.plan);
  if (const YAML::Node n = root["noise"]) ParseNoise(n, L, &c.noise);
  if (const YAML::Node n = root["model"]) ParseModel(n, L, &c.model);
  if (const YAML::Node n = root["robust"]) ParseRobust(n, L, &c.robust);
  if (const YAML::Node n = root["sensor"])
    ParseSensor(n, L, &c.sensor, &c.ingest.static_detect.rate_hz);
  if (const YAML::Node n = root["gravity"]) ParseGravity(n, L, &c.gravity);
  if (const YAML::Node n = root["thermal"]) ParseThermal(n, L, &c.thermal);
  if (const YAML::Node n = root["ingest"]) ParseIngest(n, L, &c.ingest);
  c.ingest.scheme = c.plan.scheme;
  c.ingest.tilt_deg = c.plan.tilt_deg;
  if (const YAML::Node n = root["static"]) ParseStatic(n, L, &c.ingest.static_detect);
  if (const YAML::Node n = root["columns"]) ParseColumns(n, L, source, &c.ingest.columns);
  // A unit the config states is the one a header's "vx [unit]" must say.
  if (root["sensor"] && root["sensor"].IsMap() && root["sensor"]["output_unit"])
    c.ingest.columns.output_unit = c.sensor.output_unit;
  if (const YAML::Node n = root["qa"]) ParseQa(n, L, &c.qa, &c.qa_policy);
  if (const YAML::Node n = root["unit"]) ParseUnit(n, L, &c.unit);
  if (const YAML::Node n = root["registry"]) ParseRegistry(n, L, &c.registry_path);
  if (const YAML::Node n = root["table"]) ParseTable(n, L, &c.table);
  if (const YAML::Node n = root["stream"]) ParseStream(n, L, &c.stream);
  if (const YAML::Node n = root["run"]) ParseRun(n, L, &c.run);
  if (!L.errors_.empty()) return InvalidInput(JoinLines(L.errors_));
  if (Status s = LoadNoiseModelOption(source, &c.noise); !s.ok()) return s;
  Status v = c.Validate();
  if (!v.ok()) return v;
  return c;
}

Expected<Config> LoadConfigFile(const std::string& path) {
  auto text = ReadWholeFile(path);
  if (!text.ok()) return text.status();
  return ParseConfigYaml(*text, path);
}

}  // namespace abical
