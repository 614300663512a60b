#include "abical/config.h"

#include <cmath>
#include <set>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "abical/io_util.h"
#include "abical/limits.h"
#include "yaml_util.h"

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
                          (section.empty() ? k : section + "." + k) +
                          "' (known: " + list + ")");
      }
    }
  }

  template <typename T>
  void Get(const YAML::Node& map, const std::string& key, const std::string& path,
           T* out) {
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
      Error(n, "'" + path + "': " + n.Scalar() + " is out of range (" + std::to_string(min) +
                   ".." + std::to_string(max) + ")");
      return;
    }
    *out = static_cast<int>(v);
  }

  std::vector<std::string> errors_;

 private:
  const std::string& source_;
};

}  // namespace

Expected<std::vector<int>> ParseTurntableList(const std::string& list) {
  std::vector<int> ids;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item.empty() || item == "none") continue;
    auto id = ParamIdFromName(item);
    if (!id || BlockOf(*id) != Block::kTable) {
      return InvalidInput("unknown turntable error '" + item +
                          "' (expected tilt_zero, tilt_axis_level, rotary_nonorth)");
    }
    bool dup = false;
    for (int x : ids) dup |= x == *id;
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
  return Problems(e);
}

Status ModelOptions::Validate() const {
  if (type != "full" && type != "linear")
    return InvalidInput("model.type must be 'full' or 'linear', not '" + type + "'");
  return Status::Ok();
}

