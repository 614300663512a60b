#include "abical/model.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <utility>

#include <yaml-cpp/yaml.h>

#include "util/io_util.h"
#include "util/yaml_util.h"

namespace abical {

Scheme EightPositionScheme(double tilt1_deg) {
  Scheme s;
  s.name = "eight";
  for (double base : {tilt1_deg, tilt1_deg + 180.0}) {
    for (double psi : {0.0, 90.0, 180.0, 270.0}) {
      s.positions.push_back({base, psi});
    }
  }
  return s;
}

Scheme TwelvePositionScheme() {
  Scheme s;
  s.name = "twelve";
  s.positions = {{0, 0},  {90, 0}, {180, 0}, {270, 0},  //
                 {0, 0},  {0, 90}, {0, 180}, {0, 270},  //
                 {0, 90}, {90, 0}, {0, 270}, {270, 0}};
  return s;
}

Expected<Scheme> ParseSchemeYaml(const std::string& text, const std::string& source) {
  auto doc = yaml::Load(text, source);
  if (!doc.ok()) return doc.status();
  const YAML::Node& root = *doc;
  if (!root.IsMap()) {
    return InvalidInput(source + ": a scheme file is a map with a 'positions' list");
  }
  std::vector<std::string> errors;
  for (const auto& kv : root) {
    const std::string key = kv.first.Scalar();
    if (key != "abical_scheme" && key != "name" && key != "positions" && key != "design") {
      errors.push_back(source + ":" + std::to_string(kv.first.Mark().line + 1) + ": unknown key '" +
                       key + "' (expected abical_scheme, name, positions)");
    }
  }
  Scheme s;
  s.name = source;
  if (root["name"] && root["name"].IsScalar()) s.name = root["name"].Scalar();
  const YAML::Node list = root["positions"];
  if (!list || !list.IsSequence()) {
    errors.push_back(source + ": missing 'positions' list of [tilt_deg, rotary_deg]");
  } else {
    int k = 0;
    for (const auto& item : list) {
      ++k;
      const std::string where =
          source + ":" + std::to_string(item.Mark().line + 1) + ": position " + std::to_string(k);
      Position p;
      bool good = false;
      try {
        if (item.IsSequence() && item.size() == 2) {
          p.tilt_deg = item[0].as<double>();
          p.rotary_deg = item[1].as<double>();
          good = true;
        } else if (item.IsMap() && item["tilt_deg"] && item["rotary_deg"] && item.size() == 2) {
          p.tilt_deg = item["tilt_deg"].as<double>();
          p.rotary_deg = item["rotary_deg"].as<double>();
          good = true;
        }
      } catch (const YAML::Exception&) {
        good = false;
      }
      if (!good) {
        errors.push_back(where + ": expected [tilt_deg, rotary_deg] as two numbers");
      } else if (!std::isfinite(p.tilt_deg) || !std::isfinite(p.rotary_deg)) {
        errors.push_back(where + ": angles must be finite");
      } else {
        s.positions.push_back(p);
      }
    }
    if (errors.empty() && s.positions.empty()) {
      errors.push_back(source + ": 'positions' is empty");
    }
  }
  if (!errors.empty()) return InvalidInput(JoinLines(errors));
  return s;
}

int DistinctPositions(const Scheme& scheme) {
  // Sorted, then counted run by run: O(n log n) (a scheme may hold 1e5 or
  // more positions). Compared exactly, as ==: -0 and 0 are one angle, and a
  // NaN (which no reader lets through) is never equal to anything.
  std::vector<std::pair<double, double>> v;
  v.reserve(scheme.positions.size());
  int n = 0;
  for (const Position& p : scheme.positions) {
    if (std::isnan(p.tilt_deg) || std::isnan(p.rotary_deg)) {
      ++n;
    } else {
      v.emplace_back(p.tilt_deg, p.rotary_deg);
    }
  }
  std::sort(v.begin(), v.end());
  for (size_t i = 0; i < v.size(); ++i) n += i == 0 || v[i] != v[i - 1];
  return n;
}

Status CheckCalibrationScheme(const Scheme& scheme, const std::string& where) {
  const int n = DistinctPositions(scheme);
  if (n < kMinCalibrationPositions) {
    return InvalidInput(
        where + ": " + std::to_string(n) + " distinct positions; a calibration needs at least " +
        std::to_string(kMinCalibrationPositions) + " (12 parameters, 3 readings per position)");
  }
  return Status::Ok();
}

Expected<Scheme> LoadSchemeFile(const std::string& path) {
  auto text = ReadWholeFile(path);
  if (!text.ok()) return text.status();
  return ParseSchemeYaml(*text, path);
}

Expected<Scheme> ResolveScheme(const std::string& spec, double tilt1_deg) {
  if (spec == "eight") return EightPositionScheme(tilt1_deg);
  if (spec == "twelve") return TwelvePositionScheme();
  return LoadSchemeFile(spec);
}

std::string SchemeToYaml(const Scheme& scheme, const std::string& extra) {
  std::ostringstream o;
  o.precision(17);
  o << "abical_scheme: 1\n";
  o << "name: " << QuoteYamlString(scheme.name) << "\n";
  o << "positions:   # [tilt_deg, rotary_deg]\n";
  for (const Position& p : scheme.positions) {
    o << "  - [" << p.tilt_deg << ", " << p.rotary_deg << "]\n";
  }
  o << extra;
  return o.str();
}

}  // namespace abical
