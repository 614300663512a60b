#include "abical/qa.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "abical/config.h"
#include "abical/design.h"
#include "abical/model.h"
#include "util/io_util.h"
#include "util/stats.h"

namespace abical {
namespace {

std::string G(const char* fmt, double v) {
  char b[64];
  std::snprintf(b, sizeof(b), fmt, v);
  return b;
}

// The chi2 of the noise model as given, before noise.misfit changed it.
double RawChi2(const FitInfo& f) { return f.chi2_given > 0.0 ? f.chi2_given : f.chi2; }

QaItem ConvergenceItem(const CalibrationResult& r) {
  QaItem it{"convergence", QaState::kNotApplicable, "closed form (the linear fit): no solver"};
  if (!r.solver.used) return it;
  it.state = r.solver.termination == "CONVERGENCE" ? QaState::kPass : QaState::kFail;
  it.detail = "solver " + r.solver.termination + " after " + std::to_string(r.solver.iterations) +
              " iterations";
  return it;
}

// The misfit component in people's units: arcsec, or ug for the norm's.
std::pair<double, std::string> MisfitPeople(const FitInfo& f) {
  if (f.misfit_component == "norm_sigma_g") return {f.misfit_value * 1e6, "ug"};
  return {f.misfit_value, "arcsec"};
}

QaItem Chi2Item(const CalibrationResult& r, const QaPolicy& policy) {
  const FitInfo& f = r.fit;
  QaItem it{"chi2", QaState::kNotApplicable, ""};
  if (f.sigma_source == "residuals" || f.dof <= 0) {
    it.detail =
        "the noise was estimated from the residuals (chi2 = dof by construction): not a "
        "test of the fit";
    return it;
  }
  const double chi2 = RawChi2(f);
  const double p = Chi2SurvivalFunction(chi2, f.dof);
  it.detail = "chi2 = " + G("%.6g", chi2) + " for " + std::to_string(f.dof) + " dof with the " +
              "noise model as given, p = " + G("%.3g", p) + " (qa.min_p " + G("%g", policy.min_p) +
              ")";
  if (p > policy.min_p) {
    it.state = QaState::kPass;
    return it;
  }
  it.state = QaState::kFail;
  if (f.misfit_applied && !f.misfit_component.empty()) {
    const auto [v, unit] = MisfitPeople(f);
    it.detail += "; the fit needed a misfit component " + f.misfit_component + " = " +
                 G("%.3g", v) + " " + unit;
    if (policy.max_misfit > 0.0 && v <= policy.max_misfit) {
      it.state = QaState::kPass;
      it.detail += ", accepted by qa.max_misfit " + G("%g", policy.max_misfit) + " " + unit;
    } else {
      it.detail += policy.max_misfit > 0.0
                       ? ", above qa.max_misfit " + G("%g", policy.max_misfit) + " " + unit
                       : ": a finding (qa.max_misfit not set)";
    }
  } else if (f.misfit_component.rfind("beyond_", 0) == 0) {
    it.detail += "; no angle-setting error explains it (" + f.misfit_component + ")";
  } else if (f.misfit_scale != 1.0) {
    it.detail += "; the sigma were scaled by sqrt(chi2/dof) (noise.misfit: scale): a finding";
  }
  return it;
}

QaItem OutlierItem(const CalibrationResult& r, const QaPolicy& policy) {
  QaItem it{"outliers", QaState::kNotApplicable, "no residuals in the result"};
  if (r.residuals.empty()) return it;
  int n = 0;
  std::string names;
  for (const auto& p : r.residuals) {
    if (!p.outlier) continue;
    ++n;
    if (n <= 5) names += (names.empty() ? "" : ", ") + p.label;
  }
  it.state = n <= policy.max_outliers ? QaState::kPass : QaState::kFail;
  it.detail = std::to_string(n) + " of " + std::to_string(r.residuals.size()) +
              " positions flagged as outliers (qa.max_outliers " +
              std::to_string(policy.max_outliers) + ")" +
              (n > 0 ? ": " + names + (n > 5 ? ", ..." : "") : "");
  return it;
}

QaItem UnitsItem(const CalibrationResult& r, const QaInputs& in) {
  QaItem it{"units", QaState::kNotApplicable, "no config given: nothing to match"};
  if (!in.output_unit && !in.nominal_scale && !in.gravity_unit) return it;
  std::vector<std::string> bad;
  if (in.output_unit && *in.output_unit != r.output_unit)
    bad.push_back("output unit '" + *in.output_unit + "' against the result's '" + r.output_unit +
                  "'");
  if (in.nominal_scale &&
      std::abs(*in.nominal_scale - r.nominal_scale) > 1e-12 * std::abs(r.nominal_scale))
    bad.push_back("nominal scale " + FormatDouble(*in.nominal_scale) + " against the result's " +
                  FormatDouble(r.nominal_scale));
  if (in.gravity_unit && *in.gravity_unit != r.gravity_unit)
    bad.push_back("gravity unit '" + *in.gravity_unit + "' against the result's '" +
                  r.gravity_unit + "'");
  if (bad.empty()) {
    it.state = QaState::kPass;
    it.detail = "the config's units are the result's (" + r.output_unit + ", nominal scale " +
                FormatDouble(r.nominal_scale) + ", gravity in " + r.gravity_unit + ")";
    return it;
  }
  it.state = QaState::kFail;
  std::string list;
  for (const auto& b : bad) list += (list.empty() ? "" : "; ") + b;
  it.detail = (in.limits_source.empty() ? std::string("the config") : in.limits_source) +
              " is for other units: " + list + ": its limits are refused";
  return it;
}

QaCheck LimitCheck(const CalibrationResult& r, ParamId id, const QaLimit& lim) {
  QaCheck c;
  c.id = id;
  c.value = r.calibration.Get(id);
  c.limit = lim;
  c.pass = c.value >= lim.min && c.value <= lim.max;
  const double m =
      std::min(lim.HasMin() ? c.value - lim.min : 1e300, lim.HasMax() ? lim.max - c.value : 1e300);
  const double sigma = r.Sigma(id);
  c.margin_sigma = sigma > 0.0 ? m / sigma : (m >= 0 ? INFINITY : -INFINITY);
  double ref = 0.0;
  if (lim.HasMin() && lim.HasMax()) {
    ref = 0.5 * (lim.max - lim.min);
  } else {
    const double zero = PeopleZeroOf(id, AxisScaleOf(id, r.calibration), r.nominal_scale);
    ref = std::abs((lim.HasMin() ? lim.min : lim.max) - zero);
  }
  c.margin_percent = ref > 0.0 ? 100.0 * m / ref : NAN;
  return c;
}

QaItem LimitsItem(const CalibrationResult& r, const QaInputs& in, bool refused,
                  std::vector<QaCheck>* checks) {
  QaItem it{"limits", QaState::kNotApplicable, "no qa.NAME.min/max limits given"};
  int set = 0;
  for (const auto& [id, lim] : in.limits) set += lim.HasMin() || lim.HasMax();
  if (set == 0) return it;
  if (refused) {
    it.state = QaState::kFail;
    it.detail = std::to_string(set) + " limits refused: the config's units are not the result's";
    return it;
  }
  std::string failed;
  int n_failed = 0;
  for (const auto& [id, lim] : in.limits) {
    if (!lim.HasMin() && !lim.HasMax()) continue;
    checks->push_back(LimitCheck(r, id, lim));
    if (!checks->back().pass) {
      ++n_failed;
      failed += (failed.empty() ? "" : ", ") + std::string(ParamName(id));
    }
  }
  it.state = n_failed == 0 ? QaState::kPass : QaState::kFail;
  it.detail = n_failed == 0 ? "all " + std::to_string(set) + " limits met"
                            : std::to_string(n_failed) + " of " + std::to_string(set) +
                                  " limits violated: " + failed;
  return it;
}

QaItem ObservabilityItem(const CalibrationResult& r) {
  QaItem it{"observability", QaState::kPass,
            "every parameter asked for was estimated, or held at a value the config gave"};
  if (r.held_unobservable.empty()) return it;
  it.state = QaState::kFail;
  it.detail =
      "held because the positions cannot observe them (model.hold_unobservable), not at "
      "a measured value:";
  for (ParamId id : r.held_unobservable)
    it.detail += std::string(" ") + ParamName(id) + " = " + FormatDouble(r.calibration.Get(id));
  return it;
}

bool Contains(const std::vector<ParamId>& v, ParamId id) {
  return std::find(v.begin(), v.end(), id) != v.end();
}

}  // namespace

bool QaVerdict::Passed() const { return Failed() == 0; }

int QaVerdict::Failed() const {
  int n = 0;
  for (const auto& it : items) n += it.state == QaState::kFail;
  return n;
}

std::string QaVerdict::Summary() const {
  int applied = 0;
  std::string failed;
  for (const auto& it : items) {
    applied += it.state != QaState::kNotApplicable;
    if (it.state == QaState::kFail) failed += (failed.empty() ? "" : ", ") + it.name;
  }
  if (Passed()) return "QA PASS: all " + std::to_string(applied) + " checks pass";
  return "QA FAIL: " + std::to_string(Failed()) + " of " + std::to_string(applied) +
         " checks fail (" + failed + ")";
}

QaInputs QaInputsFromConfig(const Config& c) {
  QaInputs in;
  in.limits = c.qa;
  in.policy = c.qa_policy;
  in.output_unit = c.sensor.output_unit;
  in.nominal_scale = c.sensor.nominal_scale;
  in.gravity_unit = c.gravity.unit;
  in.limits_source = c.source;
  return in;
}

std::vector<TableAlias> UnobservedTableErrors(const CalibrationResult& r) {
  std::vector<TableAlias> out;
  if (r.residuals.empty()) return out;
  std::vector<Position> positions;
  double count = 0.0;
  for (const auto& p : r.residuals) {
    if (p.gravity_direction) return out;  // gravity_norm: no table
    positions.push_back({p.tilt_deg, p.rotary_deg});
    count += static_cast<double>(p.count);
  }
  DesignModel m;
  for (ParamId id : r.estimated) {
    if (BlockOf(id) == Block::kTable) m.turntable.push_back(id);
    if (BlockOf(id) == Block::kK2) m.nonlinearity = true;
  }
  m.nominal_scale = r.nominal_scale;
  const double s = r.fit.noise_sigma.mean();
  if (s > 0.0 && std::isfinite(s)) m.sigma = s;
  m.samples = std::max(1, static_cast<int>(count / positions.size()));
  // The design's free parameters must be the result's (no held triad parameter).
  if (m.FreeParams() != r.estimated) return out;
  auto a = AnalyzeDesign(positions, m);
  if (!a.ok()) return out;
  for (const AliasColumn& col : a->alias) {
    if (BlockOf(col.error_id) != Block::kTable || Contains(r.held, col.error_id)) continue;
    TableAlias t;
    t.error = col.error_id;
    for (size_t c = 0; c < a->free.size(); ++c) {
      if (col.bias_people[c] == 0.0) continue;
      // The design linearises at scale = nominal: its bias, scale and k2
      // aliases are relative to the axis' scale, so they grow with the
      // result's own scale (angles do not).
      const ParamId id = a->free[c];
      const double rel = BlockOf(id) == Block::kMis || BlockOf(id) == Block::kTable
                             ? 1.0
                             : std::abs(AxisScaleOf(id, r.calibration) / m.nominal_scale);
      t.per_arcsec.push_back({id, col.bias_people[c] / PeopleFactor(id, m.nominal_scale) * rel});
    }
    t.residual_chi_per_arcsec = col.residual_chi;
    // Invisible: even 100 arcsec of it would show as less than 0.01 sigma.
    t.invisible = col.residual_chi * 100.0 < 1e-2;
    out.push_back(t);
  }
  return out;
}

QaVerdict EvaluateQa(const CalibrationResult& r, const QaInputs& in) {
  QaVerdict v;
  v.items.push_back(ConvergenceItem(r));
  v.items.push_back(Chi2Item(r, in.policy));
  v.items.push_back(OutlierItem(r, in.policy));
  const QaItem units = UnitsItem(r, in);
  v.items.push_back(LimitsItem(r, in, units.state == QaState::kFail, &v.limits));
  v.items.push_back(units);
  v.items.push_back(ObservabilityItem(r));
  v.table_aliases = UnobservedTableErrors(r);
  const std::string notes = FormatTableNotices(v.table_aliases, r);
  for (size_t b = 0, e; b < notes.size(); b = e + 1) {
    e = notes.find('\n', b);
    if (e == std::string::npos) e = notes.size();
    if (e > b) v.notices.push_back(notes.substr(b, e - b));
  }
  return v;
}

std::string FormatTableNotices(const std::vector<TableAlias>& aliases, const CalibrationResult& r) {
  std::string o;
  for (const TableAlias& t : aliases) {
    if (!t.invisible) continue;
    o += std::string("note: the positions cannot see turntable error ") + ParamName(t.error) +
         " (not estimated, not held at a measured value; chi2 cannot show it): 1 " +
         (IsStepSize(t.error) ? "ppm" : "arcsec") + " of it moves";
    bool first = true;
    for (const auto& [id, a] : t.per_arcsec) {
      const PeopleValue pv =
          PeopleChangeOf(id, a, 0.0, AxisScaleOf(id, r.calibration), r.nominal_scale);
      o += std::string(first ? " " : ", ") + ParamName(id) + " by " + G("%+.3g", pv.value) + " " +
           pv.unit;
      first = false;
    }
    o += std::string("; measure it (model.held) or declare the table's accuracy (qa.") +
         (IsStepSize(t.error) ? "table_step_uncertainty_ppm" : "table_angle_uncertainty_arcsec") +
         ")\n";
  }
  return o;
}

std::string FormatVerdict(const QaVerdict& v) {
  std::string o = v.Summary() + "\n";
  for (const auto& it : v.items) {
    o += std::string("  ") +
         (it.state == QaState::kPass   ? "pass "
          : it.state == QaState::kFail ? "FAIL "
                                       : "n/a  ") +
         it.name + ": " + it.detail + "\n";
  }
  return o;
}

void ComputeBudget(const QaPolicy& policy, CalibrationResult* r) {
  UncertaintyBudget b;
  b.coverage_factor = policy.coverage_factor;
  b.table_angle_uncertainty_arcsec = policy.table_angle_uncertainty_arcsec;
  b.table_step_uncertainty_ppm = policy.table_step_uncertainty_ppm;
  b.gravity_uncertainty_ppm = policy.gravity_uncertainty_ppm;
  b.temperature_uncertainty_c = policy.temperature_uncertainty_c;
  const std::vector<TableAlias> aliases = UnobservedTableErrors(*r);
  for (const TableAlias& t : aliases) b.table_errors.push_back(t.error);
  for (ParamId id : r->estimated) {
    BudgetEntry e;
    e.id = id;
    e.type_a = r->Sigma(id);
    double table_sq = 0.0;
    for (const TableAlias& t : aliases) {
      // per_arcsec is per people's unit of the error: 1 ppm of a step size.
      const double declared = IsStepSize(t.error) ? policy.table_step_uncertainty_ppm
                                                  : policy.table_angle_uncertainty_arcsec;
      for (const auto& [pid, a] : t.per_arcsec)
        if (pid == id) table_sq += std::pow(a * declared, 2);
    }
    e.table = std::sqrt(table_sq);
    if (BlockOf(id) == Block::kScale)
      e.gravity = std::abs(r->calibration.Get(id)) * policy.gravity_uncertainty_ppm * 1e-6;
    // At t_ref_c, d p / dT is the first-order coefficient.
    if (!r->thermal.Empty()) {
      const int k = r->thermal.IndexOf(id, 1);
      if (k >= 0)
        e.temperature = std::abs(r->thermal.terms[k].value) * policy.temperature_uncertainty_c;
    }
    e.combined = std::sqrt(e.type_a * e.type_a + e.table * e.table + e.gravity * e.gravity +
                           e.temperature * e.temperature);
    e.expanded = b.coverage_factor * e.combined;
    b.entries.push_back(e);
  }
  r->budget = b;
}

}  // namespace abical