Status RobustOptions::Validate() const {
  std::vector<std::string> e;
  if (loss != "none" && loss != "huber" && loss != "cauchy")
    e.push_back("robust.loss must be none, huber or cauchy, not '" + loss + "'");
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
  if (unit != "g" && unit != "m/s2")
    e.push_back("gravity.unit must be 'g' or 'm/s2', not '" + unit + "'");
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

Status Config::Validate() const {
  std::vector<std::string> e;
  const std::string where = source.empty() ? "config" : source;
  // The parts' own rules, in file order; then the rules across parts.
  for (const Status& s : {plan.Validate(), noise.Validate(), model.Validate(), robust.Validate(),
                          sensor.Validate(), gravity.Validate(), thermal.Validate(),
                          ingest.Validate()}) {
    if (s.ok()) continue;
    std::stringstream lines(s.message());
    for (std::string line; std::getline(lines, line);) e.push_back(where + ": " + line);
  }
  if (thermal.orders.Any() && model.type == "linear")
    e.push_back(where + ": thermal terms need the full model; use model.type: full");
  if (thermal.orders.k2 > 0 && !model.nonlinearity)
    e.push_back(where + ": thermal.k2 > 0 needs model.nonlinearity: true (k2 estimated)");
  if (model.type == "linear" && (!model.turntable.empty() || model.nonlinearity))
    e.push_back(where + ": the linear model has no turntable errors or k2; use model.type: full");
  if (ingest.orientation == "unknown" &&
      (model.nonlinearity || !model.turntable.empty() || thermal.orders.Any()))
    e.push_back(where + ": ingest.orientation unknown (model gravity_norm) estimates no k2, "
                        "no turntable errors and no thermal model");
  return Problems(e);
}

Expected<Config> ParseConfigYaml(const std::string& text, const std::string& source) {
  auto doc = yaml::Load(text, source);
  if (!doc.ok()) return doc.status();
  const YAML::Node& root = *doc;
  Config c;
  c.source = source;
  if (root.IsNull()) return c;  // an empty config: all defaults
  Loader L(source);
  if (!root.IsMap()) return InvalidInput(source + ": a config file is a YAML map");
  L.OnlyKeys(root, "", {"abical_config", "plan", "noise", "model", "robust", "sensor", "gravity",
                        "thermal", "ingest", "static", "qa"});
  if (const YAML::Node n = root["plan"]) {
    L.OnlyKeys(n, "plan", {"scheme", "tilt_deg", "samples_per_position"});
    if (n.IsMap()) {
      L.Get(n, "scheme", "plan.scheme", &c.plan.scheme);
      L.Get(n, "tilt_deg", "plan.tilt_deg", &c.plan.tilt_deg);
      L.GetCount(n, "samples_per_position", "plan.samples_per_position", 1,
                 limits::kMaxSamplesPerPosition, &c.plan.samples_per_position);
    }
  }
  if (const YAML::Node n = root["noise"]) {
    L.OnlyKeys(n, "noise", {"sigma", "sigma_floor", "angle_sigma_arcsec"});
    if (n.IsMap()) {
      L.Get(n, "sigma", "noise.sigma", &c.noise.sigma);
      L.Get(n, "sigma_floor", "noise.sigma_floor", &c.noise.sigma_floor);
      L.Get(n, "angle_sigma_arcsec", "noise.angle_sigma_arcsec", &c.noise.angle_sigma_arcsec);
    }
  }
  if (const YAML::Node n = root["model"]) {
    L.OnlyKeys(n, "model", {"type", "turntable", "nonlinearity", "hold_unobservable", "held"});
    if (n.IsMap()) {
      L.Get(n, "type", "model.type", &c.model.type);
      L.Get(n, "nonlinearity", "model.nonlinearity", &c.model.nonlinearity);
      L.Get(n, "hold_unobservable", "model.hold_unobservable", &c.model.hold_unobservable);
      if (const YAML::Node t = n["turntable"]) {
        if (!t.IsSequence()) {
          L.Error(t, "'model.turntable' must be a list such as [tilt_axis_level]");
        } else {
          for (const auto& item : t) {
            auto id = ParamIdFromName(item.IsScalar() ? item.Scalar() : "");
            if (!id || BlockOf(*id) != Block::kTable) {
              L.Error(item, "'model.turntable': unknown turntable error '" +
                                (item.IsScalar() ? item.Scalar() : "?") +
                                "' (expected tilt_zero, tilt_axis_level, rotary_nonorth)");
            } else {
              c.model.turntable.push_back(*id);
            }
          }
        }
      }
      if (const YAML::Node h = n["held"]) {
        if (!h.IsMap()) {
          L.Error(h, "'model.held' must be a map of parameter names to values");
        } else {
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
            c.model.held[*id] = v;
          }
        }
      }
    }
  }
  if (const YAML::Node n = root["robust"]) {
    L.OnlyKeys(n, "robust", {"loss", "loss_scale", "outlier_threshold"});
    if (n.IsMap()) {
      L.Get(n, "loss", "robust.loss", &c.robust.loss);
      L.Get(n, "loss_scale", "robust.loss_scale", &c.robust.loss_scale);
      L.Get(n, "outlier_threshold", "robust.outlier_threshold", &c.robust.outlier_threshold);
    }
  }
  if (const YAML::Node n = root["sensor"]) {
    L.OnlyKeys(n, "sensor", {"output_unit", "nominal_scale", "rate_hz"});
    if (n.IsMap()) {
      L.Get(n, "output_unit", "sensor.output_unit", &c.sensor.output_unit);
      L.Get(n, "nominal_scale", "sensor.nominal_scale", &c.sensor.nominal_scale);
      // The sample rate of a log without time_s (static_detect.h).
      L.Get(n, "rate_hz", "sensor.rate_hz", &c.ingest.static_detect.rate_hz);
    }
  }
  if (const YAML::Node n = root["gravity"]) {
    L.OnlyKeys(n, "gravity", {"local", "unit"});
    if (n.IsMap()) {
      L.Get(n, "local", "gravity.local", &c.gravity.local);
      L.Get(n, "unit", "gravity.unit", &c.gravity.unit);
    }
  }
  if (const YAML::Node n = root["thermal"]) {
    L.OnlyKeys(n, "thermal",
               {"t_ref_c", "bias", "scale", "mis", "k2", "plateau_tolerance_c", "max_drift_c"});
    if (n.IsMap()) {
      L.Get(n, "t_ref_c", "thermal.t_ref_c", &c.thermal.t_ref_c);
      L.Get(n, "bias", "thermal.bias", &c.thermal.orders.bias);
      L.Get(n, "scale", "thermal.scale", &c.thermal.orders.scale);
      L.Get(n, "mis", "thermal.mis", &c.thermal.orders.mis);
      L.Get(n, "k2", "thermal.k2", &c.thermal.orders.k2);
      L.Get(n, "plateau_tolerance_c", "thermal.plateau_tolerance_c",
            &c.thermal.plateau_tolerance_c);
      L.Get(n, "max_drift_c", "thermal.max_drift_c", &c.thermal.max_drift_c);
    }
  }
  if (const YAML::Node n = root["ingest"]) {
    L.OnlyKeys(n, "ingest", {"orientation", "format"});
    if (n.IsMap()) {
      L.Get(n, "orientation", "ingest.orientation", &c.ingest.orientation);
      L.Get(n, "format", "ingest.format", &c.ingest.format);
    }
  }
  c.ingest.scheme = c.plan.scheme;
  c.ingest.tilt_deg = c.plan.tilt_deg;
  if (const YAML::Node n = root["static"]) {
    StaticDetectOptions& o = c.ingest.static_detect;
    L.OnlyKeys(n, "static",
               {"window_s", "min_window_samples", "noise_quantile", "threshold_factor",
                "jump_factor", "min_dwell_s", "settle_s", "max_direction_error_deg",
                "max_noise_ratio", "max_gap_factor", "min_dwell_fraction"});
    if (n.IsMap()) {
      L.Get(n, "window_s", "static.window_s", &o.window_s);
      L.GetCount(n, "min_window_samples", "static.min_window_samples", 2,
                 limits::kMaxSamplesPerPosition, &o.min_window_samples);
      L.Get(n, "noise_quantile", "static.noise_quantile", &o.noise_quantile);
      L.Get(n, "threshold_factor", "static.threshold_factor", &o.threshold_factor);
      L.Get(n, "jump_factor", "static.jump_factor", &o.jump_factor);
      L.Get(n, "min_dwell_s", "static.min_dwell_s", &o.min_dwell_s);
      L.Get(n, "settle_s", "static.settle_s", &o.settle_s);
      L.Get(n, "max_direction_error_deg", "static.max_direction_error_deg",
            &o.max_direction_error_deg);
      L.Get(n, "max_noise_ratio", "static.max_noise_ratio", &o.max_noise_ratio);
      L.Get(n, "max_gap_factor", "static.max_gap_factor", &o.max_gap_factor);
      L.Get(n, "min_dwell_fraction", "static.min_dwell_fraction", &o.min_dwell_fraction);
    }
  }
  if (const YAML::Node n = root["qa"]) {
    if (!n.IsMap()) {
      L.Error(n, "'qa' must be a map of parameter names to {min, max, drift}");
    } else {
      for (const auto& kv : n) {
        const std::string name = kv.first.Scalar();
        auto id = ParamIdFromName(name);
        if (!id) {
          L.Error(kv.first, "'qa': unknown parameter '" + name + "'");
          continue;
        }
        QaLimit lim;
        L.OnlyKeys(kv.second, "qa." + name, {"min", "max", "drift"});
        if (kv.second.IsMap()) {
          L.Get(kv.second, "min", "qa." + name + ".min", &lim.min);
          L.Get(kv.second, "max", "qa." + name + ".max", &lim.max);
          L.Get(kv.second, "drift", "qa." + name + ".drift", &lim.drift);
        }
        c.qa[*id] = lim;
      }
    }
  }
  if (!L.errors_.empty()) return InvalidInput(JoinLines(L.errors_));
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
