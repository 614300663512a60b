#include "abical/calibrate.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

#include <yaml-cpp/yaml.h>

#include "util/io_util.h"
#include "util/yaml_util.h"

namespace abical {
namespace {

// The positions in time order: by the first line they came from (a log's
// lines are its time order; a positions CSV's positions are in order of first
// appearance), ties kept in data order.
std::vector<int> TimeOrder(const Dataset& data) {
  std::vector<int> order(data.positions.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return data.positions[a].first_line < data.positions[b].first_line;
  });
  return order;
}

// `obs` restricted to the positions `keep` (indices into obs.data.positions),
// in that order; `name` says which half it is in every message.
Observations Half(const Observations& obs, const std::vector<int>& keep, const std::string& name) {
  Observations h;
  h.kind = obs.kind;
  h.format = obs.format;
  h.data.source = obs.data.source + " (" + name + ")";
  h.scheme.name = obs.scheme.name;
  const bool per_position_intervals = obs.intervals.size() == obs.data.positions.size();
  const bool per_position_scheme = obs.scheme.positions.size() == obs.data.positions.size();
  for (int k : keep) {
    h.data.positions.push_back(obs.data.positions[k]);
    h.data.total_samples += obs.data.positions[k].count;
    if (per_position_intervals) h.intervals.push_back(obs.intervals[k]);
    if (per_position_scheme) h.scheme.positions.push_back(obs.scheme.positions[k]);
  }
  return h;
}

std::string Ordinal(int k) { return std::to_string(k + 1); }

SplitHalves RunSplit(const Observations& obs, const Config& config,
                     const SplitCheckOptions& options, const std::string& kind,
                     const std::vector<int>& a, const std::vector<int>& b,
                     const std::string& description, int fits_before) {
  SplitHalves s;
  auto fitted = [&](int k) {
    if (options.progress) options.progress(fits_before + k, 4);
  };
  s.kind = kind;
  s.description = description;
  s.positions_a = static_cast<int>(a.size());
  s.positions_b = static_cast<int>(b.size());
  const std::string name_a = kind == "time" ? "first half by time" : "odd positions";
  const std::string name_b = kind == "time" ? "second half by time" : "even positions";
  auto ra = Calibrate(Half(obs, a, name_a), config);
  fitted(1);
  if (!ra.ok()) {
    fitted(2);
    s.problem = "the " + name_a + " could not be calibrated: " + ra.status().message();
    return s;
  }
  auto rb = Calibrate(Half(obs, b, name_b), config);
  fitted(2);
  if (!rb.ok()) {
    s.problem = "the " + name_b + " could not be calibrated: " + rb.status().message();
    return s;
  }
  DriftOptions d;
  d.z_threshold = options.max_abs_z;
  auto drift = CompareResults(*ra, *rb, d);
  if (!drift.ok()) {
    s.problem = "the two halves could not be compared: " + drift.status().message();
    return s;
  }
  s.drift = std::move(*drift);
  if (s.drift.chi2_dof == 0) {
    s.problem =
        "the two halves have no joint chi2 (no parameter estimated in both, or a "
        "singular summed covariance)";
    return s;
  }
  s.made = true;
  for (const ParamDrift& p : s.drift.params) {
    if (!p.in_old || !p.in_new) continue;
    if (std::abs(p.z) > s.max_abs_z) {
      s.max_abs_z = std::abs(p.z);
      s.worst_id = p.id;
    }
  }
  s.consistent = s.drift.chi2_p_value >= options.min_p_value && s.max_abs_z <= options.max_abs_z;
  return s;
}

}  // namespace

std::string SplitCheck::Verdict() const {
  bool all_made = !splits.empty();
  for (const SplitHalves& s : splits) {
    if (s.made && !s.consistent) return "inconsistent";
    all_made &= s.made;
  }
  return all_made ? "consistent" : "undetermined";
}

