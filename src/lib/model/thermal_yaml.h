// Private to the library: the reader of a result file's `thermal:` section,
// given the document ParseResultYaml has already parsed (one parse per file).
#ifndef ABICAL_MODEL_THERMAL_YAML_H_
#define ABICAL_MODEL_THERMAL_YAML_H_

#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "abical/model.h"
#include "abical/status.h"

namespace abical {

// Leaves `out` empty when `root` has no thermal section.
Status ParseThermalNode(const YAML::Node& root, const std::string& source,
                        const std::vector<ParamId>& estimated, ThermalCalibration* out);

}  // namespace abical

#endif  // ABICAL_MODEL_THERMAL_YAML_H_
