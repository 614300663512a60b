/// \file
/// A run's configuration as read from a config YAML: the options of each part
/// (options.h, ingest.h) aggregated, one Validate() over all of them, and the
/// loader, which reports every unknown or bad key at once.
#ifndef ABICAL_CONFIG_H_
#define ABICAL_CONFIG_H_

#include <map>
#include <string>
#include <vector>

#include "abical/ingest.h"
#include "abical/options.h"
#include "abical/status.h"

namespace abical {

/// Everything a config YAML sets, one member per section, each with its
/// defaults (a default-constructed Config is the empty config's).
struct Config {
  std::string source;      ///< file it came from ("" for defaults)
  PlanOptions plan;        ///< plan.*: scheme, tilt and samples of simulate, design, montecarlo
  NoiseOptions noise;      ///< noise.*: the noise model of every fit
  ModelOptions model;      ///< model.*: estimator and estimated parameters
  RobustOptions robust;    ///< robust.*: loss and outlier threshold
  SensorOptions sensor;    ///< sensor.*: output unit and nominal scale
  GravityOptions gravity;  ///< gravity.*: local gravity of the gravity-norm fit
  ThermalOptions thermal;  ///< thermal.*: temperature model of the thermal fit
  IngestOptions ingest;    ///< ingest.*, static.*, columns.*; its scheme and tilt_deg are plan's
  std::map<ParamId, QaLimit> qa;  ///< qa.NAME.min/max/drift, per parameter id (file units)
  QaPolicy qa_policy;         ///< qa.min_p, qa.max_outliers, ... (the keys that are no parameter)
  UnitInfo unit;              ///< unit: serial, model, operator, ...
  std::string registry_path;  ///< registry.path: the calibration registry (registry.h); ""
                              ///< for the default
  TableOptions table;         ///< table: the turntable's line protocol (abical run)
  StreamOptions stream;       ///< stream: the triad's lines (abical run)
  RunOptions run;             ///< run: settle, dwell, direction check (abical run)

  /// Every part's rules (ingest.Validate() among them) and the rules across
  /// parts; one line per problem, each prefixed with `source`.
  Status Validate() const;
};

/// Reads and parses the config YAML at `path` (ParseConfigYaml with `path` as
/// the source); kIoError when it cannot be read.
Expected<Config> LoadConfigFile(const std::string& path);
/// Parses config YAML `text` (empty: every default): every unknown key and bad
/// value at once, one line each prefixed with `source`, then the noise model
/// file it names (relative to `source`'s folder) and Config::Validate().
Expected<Config> ParseConfigYaml(const std::string& text, const std::string& source);

/// "tilt_zero,tilt_axis_level" -> ids; errors name the bad entry.
Expected<std::vector<ParamId>> ParseTurntableList(const std::string& list);

}  // namespace abical

#endif  // ABICAL_CONFIG_H_