Expected<SplitCheck> CheckSplit(const Observations& obs, const Config& config,
                                const SplitCheckOptions& options) {
  if (Status s = config.Validate(); !s.ok()) return s;
  if (!(options.min_p_value > 0.0 && options.min_p_value < 1.0) || !(options.max_abs_z > 0.0)) {
    return InvalidInput("split check: min_p_value must be in (0, 1) and max_abs_z > 0");
  }
  SplitCheck check;
  check.options = options;
  const std::vector<int> order = TimeOrder(obs.data);
  const int n = static_cast<int>(order.size());
  const int first = (n + 1) / 2;
  std::vector<int> early(order.begin(), order.begin() + first),
      late(order.begin() + first, order.end());
  std::string time_desc = n < 2
                              ? "fewer than two positions"
                              : "positions " + Ordinal(0) + "-" + Ordinal(first - 1) + " against " +
                                    Ordinal(first) + "-" + Ordinal(n - 1) + " in time order";
  std::vector<int> odd, even;
  for (int i = 0; i < n; ++i) (i % 2 == 0 ? odd : even).push_back(order[i]);
  const std::string alt_desc = "positions 1, 3, 5, ... against 2, 4, 6, ... in time order";
  check.splits.push_back(RunSplit(obs, config, options, "time", early, late, time_desc, 0));
  check.splits.push_back(RunSplit(obs, config, options, "alternate", odd, even, alt_desc, 2));
  return check;
}

std::string FormatSplitCheck(const SplitCheck& c) {
  std::string o;
  char line[320];
  for (const SplitHalves& s : c.splits) {
    std::snprintf(line, sizeof(line), "split by %s (%s; %d and %d positions): ", s.kind.c_str(),
                  s.description.c_str(), s.positions_a, s.positions_b);
    o += line;
    if (!s.made) {
      o += "not made: " + s.problem + "\n";
      continue;
    }
    std::snprintf(line, sizeof(line),
                  "joint chi2 = %.4g for %d parameters (p = %.3g), max |z| = %.2f (%s): %s\n",
                  s.drift.chi2, s.drift.chi2_dof, s.drift.chi2_p_value, s.max_abs_z,
                  s.worst_id ? ParamName(*s.worst_id) : "-",
                  s.consistent ? "consistent" : "INCONSISTENT");
    o += line;
  }
  std::snprintf(line, sizeof(line), "(a split agrees when joint p >= %g and every |z| <= %g)\n",
                c.options.min_p_value, c.options.max_abs_z);
  o += line;
  const std::string v = c.Verdict();
  if (v == "consistent") {
    o += "split check: consistent: the halves agree within their sigma\n";
  } else if (v == "inconsistent") {
    o += "split check: INCONSISTENT: the halves of one log disagree beyond their sigma (the "
         "sigma are optimistic, or the instrument changed during the log)\n";
  } else {
    o += "split check: UNDETERMINED: a split could not be made (see above)\n";
  }
  return o;
}

std::string SplitCheckToYaml(const SplitCheck& c) {
  std::string o = "split_check:   # the log cut in two halves, each calibrated; compared\n";
  o += "  verdict: " + c.Verdict() + "\n";
  o += "  min_p_value: " + FormatDouble(c.options.min_p_value) + "\n";
  o += "  max_abs_z: " + FormatDouble(c.options.max_abs_z) + "\n";
  o += "  splits:\n";
  for (const SplitHalves& s : c.splits) {
    o += "    - kind: " + s.kind + "\n";
    o += "      description: " + QuoteYamlString(s.description) + "\n";
    o += "      positions: [" + std::to_string(s.positions_a) + ", " +
         std::to_string(s.positions_b) + "]\n";
    o += std::string("      made: ") + (s.made ? "true" : "false") + "\n";
    if (!s.made) {
      o += "      problem: " + QuoteYamlString(s.problem) + "\n";
      continue;
    }
    o += std::string("      consistent: ") + (s.consistent ? "true" : "false") + "\n";
    o += "      joint: {chi2: " + FormatDouble(s.drift.chi2) +
         ", dof: " + std::to_string(s.drift.chi2_dof) +
         ", p_value: " + FormatDouble(s.drift.chi2_p_value) + "}\n";
    o += "      max_abs_z: " + FormatDouble(s.max_abs_z) + "\n";
    o += std::string("      worst: ") + (s.worst_id ? ParamName(*s.worst_id) : "none") + "\n";
    o += "      parameters:   # change = second half - first half, sigma of the change, z\n";
    for (const ParamDrift& p : s.drift.params) {
      if (!p.in_old || !p.in_new) continue;
      o += std::string("        ") + ParamName(p.id) + ": {change: " + FormatDouble(p.change) +
           ", sigma: " + FormatDouble(p.sigma) + ", z: " + FormatDouble(p.z) + "}\n";
    }
  }
  return o;
}

