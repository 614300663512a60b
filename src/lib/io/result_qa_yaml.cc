#include "io/result_qa_yaml.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <sstream>

#include "util/io_util.h"

namespace abical {
namespace {

std::string Q(const std::string& s) { return QuoteYamlString(s); }
std::string F(double v) { return FormatDouble(v); }

bool IsSha256(const std::string& s) {
  if (s.size() != 64) return false;
  for (char c : s)
    if (!std::isxdigit(static_cast<unsigned char>(c))) return false;
  return true;
}

std::string UnitToYaml(const UnitInfo& u) {
  std::string o;
  auto text = [&](const char* key, const std::string& v) {
    if (!v.empty()) o += std::string(o.empty() ? "" : ", ") + key + ": " + Q(v);
  };
  auto number = [&](const char* key, double v) {
    if (!std::isnan(v)) o += std::string(o.empty() ? "" : ", ") + key + ": " + F(v);
  };
  text("serial", u.serial);
  text("model", u.model);
  text("operator", u.operator_name);
  text("turntable_id", u.turntable_id);
  number("local_gravity", u.local_gravity);
  text("gravity_unit", u.gravity_unit);
  text("gravity_source", u.gravity_source);
  number("ambient_temp_c", u.ambient_temp_c);
  return "{" + o + "}";
}

std::string Line(const YAML::Node& n, const std::string& source) {
  return source + ":" + std::to_string(n.Mark().line + 1);
}

}  // namespace

std::string ProvenanceToYaml(const Provenance& p) {
  if (!p.present) return "";
  std::ostringstream o;
  o << "provenance:   # which abical, when, from what (docs/formats.md)\n";
  o << "  abical_version: " << Q(p.abical_version) << "\n";
  o << "  git_hash: " << Q(p.git_hash) << "\n";
  o << "  run_utc: " << Q(p.run_utc) << "\n";
  o << "  command_line: " << Q(p.command_line) << "\n";
  o << "  config_sha256: " << Q(p.config_sha256) << "\n";
  o << "  inputs:";
  if (p.inputs.empty()) o << " []";
  o << "\n";
  for (const InputFile& f : p.inputs) {
    o << "    - {role: " << Q(f.role) << ", path: " << Q(f.path) << ", size: " << f.size
      << ", sha256: " << Q(f.sha256) << "}\n";
  }
  o << "  unit: " << UnitToYaml(p.unit) << "\n";
  return o.str();
}

std::string BudgetToYaml(const UncertaintyBudget& b) {
  if (b.entries.empty()) return "";
  std::ostringstream o;
  o << "uncertainty_budget:   # standard uncertainties, file units; U = k u_c (GUM)\n";
  o << "  coverage_factor: " << F(b.coverage_factor) << "\n";
  o << "  declared: {table_angle_uncertainty_arcsec: " << F(b.table_angle_uncertainty_arcsec)
    << ", table_step_uncertainty_ppm: " << F(b.table_step_uncertainty_ppm)
    << ", gravity_uncertainty_ppm: " << F(b.gravity_uncertainty_ppm)
    << ", temperature_uncertainty_c: " << F(b.temperature_uncertainty_c) << "}\n";
  o << "  table_errors: [";
  for (size_t i = 0; i < b.table_errors.size(); ++i)
    o << (i ? ", " : "") << ParamName(b.table_errors[i]);
  o << "]\n  parameters:\n";
  for (const BudgetEntry& e : b.entries) {
    o << "    " << ParamName(e.id) << ": {type_a: " << F(e.type_a) << ", table: " << F(e.table)
      << ", gravity: " << F(e.gravity) << ", temperature: " << F(e.temperature)
      << ", combined: " << F(e.combined) << ", expanded: " << F(e.expanded) << "}\n";
  }
  return o.str();
}

Status ReadProvenance(const YAML::Node& root, const std::string& source, Provenance* out) {
  const YAML::Node p = root["provenance"];
  if (!p) return Status::Ok();
  if (!p.IsMap()) return InvalidInput(Line(p, source) + ": 'provenance' must be a map");
  Provenance r;
  r.present = true;
  const std::pair<const char*, std::string*> kText[] = {{"abical_version", &r.abical_version},
                                                        {"git_hash", &r.git_hash},
                                                        {"run_utc", &r.run_utc},
                                                        {"command_line", &r.command_line},
                                                        {"config_sha256", &r.config_sha256}};
  for (const auto& [key, field] : kText)
    if (p[key] && !p[key].IsNull()) *field = p[key].as<std::string>();
  if (!r.config_sha256.empty() && !IsSha256(r.config_sha256)) {
    return InvalidInput(Line(p, source) + ": provenance.config_sha256 is not 64 hex digits");
  }
  if (const YAML::Node in = p["inputs"]; in && in.IsSequence()) {
    for (const YAML::Node& f : in) {
      InputFile x;
      if (f["role"]) x.role = f["role"].as<std::string>();
      if (f["path"]) x.path = f["path"].as<std::string>();
      if (f["size"]) x.size = f["size"].as<long long>();
      if (f["sha256"]) x.sha256 = f["sha256"].as<std::string>();
      if (x.size < 0 || !IsSha256(x.sha256)) {
        return InvalidInput(Line(f, source) +
                            ": provenance.inputs: each needs a size >= 0 and a sha256 of 64 hex "
                            "digits");
      }
      r.inputs.push_back(x);
    }
  }
  if (const YAML::Node u = p["unit"]; u && u.IsMap()) {
    auto text = [&](const char* key, std::string* v) {
      if (u[key]) *v = u[key].as<std::string>();
    };
    auto number = [&](const char* key, double* v) {
      if (u[key]) *v = u[key].as<double>();
    };
    text("serial", &r.unit.serial);
    text("model", &r.unit.model);
    text("operator", &r.unit.operator_name);
    text("turntable_id", &r.unit.turntable_id);
    number("local_gravity", &r.unit.local_gravity);
    text("gravity_unit", &r.unit.gravity_unit);
    text("gravity_source", &r.unit.gravity_source);
    number("ambient_temp_c", &r.unit.ambient_temp_c);
  }
  *out = r;
  return Status::Ok();
}

Status ReadBudget(const YAML::Node& root, const std::string& source,
                  const std::vector<ParamId>& estimated, UncertaintyBudget* out) {
  const YAML::Node b = root["uncertainty_budget"];
  if (!b) return Status::Ok();
  if (!b.IsMap() || !b["parameters"] || !b["parameters"].IsMap()) {
    return InvalidInput(Line(b, source) + ": 'uncertainty_budget' needs a 'parameters' map");
  }
  UncertaintyBudget r;
  if (b["coverage_factor"]) r.coverage_factor = b["coverage_factor"].as<double>();
  if (!(r.coverage_factor > 0.0) || !std::isfinite(r.coverage_factor)) {
    return InvalidInput(Line(b, source) + ": uncertainty_budget.coverage_factor must be > 0");
  }
  if (const YAML::Node d = b["declared"]; d && d.IsMap()) {
    if (d["table_angle_uncertainty_arcsec"])
      r.table_angle_uncertainty_arcsec = d["table_angle_uncertainty_arcsec"].as<double>();
    if (d["table_step_uncertainty_ppm"])
      r.table_step_uncertainty_ppm = d["table_step_uncertainty_ppm"].as<double>();
    if (d["gravity_uncertainty_ppm"])
      r.gravity_uncertainty_ppm = d["gravity_uncertainty_ppm"].as<double>();
    if (d["temperature_uncertainty_c"])
      r.temperature_uncertainty_c = d["temperature_uncertainty_c"].as<double>();
  }
  if (const YAML::Node t = b["table_errors"]; t && t.IsSequence()) {
    for (const YAML::Node& n : t) {
      auto id = ParamIdFromName(n.as<std::string>());
      if (!id) return InvalidInput(Line(n, source) + ": uncertainty_budget.table_errors: unknown");
      r.table_errors.push_back(*id);
    }
  }
  for (const auto& kv : b["parameters"]) {
    auto id = ParamIdFromName(kv.first.Scalar());
    if (!id || std::find(estimated.begin(), estimated.end(), *id) == estimated.end()) {
      return InvalidInput(Line(kv.first, source) + ": uncertainty_budget: '" + kv.first.Scalar() +
                          "' is not an estimated parameter");
    }
    BudgetEntry e;
    e.id = *id;
    const std::pair<const char*, double*> kParts[] = {
        {"type_a", &e.type_a},           {"table", &e.table},       {"gravity", &e.gravity},
        {"temperature", &e.temperature}, {"combined", &e.combined}, {"expanded", &e.expanded}};
    for (const auto& [key, field] : kParts) {
      if (kv.second[key]) *field = kv.second[key].as<double>();
      if (!(*field >= 0.0) || !std::isfinite(*field)) {
        return InvalidInput(Line(kv.second, source) + ": uncertainty_budget." + kv.first.Scalar() +
                            "." + key + " must be a finite number >= 0");
      }
    }
    const double uc = std::sqrt(e.type_a * e.type_a + e.table * e.table + e.gravity * e.gravity +
                                e.temperature * e.temperature);
    if (std::abs(uc - e.combined) > 1e-9 * uc + 1e-300 ||
        std::abs(r.coverage_factor * e.combined - e.expanded) > 1e-9 * e.expanded + 1e-300) {
      return InvalidInput(Line(kv.second, source) + ": uncertainty_budget." + kv.first.Scalar() +
                          ": combined is not the root sum of squares of its parts, or expanded "
                          "is not coverage_factor x combined");
    }
    r.entries.push_back(e);
  }
  *out = r;
  return Status::Ok();
}

}  // namespace abical
