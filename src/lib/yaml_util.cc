#include "yaml_util.h"

#include <cmath>

namespace abical::yaml {

Expected<YAML::Node> Load(const std::string& text, const std::string& source) {
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    return InvalidInput(source + ":" + std::to_string(e.mark.line + 1) + ":" +
                        std::to_string(e.mark.column + 1) + ": not valid YAML: " + e.msg);
  }
}

std::string Where(const std::string& source, const YAML::Node& n) {
  return source + ":" + std::to_string(n.Mark().line + 1);
}

void ForEachNumber(const YAML::Node& map, const std::string& source, const std::string& skip,
                   const std::function<void(const std::string&, double, const std::string&)>& fn,
                   std::vector<std::string>* errors) {
  for (const auto& kv : map) {
    const std::string key = kv.first.Scalar();
    if (key == skip) continue;
    const std::string where = Where(source, kv.first);
    double v = 0.0;
    try {
      v = kv.second.as<double>();
    } catch (const YAML::Exception&) {
      errors->push_back(where + ": '" + key + "' must be a number");
      continue;
    }
    if (!std::isfinite(v)) {
      errors->push_back(where + ": '" + key + "' must be finite");
      continue;
    }
    fn(key, v, where);
  }
}

Status ReadMatrix(const YAML::Node& n, int rows, int cols, const std::string& what,
                  Eigen::MatrixXd* m) {
  if (!n || !n.IsSequence() || static_cast<int>(n.size()) != rows) {
    return InvalidInput(what + ": expected a list of " + std::to_string(rows) + " rows");
  }
  m->resize(rows, cols);
  for (int i = 0; i < rows; ++i) {
    if (!n[i].IsSequence() || static_cast<int>(n[i].size()) != cols) {
      return InvalidInput(what + ": row " + std::to_string(i + 1) + " must have " +
                          std::to_string(cols) + " numbers");
    }
    for (int j = 0; j < cols; ++j) (*m)(i, j) = n[i][j].as<double>();
  }
  return Status::Ok();
}

}  // namespace abical::yaml