namespace {

Status ReadSplit(const YAML::Node& n, const std::string& source, SplitHalves* s) {
  const std::string where = yaml::Where(source, n);
  if (!n.IsMap() || !n["kind"] || !n["made"]) {
    return InvalidInput(where + ": split_check.splits: each entry needs 'kind' and 'made'");
  }
  s->kind = n["kind"].as<std::string>();
  if (s->kind != "time" && s->kind != "alternate") {
    return InvalidInput(where + ": split_check: kind must be time or alternate, not '" + s->kind +
                        "'");
  }
  if (n["description"]) s->description = n["description"].as<std::string>();
  if (const YAML::Node p = n["positions"]; p && p.IsSequence() && p.size() == 2) {
    s->positions_a = p[0].as<int>();
    s->positions_b = p[1].as<int>();
  }
  s->made = n["made"].as<bool>();
  if (!s->made) {
    if (n["problem"]) s->problem = n["problem"].as<std::string>();
    return Status::Ok();
  }
  const YAML::Node joint = n["joint"];
  if (!joint || !joint.IsMap() || !n["consistent"] || !n["max_abs_z"]) {
    return InvalidInput(where +
                        ": split_check: a split made needs consistent, joint and "
                        "max_abs_z");
  }
  s->consistent = n["consistent"].as<bool>();
  s->drift.chi2 = joint["chi2"].as<double>();
  s->drift.chi2_dof = joint["dof"].as<int>();
  s->drift.chi2_p_value = joint["p_value"].as<double>();
  s->max_abs_z = n["max_abs_z"].as<double>();
  if (n["worst"]) {
    if (auto id = ParamIdFromName(n["worst"].as<std::string>())) s->worst_id = *id;
  }
  if (const YAML::Node params = n["parameters"]; params && params.IsMap()) {
    for (const auto& kv : params) {
      auto id = ParamIdFromName(kv.first.Scalar());
      if (!id) {
        return InvalidInput(yaml::Where(source, kv.first) + ": split_check: unknown parameter '" +
                            kv.first.Scalar() + "'");
      }
      ParamDrift p;
      p.id = *id;
      p.in_old = p.in_new = true;
      p.change = kv.second["change"].as<double>();
      p.sigma = kv.second["sigma"].as<double>();
      p.z = kv.second["z"].as<double>();
      s->drift.params.push_back(p);
    }
  }
  return Status::Ok();
}

}  // namespace

Expected<std::optional<SplitCheck>> ParseSplitCheckYaml(const std::string& text,
                                                        const std::string& source) {
  auto doc = yaml::Load(text, source);
  if (!doc.ok()) return doc.status();
  if (!doc->IsMap() || !(*doc)["split_check"]) return std::optional<SplitCheck>();
  const YAML::Node n = (*doc)["split_check"];
  SplitCheck c;
  try {
    if (!n.IsMap() || !n["splits"] || !n["splits"].IsSequence()) {
      return InvalidInput(yaml::Where(source, n) + ": split_check needs a 'splits' list");
    }
    if (n["min_p_value"]) c.options.min_p_value = n["min_p_value"].as<double>();
    if (n["max_abs_z"]) c.options.max_abs_z = n["max_abs_z"].as<double>();
    for (const auto& item : n["splits"]) {
      SplitHalves s;
      if (Status st = ReadSplit(item, source, &s); !st.ok()) return st;
      c.splits.push_back(std::move(s));
    }
  } catch (const YAML::Exception& e) {
    return InvalidInput(source + ":" + std::to_string(e.mark.line + 1) +
                        ": split_check: a value of the wrong type or shape: " + e.msg);
  }
  return std::optional<SplitCheck>(std::move(c));
}

}  // namespace abical
