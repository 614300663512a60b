// A run's configuration as read from a config YAML: the options of each part
// (options.h, ingest.h) aggregated, one Validate() over all of them, and the
// loader, which reports every unknown or bad key at once.
#ifndef ABICAL_CONFIG_H_
#define ABICAL_CONFIG_H_

#include <map>
#include <string>
#include <vector>

#include "abical/ingest.h"
#include "abical/lab.h"
#include "abical/options.h"
#include "abical/status.h"

namespace abical {

struct Config {
  std::string source;  // file it came from ("" for defaults)
  PlanOptions plan;
  NoiseOptions noise;
  ModelOptions model;
  RobustOptions robust;
  SensorOptions sensor;
  GravityOptions gravity;
  ThermalOptions thermal;
  IngestOptions ingest;           // ingest.*, static.*; its scheme and tilt_deg are plan's
  std::map<ParamId, QaLimit> qa;  // per parameter id
  QaPolicy qa_policy;             // qa.min_p, qa.max_outliers, ... (the keys that are no parameter)
  UnitInfo unit;                  // unit: serial, model, operator, ...
  std::string registry_path;      // registry.path: the calibration registry (registry.h); ""
                                  // for the default
  TableOptions table;             // table: the turntable's line protocol (abical run; lab.h)
  StreamOptions stream;           // stream: the triad's lines (abical run)
  RunOptions run;                 // run: settle, dwell, direction check (abical run)

  // Every part's rules (ingest.Validate() among them) and the rules across
  // parts; one line per problem, each prefixed with `source`.
  Status Validate() const;
};

Expected<Config> LoadConfigFile(const std::string& path);
Expected<Config> ParseConfigYaml(const std::string& text, const std::string& source);

// "tilt_zero,tilt_axis_level" -> ids; errors name the bad entry.
Expected<std::vector<ParamId>> ParseTurntableList(const std::string& list);

}  // namespace abical

#endif  // ABICAL_CONFIG_H_
