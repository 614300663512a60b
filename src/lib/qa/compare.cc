#include "abical/qa.h"

#include <cmath>
#include <cstdio>

#include <Eigen/Dense>

#include "abical/model.h"
#include "abical/result.h"
#include "util/io_util.h"
#include "util/stats.h"

namespace abical {
namespace {

// The turntable errors are the table's, the linear bias drift in time
// (bias_x_dt..) the run's (its warm-up): neither is the sensor's calibration.
bool IsSensorParam(ParamId id) {
  return BlockOf(id) != Block::kTable && BlockOf(id) != Block::kDrift;
}

}  // namespace

bool DriftReport::Drift() const {
  for (const auto& p : params)
    if (IsSensorParam(p.id) && (p.significant || p.beyond_limit)) return true;
  return false;
}

bool DriftReport::TableChanged() const {
  for (const auto& p : params)
    if (BlockOf(p.id) == Block::kTable && (p.significant || p.beyond_limit)) return true;
  return false;
}

bool DriftReport::Failed() const {
  return Drift() || !old_verdict.Passed() || !new_verdict.Passed();
}

Status DriftOptions::Validate() const {
  if (!(z_threshold > 0.0 && std::isfinite(z_threshold))) {
    return InvalidInput("--z (z_threshold) must be a finite number > 0, not " +
                        FormatDouble(z_threshold));
  }
  return Status::Ok();
}

Expected<DriftReport> CompareResults(const CalibrationResult& a, const CalibrationResult& b,
                                     const DriftOptions& options) {
  if (Status v = options.Validate(); !v.ok()) return v;
  if (Status s = ValidateResult(a, "old result"); !s.ok()) return s;
  if (Status s = ValidateResult(b, "new result"); !s.ok()) return s;
  if (a.output_unit != b.output_unit || a.gravity_unit != b.gravity_unit) {
    return InvalidInput("the two results are in different units of measure (old: output unit '" +
                        a.output_unit + "', gravity unit '" + a.gravity_unit +
                        "'; new: output unit '" + b.output_unit + "', gravity unit '" +
                        b.gravity_unit + "'): refusing to compare them");
  }
  DriftReport d;
  d.z_threshold = options.z_threshold;
  d.old_verdict = EvaluateQa(a, options.qa);
  d.new_verdict = EvaluateQa(b, options.qa);
  const std::string sa = a.provenance.unit.serial, sb = b.provenance.unit.serial;
  if (!sa.empty() && !sb.empty() && sa != sb) {
    d.notes.push_back("WARNING: the serial numbers differ (old '" + sa + "', new '" + sb +
                      "'): these may be two different units");
  }
  if (a.model != b.model) {
    d.notes.push_back("the models differ (" + a.model + " then " + b.model +
                      "): parameters estimated in only one are compared with the other's "
                      "held value");
  }
  std::vector<ParamId> common;
  for (ParamId id : AllParams()) {
    const bool in_a = a.IndexOf(id) >= 0, in_b = b.IndexOf(id) >= 0;
    if (!in_a && !in_b) continue;
    ParamDrift p;
    p.id = id;
    p.in_old = in_a;
    p.in_new = in_b;
    p.old_value = a.calibration.Get(id);
    p.new_value = b.calibration.Get(id);
    p.change = p.new_value - p.old_value;
    p.old_sigma = a.Sigma(id);
    p.new_sigma = b.Sigma(id);
    p.sigma = std::hypot(p.old_sigma, p.new_sigma);
    p.z = p.sigma > 0.0 ? p.change / p.sigma : 0.0;
    p.table_property = BlockOf(id) == Block::kTable && !(in_a && in_b);
    p.significant = !p.table_property && std::abs(p.z) > options.z_threshold;
    if (auto it = options.limits.find(id); it != options.limits.end() && it->second.drift > 0.0) {
      p.limit = it->second.drift;
      p.beyond_limit = std::abs(p.change) > p.limit;
    }
    if (in_a && in_b && IsSensorParam(id)) common.push_back(id);
    if (p.table_property) {
      d.notes.push_back(std::string(ParamName(id)) + " is estimated only in the " +
                        (in_a ? "old" : "new") +
                        " result: a property of the turntable, not sensor drift");
    }
    d.params.push_back(p);
  }
  if (!common.empty()) {
    const int n = static_cast<int>(common.size());
    Eigen::VectorXd delta(n);
    Eigen::MatrixXd c(n, n);
    for (int i = 0; i < n; ++i) {
      delta[i] = b.calibration.Get(common[i]) - a.calibration.Get(common[i]);
      for (int j = 0; j < n; ++j) {
        const int ai = a.IndexOf(common[i]), aj = a.IndexOf(common[j]);
        const int bi = b.IndexOf(common[i]), bj = b.IndexOf(common[j]);
        c(i, j) = a.cov_estimated(ai, aj) + b.cov_estimated(bi, bj);
      }
    }
    Eigen::LDLT<Eigen::MatrixXd> ldlt(c);
    if (ldlt.info() == Eigen::Success && ldlt.isPositive()) {
      d.chi2 = delta.dot(ldlt.solve(delta));
      d.chi2_dof = n;
      d.chi2_p_value = Chi2SurvivalFunction(d.chi2, n);
    } else {
      d.notes.push_back("the summed covariance is singular: no joint chi2");
    }
  }
  return d;
}

std::string FormatDrift(const DriftReport& d, const CalibrationResult& r) {
  std::string o;
  char line[320];
  std::snprintf(line, sizeof(line), "%-16s %14s %14s %11s %11s %8s  %-20s %s\n", "parameter", "old",
                "new", "change", "sigma", "z", "change for people", "flags");
  o += line;
  for (const auto& p : d.params) {
    // The change in people's units at the new calibration's scale of the
    // axis (a scale's change against the nominal with the axis' own sign: a
    // reversed axis has a negative scale).
    const PeopleValue pv =
        PeopleChangeOf(p.id, p.change, p.sigma, AxisScaleOf(p.id, r.calibration), r.nominal_scale);
    std::string flags;
    if (p.significant) flags += " >" + FormatDouble(d.z_threshold) + "sigma";
    if (p.beyond_limit) flags += " >limit(" + FormatDouble(p.limit) + ")";
    if (!p.in_old) flags += " (held in old)";
    if (!p.in_new) flags += " (held in new)";
    if (p.table_property) {
      flags += " table property";
    } else if (BlockOf(p.id) == Block::kTable) {
      flags += " (table)";
    } else if (BlockOf(p.id) == Block::kDrift) {
      flags += " (run: in-run drift)";
    }
    const std::string people = FormatPeopleNumber(pv.value) + " " + pv.unit;
    std::snprintf(line, sizeof(line), "%-16s %14.8g %14.8g %11.3g %11.3g %8.2f  %-20s%s\n",
                  ParamName(p.id), p.old_value, p.new_value, p.change, p.sigma, p.z, people.c_str(),
                  flags.c_str());
    o += line;
  }
  if (d.chi2_dof > 0) {
    std::snprintf(line, sizeof(line), "joint: chi2 = %.4g for %d parameters (p = %.3g)\n", d.chi2,
                  d.chi2_dof, d.chi2_p_value);
    o += line;
  }
  for (const auto& n : d.notes) o += "note: " + n + "\n";
  if (d.TableChanged()) {
    o += "TABLE: at least one turntable error changed significantly (a property of the table, "
         "not sensor drift)\n";
  }
  o += "old result: " + d.old_verdict.Summary() + "\n";
  for (const auto& it : d.old_verdict.items)
    if (it.state == QaState::kFail) o += "  FAIL " + it.name + ": " + it.detail + "\n";
  o += "new result: " + d.new_verdict.Summary() + "\n";
  for (const auto& it : d.new_verdict.items)
    if (it.state == QaState::kFail) o += "  FAIL " + it.name + ": " + it.detail + "\n";
  o += d.Drift() ? "DRIFT: at least one parameter changed significantly or beyond its limit\n"
                 : "no significant drift\n";
  return o;
}

std::string DriftToYaml(const DriftReport& d) {
  std::string o = "abical_compare: 1\n";
  o += "z_threshold: " + FormatDouble(d.z_threshold) + "\n";
  o += "parameters:\n";
  for (const auto& p : d.params) {
    o += std::string("  ") + ParamName(p.id) + ": {old: " + FormatDouble(p.old_value) +
         ", new: " + FormatDouble(p.new_value) + ", change: " + FormatDouble(p.change) +
         ", old_sigma: " + FormatDouble(p.old_sigma) + ", new_sigma: " + FormatDouble(p.new_sigma) +
         ", sigma: " + FormatDouble(p.sigma) + ", z: " + FormatDouble(p.z) +
         ", limit: " + FormatDouble(p.limit) +
         ", significant: " + (p.significant ? "true" : "false") +
         ", beyond_limit: " + (p.beyond_limit ? "true" : "false") +
         ", table_property: " + (p.table_property ? "true" : "false") + "}\n";
  }
  o += "joint: {chi2: " + FormatDouble(d.chi2) + ", dof: " + std::to_string(d.chi2_dof) +
       ", p_value: " + FormatDouble(d.chi2_p_value) + "}\n";
  o += std::string("drift: ") + (d.Drift() ? "true" : "false") + "\n";
  o += std::string("table_changed: ") + (d.TableChanged() ? "true" : "false") + "\n";
  o += std::string("qa: {old: ") + (d.old_verdict.Passed() ? "pass" : "fail") +
       ", new: " + (d.new_verdict.Passed() ? "pass" : "fail") + "}\n";
  return o;
}

}  // namespace abical
