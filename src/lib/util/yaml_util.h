// Private to the library: the yaml-cpp plumbing every reader shares, so that
// each file format says only what is particular to it. Not installed; yaml-cpp
// stays out of the public headers.
#ifndef ABICAL_UTIL_YAML_UTIL_H_
#define ABICAL_UTIL_YAML_UTIL_H_

#include <functional>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>
#include <Eigen/Core>

#include "abical/status.h"

namespace abical::yaml {

// The document in `text`, or "SOURCE:LINE:COLUMN: not valid YAML: ...".
Expected<YAML::Node> Load(const std::string& text, const std::string& source);

// "SOURCE:LINE" of a node (1-based).
std::string Where(const std::string& source, const YAML::Node& n);

// For a flat map of names to numbers: calls fn(key, value, where) for each
// finite value, and adds "'key' must be a number" / "must be finite" to
// `errors` for the others. `skip` names a key to pass over (a format tag).
void ForEachNumber(
    const YAML::Node& map, const std::string& source, const std::string& skip,
    const std::function<void(const std::string& key, double value, const std::string& where)>& fn,
    std::vector<std::string>* errors);

// A rows x cols matrix given as a list of rows; `what` prefixes the errors.
Status ReadMatrix(const YAML::Node& n, int rows, int cols, const std::string& what,
                  Eigen::MatrixXd* m);

}  // namespace abical::yaml

#endif  // ABICAL_UTIL_YAML_UTIL_H_
