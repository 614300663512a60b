// Every abical file (result, design, Monte Carlo, split check) as JSON with
// the same content as its YAML. The YAML writer is the one definition of a
// file's keys; the JSON is derived from it, so that a key added to a YAML
// writer is in the JSON too, with the same value.
#ifndef ABICAL_JSON_H_
#define ABICAL_JSON_H_

#include <string>

#include "abical/status.h"

namespace abical {

// The YAML document `yaml_text` (as abical's writers produce it) as JSON,
// indented by 2. Maps stay objects in the order of the file, sequences
// arrays; a plain scalar that reads as a number is a number (the same double:
// JSON holds it to the last digit), true/false are booleans, ~ and null are
// null, .inf/.nan are null (JSON has neither), anything else (and every
// quoted scalar) a string. "SOURCE:LINE:COLUMN: not valid YAML: ..." on a
// document that does not parse.
Expected<std::string> YamlToJson(const std::string& yaml_text, const std::string& source);

}  // namespace abical

#endif  // ABICAL_JSON_H_
