#include "abical/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "abical/calibrate.h"
#include "abical/model.h"
#include "model/covariance.h"
#include "report/report_sections.h"
#include "report/report_table.h"
#include "util/io_util.h"
#include "util/svg_plot.h"

namespace abical {
namespace {

using report::Esc;  // report_sections.h: one escaping and number format for the page
using report::Num;

// Diverging blue - white - red for rho in [-1, 1].
std::string HeatColor(double rho) {
  rho = std::max(-1.0, std::min(1.0, rho));
  const double t = std::abs(rho);
  const int r0 = rho >= 0 ? 178 : 33, g0 = rho >= 0 ? 24 : 102, b0 = rho >= 0 ? 43 : 172;
  const int r = static_cast<int>(255 + (r0 - 255) * t), g = static_cast<int>(255 + (g0 - 255) * t),
            b = static_cast<int>(255 + (b0 - 255) * t);
  char c[16];
  std::snprintf(c, sizeof(c), "#%02x%02x%02x", r, g, b);
  return c;
}

const char kStyle[] = R"(<style>
body{font-family:sans-serif;margin:24px;color:#222;max-width:1150px}
h1{font-size:1.5em;margin-bottom:4px} h2{font-size:1.15em;border-bottom:1px solid #ccc;padding-bottom:3px;margin-top:28px}
table{border-collapse:collapse;margin:8px 0;font-size:0.85em}
th,td{border:1px solid #ccc;padding:3px 7px;text-align:right}
th{background:#f2f2f2} td.l,th.l{text-align:left}
.pass{background:#d8f0d8;color:#145214;font-weight:bold} .fail{background:#f8d0d0;color:#8b0000;font-weight:bold}
.banner{display:inline-block;padding:6px 14px;margin:6px 8px 6px 0;border-radius:4px}
.warn{background:#fff3cd;color:#664d03} .missing{background:#eee;padding:10px;border:1px dashed #999}
.heat td{width:38px;height:24px;text-align:center;font-size:0.8em;padding:1px}
.small{color:#666;font-size:0.85em} svg{max-width:100%;height:auto}
</style>
)";

// The residual plot (observed - model, output units) or the studentised one
// with the per-position norm and the outlier threshold.
svg::CategoryPlot ResidualPlot(const CalibrationResult& r, bool normalized, double threshold) {
  svg::CategoryPlot p;
  const size_t n = r.residuals.size();
  if (n > 24) p.height = 380;
  p.x_title = "position";
  const char* const kAxis[] = {"x", "y", "z"};
  const char* const kColor[] = {"#1f77b4", "#2ca02c", "#d62728"};
  for (int i = 0; i < 3; ++i) {
    svg::Series s;
    s.name = kAxis[i];
    s.color = kColor[i];
    // People's units: a residual over its axis' scale, in ug.
    const double to_ug = 1e6 / std::abs(r.calibration.scale[i]);
    for (const auto& pr : r.residuals)
      s.y.push_back(normalized ? pr.normalized[i] : pr.residual[i] * to_ug);
    p.series.push_back(std::move(s));
  }
  for (const auto& pr : r.residuals) p.categories.push_back(pr.label);
  if (normalized) {
    p.title = "studentised residuals per position";
    p.y_title = "residual / σ";
    svg::Series norm;
    norm.name = "norm";
    norm.color = "#000000";
    norm.mark = svg::Mark::kPoint;
    for (const auto& pr : r.residuals) norm.y.push_back(pr.norm);
    p.series.push_back(std::move(norm));
    p.lines.push_back({threshold, "outlier if norm > " + FormatDouble(threshold), "#888888"});
  } else {
    p.title = "residuals per position (observed − model)";
    p.y_title = "residual [µg]";
  }
  return p;
}

const QaCheck* CheckOf(const Report& rep, ParamId id) {
  for (const auto& c : rep.checks)
    if (c.id == id) return &c;
  return nullptr;
}

// Title, the line under it and the banners (QA verdict, warnings).
std::string HeaderHtml(const CalibrationResult& r, const ReportOptions& options,
                       const Report& rep) {
  std::string h;
  h += "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>" +
       Esc(options.title) + "</title>\n" + kStyle + report::PrintCss() + "</head><body>\n";
  h += "<h1>" + Esc(options.title) + "</h1>\n<div class=\"small\">";
  if (!options.result_source.empty()) h += "result: " + Esc(options.result_source) + " &middot; ";
  h += "model " + Esc(r.model) + " &middot; " + std::to_string(r.fit.positions) + " positions, " +
       std::to_string(r.fit.samples) + " samples &middot; output unit " + Esc(r.output_unit) +
       "</div>\n<div>";
  h += "<span class=\"banner " + std::string(rep.QaPassed() ? "pass" : "fail") + "\">" +
       Esc(rep.verdict.Summary()) + "</span>";
  if (rep.checks.empty()) {
    h += "<span class=\"banner warn\">no QA limits given" +
         std::string(options.limits_source.empty() ? " (pass --config)" : "") + "</span>";
  }
  if (!r.warnings.empty()) {
    h += "<span class=\"banner warn\">" + std::to_string(r.warnings.size()) +
         " warning(s): see below</span>";
  }
  h += "</div>\n";
  return h + report::ProvenanceHtml(r);
}

// A limit as configured, in people's units: "±4 mg", "±4 %", "≤ 120 ppm".
std::string LimitText(const CalibrationResult& r, ParamId id, const QaLimit& l) {
  const double axis = AxisScaleOf(id, r.calibration);
  const double zero = PeopleZeroOf(id, axis, r.nominal_scale);
  const double f = std::abs(PeopleFactorOf(id, axis, r.nominal_scale));
  std::string unit = PeopleUnitOf(id);
  auto people = [&](double v) { return (v - zero) * f; };
  double scale = 1.0;
  auto pick = [&](double mag) {
    if (unit == "ug" && mag >= 1000.0) {
      unit = "mg";
      scale = 1e-3;
    } else if (unit == "ppm" && mag >= 10000.0) {
      unit = "%";
      scale = 1e-4;
    }
  };
  if (l.HasMin() && l.HasMax()) {
    const double lo = people(l.min), hi = people(l.max);
    pick(std::max(std::abs(lo), std::abs(hi)));
    if (std::abs(lo + hi) <= 1e-9 * std::max(std::abs(lo), std::abs(hi)))
      return "&plusmn;" + Num("%.4g", hi * scale) + " " + Esc(report::PrettyUnit(unit));
    return Num("%.4g", lo * scale) + " &hellip; " + Num("%.4g", hi * scale) + " " +
           Esc(report::PrettyUnit(unit));
  }
  const double v = people(l.HasMin() ? l.min : l.max);
  pick(std::abs(v));
  return std::string(l.HasMin() ? "&ge; " : "&le; ") + Num("%.4g", v * scale) + " " +
         Esc(report::PrettyUnit(unit));
}

// A limit as configured (file units), then in people's units.
std::string ConfiguredLimitText(const CalibrationResult& r, ParamId id, const QaLimit& l) {
  const double zero = PeopleZeroOf(id, AxisScaleOf(id, r.calibration), r.nominal_scale);
  const std::string unit = Esc(FileUnit(id, r.output_unit));
  std::string file;
  if (l.HasMin() && l.HasMax()) {
    const double mid = 0.5 * (l.min + l.max), half = 0.5 * (l.max - l.min);
    file = std::abs(mid - zero) <= 1e-12 * std::max(std::abs(zero), half)
               ? (zero != 0.0 ? Num("%.6g", zero) + " " : std::string()) + "&plusmn;" +
                     Num("%.6g", half) + " " + unit
               : Num("%.6g", l.min) + " &hellip; " + Num("%.6g", l.max) + " " + unit;
  } else {
    file = std::string(l.HasMin() ? "&ge; " : "&le; ") + Num("%.6g", l.HasMin() ? l.min : l.max) +
           " " + unit;
  }
  return file + " (" + LimitText(r, id, l) + ")";
}

// One row of the parameter table: file units, people's units, QA.
std::string ParamRowHtml(const CalibrationResult& r, const Report& rep, ParamId id, bool held) {
  const PeopleValue pv = ToPeopleUnits(r, id);
  const double sigma = held ? 0.0 : r.Sigma(id);
  std::string limit = "&ndash;", margin = "&ndash;", verdict = "&ndash;", cls;
  if (const QaCheck* c = CheckOf(rep, id)) {
    limit = ConfiguredLimitText(r, id, c->limit);
    margin = (std::isfinite(c->margin_sigma) ? Num("%+.1f", c->margin_sigma) + "&sigma;"
                                             : std::string("&ndash;")) +
             " / " + Num("%+.0f", c->margin_percent) + " %";
    verdict = c->pass ? "pass" : "FAIL";
    cls = c->pass ? " class=\"pass\"" : " class=\"fail\"";
  }
  auto people = [](double v, std::string (*format)(double)) {
    return std::isfinite(v) ? format(v) : std::string("&ndash;");
  };
  return "<tr><td class=\"l\">" + std::string(ParamName(id)) + (held ? " (held)" : "") +
         "</td><td>" + Num("%.10g", r.calibration.Get(id)) + "</td><td>" +
         (held ? "held" : Num("%.3g", sigma)) + "</td><td class=\"l\">" +
         Esc(FileUnit(id, r.output_unit)) + "</td><td>" + people(pv.value, FormatPeopleNumber) +
         "</td><td>" + (held ? "&ndash;" : people(pv.sigma, FormatPeopleSigma)) +
         "</td><td class=\"l\">" + Esc(report::PrettyUnit(pv.unit)) + "</td><td>" + limit +
         "</td><td>" + margin + "</td><td" + cls + ">" + verdict + "</td></tr>\n";
}

std::string ParametersHtml(const CalibrationResult& r, const Report& rep) {
  std::string h =
      "<h2>Parameters</h2>\n<table><tr><th class=\"l\">parameter</th><th>value</th>"
      "<th>1&sigma;</th><th class=\"l\">unit</th><th>for people</th><th>1&sigma;</th>"
      "<th class=\"l\">unit</th><th>QA limit</th><th>margin (&sigma; / % of limit)</th>"
      "<th>QA</th></tr>\n";
  for (ParamId id : r.estimated) h += ParamRowHtml(r, rep, id, false);
  for (ParamId id : r.held) h += ParamRowHtml(r, rep, id, true);
  std::string legend = PeopleUnitsLegend(r.output_unit, r.nominal_scale);
  for (size_t at = legend.find(" ug"); at != std::string::npos; at = legend.find(" ug", at + 1))
    legend.replace(at, 3, " µg");
  h += "</table>\n<div class=\"small\">" + Esc(legend) + "</div>\n";
  // QA limits on parameters not in the table.
  for (const auto& c : rep.checks) {
    if (r.IndexOf(c.id) < 0 && std::find(r.held.begin(), r.held.end(), c.id) == r.held.end()) {
      h += "<div class=\"" + std::string(c.pass ? "" : "fail") + "\">QA limit on " +
           ParamName(c.id) + " (not estimated, value " + Esc(FormatDouble(c.value)) +
           "): " + (c.pass ? "pass" : "FAIL") + "</div>\n";
    }
  }
  return h;
}

// K and K^-1 with their 1 sigma.
std::string LinearModelHtml(const CalibrationResult& r) {
  const KUncertainty ku = PropagateToK(r.calibration, r.estimated, r.cov_estimated);
  std::string h = "<h2>Linear model: v = K f + V0</h2>\n";
  auto matrix_table = [&](const std::string& name, const Eigen::Matrix3d& m,
                          const Eigen::Matrix3d& s, const std::string& unit, const char* rows,
                          const char* cols) {
    h += "<table style=\"display:inline-table;margin-right:24px\"><tr><th colspan=\"4\">" + name +
         " [" + Esc(unit) + "] &plusmn; 1&sigma;</th></tr>\n<tr><th></th>";
    for (int j = 0; j < 3; ++j)
      h += std::string("<th>") + cols + "<sub>" + "xyz"[j] + "</sub></th>";
    h += "</tr>\n";
    for (int i = 0; i < 3; ++i) {
      h += std::string("<tr><th>") + rows + "<sub>" + "xyz"[i] + "</sub></th>";
      for (int j = 0; j < 3; ++j)
        h += "<td>" + Num("%.9f", m(i, j)) + " &plusmn; " + Num("%.2g", s(i, j)) + "</td>";
      h += "</tr>\n";
    }
    h += "</table>\n";
  };
  matrix_table("K", r.K, ku.K_sigma, r.output_unit + "/g", "v", "f");
  matrix_table("K<sup>&minus;1</sup>", r.K_inv, ku.K_inv_sigma, "g/" + r.output_unit, "f", "v");
  h += "<div class=\"small\">rows: the output (v, " + Esc(r.output_unit) +
       ") of K and the specific force (f, g) of K<sup>&minus;1</sup>; columns: the other.</div>\n";
  return h;
}

std::string CorrelationHtml(const CalibrationResult& r) {
  std::string h = "<h2>Correlation of the estimated parameters</h2>\n";
  const Eigen::MatrixXd rho = CorrelationFromCovariance(r.cov_estimated);
  if (rho.rows() != static_cast<Eigen::Index>(r.estimated.size()) || rho.rows() == 0) {
    return h + "<p>no covariance in the result</p>\n";
  }
  h += "<table class=\"heat\"><tr><th></th>";
  for (ParamId id : r.estimated)
    h += "<th style=\"writing-mode:vertical-rl\">" + std::string(ParamName(id)) + "</th>";
  h += "</tr>\n";
  for (size_t i = 0; i < r.estimated.size(); ++i) {
    h += "<tr><th class=\"l\">" + std::string(ParamName(r.estimated[i])) + "</th>";
    for (size_t j = 0; j < r.estimated.size(); ++j) {
      const double v = rho(i, j);
      h += "<td style=\"background:" + HeatColor(v) + (std::abs(v) > 0.6 ? ";color:white" : "") +
           "\" title=\"" + ParamName(r.estimated[i]) + " / " + ParamName(r.estimated[j]) + "\">" +
           Num("%.2f", v) + "</td>";
    }
    h += "</tr>\n";
  }
  h += "</table>\n<div class=\"small\">colour: <span style=\"background:" + HeatColor(-1) +
       ";color:white;padding:0 6px\">&minus;1</span><span style=\"background:" + HeatColor(-0.5) +
       ";padding:0 6px\">&minus;0.5</span><span style=\"padding:0 6px\">0</span>"
       "<span style=\"background:" +
       HeatColor(0.5) +
       ";padding:0 6px\">+0.5</span><span "
       "style=\"background:" +
       HeatColor(1) + ";color:white;padding:0 6px\">+1</span></div>\n";
  return h;
}

// The plots (or why they are missing) and the table of residuals. A position
// with commanded angles shows them; a still interval of a gravity_norm fit
// shows its fitted gravity direction instead (it has no commanded angles).
std::string ResidualsHtml(const CalibrationResult& r, const std::vector<std::string>& svgs,
                          const std::string& plot_problem) {
  std::string h = "<h2>Residuals per position</h2>\n";
  if (!svgs.empty()) {
    for (const auto& s : svgs) h += "<div class=\"plot\">" + s + "</div>\n";
  } else {
    h += "<div class=\"missing\">Plots are missing: " + Esc(plot_problem) +
         ". Every number is in the tables.</div>\n";
  }
  bool directions = false;
  for (const auto& p : r.residuals) directions |= p.gravity_direction.has_value();
  h += directions ? "<table><tr><th class=\"l\">position</th><th colspan=\"3\">fitted gravity "
                    "direction (body frame, f/|f|)</th>"
                  : "<table><tr><th class=\"l\">position</th><th>tilt [deg]</th>"
                    "<th>rotary [deg]</th>";
  h += "<th>samples</th><th>r<sub>x</sub></th><th>r<sub>y</sub></th><th>r<sub>z</sub></th>"
       "<th>r<sub>x</sub>/&sigma;</th><th>r<sub>y</sub>/&sigma;</th><th>r<sub>z</sub>/&sigma;</th>"
       "<th>norm</th><th>outlier</th></tr>\n";
  for (const auto& p : r.residuals) {
    h += "<tr><td class=\"l\">" + Esc(p.label) + "</td>";
    if (p.gravity_direction) {
      for (int i = 0; i < 3; ++i) h += "<td>" + Num("%+.5f", (*p.gravity_direction)[i]) + "</td>";
    } else {
      h += "<td>" + Num("%.4f", p.tilt_deg) + "</td><td>" + Num("%.4f", p.rotary_deg) + "</td>" +
           (directions ? "<td>&ndash;</td>" : "");
    }
    h += "<td>" + std::to_string(p.count) + "</td>";
    for (int i = 0; i < 3; ++i) h += "<td>" + Num("%.3g", p.residual[i]) + "</td>";
    for (int i = 0; i < 3; ++i) h += "<td>" + Num("%+.2f", p.normalized[i]) + "</td>";
    h += "<td>" + Num("%.2f", p.norm) + "</td><td" + (p.outlier ? " class=\"fail\">yes" : ">no") +
         "</td></tr>\n";
  }
  return h + "</table>\n";
}

std::string DiagnosticsHtml(const CalibrationResult& r) {
  std::string h = "<h2>Fit diagnostics</h2>\n<table>\n";
  auto row = [&](const std::string& k, const std::string& v) {
    h += "<tr><th class=\"l\">" + k + "</th><td class=\"l\">" + v + "</td></tr>\n";
  };
  row("model", Esc(r.model));
  row("positions / samples",
      std::to_string(r.fit.positions) + " / " + std::to_string(r.fit.samples));
  row("degrees of freedom", std::to_string(r.fit.dof));
  row("&chi;&sup2;", Num("%.5g", r.fit.chi2) + " (p = " + Num("%.3g", r.fit.p_value) + ")");
  row("residual RMS x, y, z [" + Esc(r.output_unit) + "]", Num("%.3g", r.fit.rms[0]) + ", " +
                                                               Num("%.3g", r.fit.rms[1]) + ", " +
                                                               Num("%.3g", r.fit.rms[2]));
  row("per-sample &sigma; x, y, z [" + Esc(r.output_unit) + "]",
      Num("%.3g", r.fit.noise_sigma[0]) + ", " + Num("%.3g", r.fit.noise_sigma[1]) + ", " +
          Num("%.3g", r.fit.noise_sigma[2]));
  row("uncertainty from", Esc(r.fit.sigma_source));
  row("max |&sigma;<sub>est</sub>/&sigma;<sub>pred</sub> &minus; 1|",
      Num("%.2f", 100.0 * r.sigma_rel_diff) + " %");
  if (r.solver.used) {
    row("solver", Esc(r.solver.termination) + " after " + std::to_string(r.solver.iterations) +
                      " iterations, cost " + Num("%.6g", r.solver.initial_cost) + " &rarr; " +
                      Num("%.6g", r.solver.final_cost));
    row("solver message", Esc(r.solver.message));
  }
  return h + "</table>\n";
}

std::string WarningsHtml(const CalibrationResult& r, const ReportOptions& options) {
  std::string h = "<h2>Warnings</h2>\n";
  if (r.warnings.empty()) {
    h += "<p>none</p>\n";
  } else {
    h += "<ul>\n";
    for (const auto& w : r.warnings) h += "<li class=\"warn\">" + Esc(w) + "</li>\n";
    h += "</ul>\n";
  }
  if (!options.limits_source.empty())
    h += "<p class=\"small\">QA limits from " + Esc(options.limits_source) + ".</p>\n";
  return h;
}

// Every check of the verdict (qa.h), and the notices on what the positions cannot see.
std::string VerdictHtml(const QaVerdict& v) {
  std::string h =
      "<h2>QA verdict</h2>\n<table><tr><th class=\"l\">check</th>"
      "<th class=\"l\">result</th><th class=\"l\">detail</th></tr>\n";
  for (const QaItem& it : v.items) {
    const bool na = it.state == QaState::kNotApplicable;
    h += "<tr><td class=\"l\">" + Esc(it.name) + "</td><td class=\"l" +
         (na                           ? "\">n/a"
          : it.state == QaState::kPass ? " pass\">pass"
                                       : " fail\">FAIL") +
         "</td><td class=\"l\">" + Esc(it.detail) + "</td></tr>\n";
  }
  h += "</table>\n";
  for (std::string n : v.notices) {
    for (size_t at = n.find(" ug"); at != std::string::npos; at = n.find(" ug", at + 1))
      n.replace(at, 3, " µg");
    h += "<p class=\"warn\">" + Esc(n) + "</p>\n";
  }
  return h;
}

// The split check's section (split_check.h): one row per split, the verdict.
std::string SplitCheckHtml(const SplitCheck& c) {
  const std::string v = c.Verdict();
  std::string h = "<h2>Split check</h2>\n<div><span class=\"banner " +
                  std::string(v == "consistent" ? "pass" : "fail") + "\">split check: " +
                  (v == "consistent"     ? "the two halves agree"
                   : v == "inconsistent" ? "INCONSISTENT: the halves disagree beyond their sigma"
                                         : "UNDETERMINED: a split could not be made") +
                  "</span></div>\n<table><tr><th class=\"l\">split</th><th class=\"l\">halves</th>"
                  "<th>positions</th><th>joint &chi;&sup2;</th><th>parameters</th><th>p</th>"
                  "<th>max |z|</th><th class=\"l\">worst</th><th class=\"l\">verdict</th></tr>\n";
  for (const SplitHalves& s : c.splits) {
    h += "<tr><td class=\"l\">" + Esc(s.kind) + "</td><td class=\"l\">" + Esc(s.description) +
         "</td><td>" + std::to_string(s.positions_a) + " / " + std::to_string(s.positions_b) +
         "</td>";
    if (!s.made) {
      h += "<td colspan=\"5\" class=\"l\">not made: " + Esc(s.problem) +
           "</td><td class=\"l fail\">not made</td></tr>\n";
      continue;
    }
    h += "<td>" + Num("%.4g", s.drift.chi2) + "</td><td>" + std::to_string(s.drift.chi2_dof) +
         "</td><td>" + Num("%.3g", s.drift.chi2_p_value) + "</td><td>" + Num("%.2f", s.max_abs_z) +
         "</td><td class=\"l\">" + (s.worst_id ? ParamName(*s.worst_id) : "&ndash;") +
         "</td><td class=\"l " + (s.consistent ? "pass\">consistent" : "fail\">INCONSISTENT") +
         "</td></tr>\n";
  }
  h += "</table>\n<div class=\"small\">Each half calibrated alone and compared as by "
       "<code>abical compare</code>; a split agrees when joint p &ge; " +
       Esc(FormatDouble(c.options.min_p_value)) + " and every |z| &le; " +
       Esc(FormatDouble(c.options.max_abs_z)) + ".</div>\n";
  return h;
}

std::string ParamList(const std::vector<ParamId>& ids) {
  std::string s;
  for (ParamId id : ids) s += (s.empty() ? "" : ", ") + std::string(ParamName(id));
  return s.empty() ? "nothing" : s;
}

// The Monte Carlo's section: per parameter the spread of the estimates
// against the sigma the fits reported, the bias, and the NEES.
std::string MonteCarloHtml(const MonteCarloSummary& mc) {
  const bool ok = mc.AllOk();
  std::string h = "<h2>Monte Carlo of the plan</h2>\n<div><span class=\"banner " +
                  std::string(ok ? "pass" : "fail") + "\">Monte Carlo: " +
                  (ok ? "the reported &sigma; match the spread of the estimates"
                      : "FAILED: the reported &sigma; or the estimates do not hold up") +
                  "</span></div>\n<p class=\"small\">" + std::to_string(mc.succeeded) + " of " +
                  std::to_string(mc.trials) + " simulated runs fitted (scheme " + Esc(mc.scheme) +
                  ", model " + Esc(mc.model) + ", seed " + std::to_string(mc.seed) +
                  "); a ratio passes within &plusmn;" + Num("%.3g", mc.sigma_ratio_tolerance) +
                  " of 1.</p>\n<table><tr><th class=\"l\">parameter</th><th>spread / reported "
                  "&sigma;</th><th>reported / predicted &sigma;</th><th>mean error / its SE</th>"
                  "<th class=\"l\">check</th></tr>\n";
  for (const MonteCarloParam& q : mc.params) {
    const bool pass = q.sigma_ok && q.bias_ok;
    h += "<tr><td class=\"l\">" + std::string(ParamName(q.id)) + "</td><td>" +
         Num("%.3f", q.ratio_empirical_reported) + "</td><td>" +
         Num("%.3f", q.ratio_reported_predicted) + "</td><td>" + Num("%.2f", q.mean_error_z) +
         "</td><td class=\"l " + (pass ? "pass\">ok" : "fail\">FAIL") + "</td></tr>\n";
  }
  h += "</table>\n<div class=\"small\">mean NEES " + Num("%.4g", mc.mean_nees) + " for " +
       std::to_string(mc.nees_dof) + " parameters, acceptance interval [" +
       Num("%.4g", mc.nees_low) + ", " + Num("%.4g", mc.nees_high) +
       "]: " + (mc.nees_ok ? "ok" : "FAIL") +
       ". The Monte Carlo checks the fit's &sigma; in the model's own world (its noise "
       "model, its truth): it does not see a model error of the real data, which the "
       "&chi;&sup2; and the split check do.</div>\n";
  return h;
}

// The result's budget; for a result without one, the budget with the policy given.
UncertaintyBudget BudgetOf(const CalibrationResult& r, const QaPolicy& policy) {
  if (!r.budget.entries.empty()) return r.budget;
  CalibrationResult copy = r;
  ComputeBudget(policy, &copy);
  return copy.budget;
}

}  // namespace

bool Report::QaPassed() const { return verdict.Passed(); }

Status CheckMonteCarloFor(const CalibrationResult& r, const MonteCarloSummary& mc,
                          const std::string& mc_source) {
  std::vector<ParamId> ids;
  for (const MonteCarloParam& q : mc.params) ids.push_back(q.id);
  std::vector<ParamId> est = r.estimated;
  std::sort(est.begin(), est.end());
  if (ids != est || (!mc.model.empty() && mc.model != r.model)) {
    return InvalidInput(mc_source + ": the Monte Carlo (model " + mc.model + ") estimated " +
                        ParamList(ids) + "; the result (model " + r.model + ") estimated " +
                        ParamList(est) + ": not the same plan");
  }
  return Status::Ok();
}

Report RenderReport(const CalibrationResult& r, const ReportOptions& options) {
  Report rep;
  // QA checks first: the verdict goes at the top.
  QaInputs qa = options.qa;
  qa.limits = options.limits;
  if (!options.limits_source.empty()) qa.limits_source = options.limits_source;
  rep.verdict = EvaluateQa(r, qa);
  if (options.split_check != nullptr) {
    const std::string v = options.split_check->Verdict();
    rep.verdict.items.push_back({"split check",
                                 options.split_check->Passed() ? QaState::kPass : QaState::kFail,
                                 "the two halves of the log: " + v});
  }
  if (options.monte_carlo != nullptr) {
    const MonteCarloSummary& mc = *options.monte_carlo;
    const Status same = CheckMonteCarloFor(r, mc, "the Monte Carlo");
    rep.verdict.items.push_back(
        {"Monte Carlo", same.ok() && mc.AllOk() ? QaState::kPass : QaState::kFail,
         same.ok() ? std::to_string(mc.succeeded) + "/" + std::to_string(mc.trials) +
                         " trials, mean NEES " + FormatDouble(mc.mean_nees) + " for " +
                         std::to_string(mc.nees_dof) +
                         (mc.AllOk() ? ": sigma and bias checks pass"
                                     : ": a sigma, bias or NEES check fails")
                   : same.message()});
  }
  rep.checks = rep.verdict.limits;
  // Plots, drawn here as SVG (no other program runs).
  std::vector<std::string> svgs;
  std::string plot_problem;
  if (r.residuals.empty()) {
    plot_problem = "the result has no residuals to plot";
  } else if (!options.plots) {
    plot_problem = "plots were not requested";
  } else {
    // The fit's default outlier threshold (robust.outlier_threshold); the
    // result file does not record the one used.
    const double threshold = RobustOptions().outlier_threshold;
    for (bool normalized : {false, true})
      svgs.push_back(svg::RenderCategoryPlot(ResidualPlot(r, normalized, threshold)));
  }
  if (!plot_problem.empty()) rep.notes.push_back("plots missing: " + plot_problem);

  rep.html =
      HeaderHtml(r, options, rep) + VerdictHtml(rep.verdict) + ParametersHtml(r, rep) +
      (options.previous != nullptr
           ? report::PreviousHtml(r, *options.previous, options.previous_source)
           : std::string()) +
      report::BudgetHtml(r, BudgetOf(r, qa.policy)) + LinearModelHtml(r) +
      report::ThermalHtml(r, options.plots) + CorrelationHtml(r) +
      ResidualsHtml(r, svgs, plot_problem) +
      TableCharacterisationHtml(r, options.plots && !r.residuals.empty()) +
      report::GravityNormHtml(r, options.gravity_local, !svgs.empty()) + DiagnosticsHtml(r) +
      report::IndependentChecksHtml(r, options.split_check != nullptr,
                                    options.monte_carlo != nullptr, options.plots) +
      (options.split_check != nullptr ? SplitCheckHtml(*options.split_check) : std::string()) +
      (options.monte_carlo != nullptr ? MonteCarloHtml(*options.monte_carlo) : std::string()) +
      WarningsHtml(r, options) + report::SignOffHtml(r) +
      "<p class=\"small\">written by abical</p>\n</body></html>\n";
  return rep;
}

}  // namespace abical
