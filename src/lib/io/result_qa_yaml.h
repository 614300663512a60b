// Private to the library: the result file's `provenance:` and
// `uncertainty_budget:` sections (docs/formats.md), written by ResultToYaml
// and read by ParseResultYaml (result.cc). Both are optional: a result
// without them (made in code, or by an older abical) still loads.
#ifndef ABICAL_IO_RESULT_QA_YAML_H_
#define ABICAL_IO_RESULT_QA_YAML_H_

#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "abical/result.h"
#include "abical/status.h"

namespace abical {

std::string ProvenanceToYaml(const Provenance& p);     // "" when !p.present
std::string BudgetToYaml(const UncertaintyBudget& b);  // "" when it has no entries
// Each leaves `out` as it is when `root` has no such section; refuses
// (kInvalidInput) a digest that is not 64 hex digits, a negative size, a budget
// entry that is negative, not finite, of a parameter not estimated, or whose
// combined and expanded values do not follow from its parts.
Status ReadProvenance(const YAML::Node& root, const std::string& source, Provenance* out);
Status ReadBudget(const YAML::Node& root, const std::string& source,
                  const std::vector<ParamId>& estimated, UncertaintyBudget* out);

}  // namespace abical

#endif  // ABICAL_IO_RESULT_QA_YAML_H_
