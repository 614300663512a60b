// The report's turntable characterisation (report_table.h): which table
// errors the fit estimated, their values with 1 sigma, and what they mean at
// every commanded position, theta_true - theta and psi_true - psi with the
// 1 sigma that the result's covariance gives them.
#include "report/report_table.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "abical/model.h"
#include "abical/report.h"
#include "util/svg_plot.h"

namespace abical {
namespace {

std::string Fmt(const char* fmt, double v) {
  if (!std::isfinite(v)) return "&ndash;";
  char b[64];
  std::snprintf(b, sizeof(b), fmt, v);
  return b;
}

// d(angle the table reaches)/d(table error) at commanded angle x [rad], for
// the tilt (tilt_zero, tilt_scale, tilt_h1c, tilt_h1s) or the rotary axis.
double AngleGradient(ParamId id, double tilt, double rotary) {
  switch (id) {
    case pid::kTiltZero:
      return 1.0;
    case pid::kTiltScale:
      return tilt;
    case pid::kTiltH1c:
      return std::cos(tilt);
    case pid::kTiltH1s:
      return std::sin(tilt);
    case pid::kRotaryScale:
      return rotary;
    case pid::kRotaryH1c:
      return std::cos(rotary);
    case pid::kRotaryH1s:
      return std::sin(rotary);
    default:
      return 0.0;
  }
}

bool OnTiltAxis(ParamId id) {
  return id == pid::kTiltZero || id == pid::kTiltScale || id == pid::kTiltH1c ||
         id == pid::kTiltH1s;
}

// The angle error (value, 1 sigma) in rad on one axis: g . table and
// sqrt(g' C g) over the estimated table errors of that axis.
void AxisError(const CalibrationResult& r, bool tilt_axis, double tilt, double rotary,
               double* value, double* sigma) {
  std::vector<std::pair<int, double>> g;  // (index in cov_estimated, gradient)
  *value = 0.0;
  for (ParamId id : TableParams()) {
    const double d = AngleGradient(id, tilt, rotary);
    if (d == 0.0 || OnTiltAxis(id) != tilt_axis) continue;
    *value += d * r.calibration.Get(id);
    const int k = r.IndexOf(id);
    if (k >= 0 && k < r.cov_estimated.rows()) g.push_back({k, d});
  }
  double var = 0.0;
  for (const auto& [i, gi] : g)
    for (const auto& [j, gj] : g) var += gi * gj * r.cov_estimated(i, j);
  *sigma = std::sqrt(std::max(0.0, var));
}

std::string ParamTableHtml(const CalibrationResult& r) {
  std::string h =
      "<table><tr><th class=\"l\">table error</th><th>value</th><th>1&sigma;</th>"
      "<th class=\"l\">unit</th><th class=\"l\">status</th></tr>\n";
  for (ParamId id : TableParams()) {
    const bool estimated = r.IndexOf(id) >= 0;
    const PeopleValue pv = ToPeopleUnits(r, id);
    h += "<tr><td class=\"l\">" + std::string(ParamName(id)) + "</td><td>" +
         Fmt("%+.3f", pv.value) + "</td><td>" + (estimated ? Fmt("%.3f", pv.sigma) : "&ndash;") +
         "</td><td class=\"l\">" + pv.unit + "</td><td class=\"l\">" +
         (estimated ? "estimated" : "held") + "</td></tr>\n";
  }
  return h + "</table>\n";
}

svg::CategoryPlot AnglePlot(const CalibrationResult& r, bool tilt_axis) {
  svg::CategoryPlot p;
  p.title = tilt_axis ? "tilt angle error θ_true − θ at each commanded position (±1σ)"
                      : "rotary angle error ψ_true − ψ at each commanded position (±1σ)";
  p.x_title = "position (commanded θ/ψ, deg)";
  p.y_title = tilt_axis ? "θ_true − θ [arcsec]" : "ψ_true − ψ [arcsec]";
  p.height = 300;
  svg::Series s;
  s.name = tilt_axis ? "θ_true − θ" : "ψ_true − ψ";
  s.color = tilt_axis ? "#1f77b4" : "#d62728";
  s.mark = svg::Mark::kPoint;
  for (const auto& pr : r.residuals) {
    if (pr.gravity_direction) continue;
    const TableAngleError e = TableAngleErrorAt(r, pr.tilt_deg, pr.rotary_deg);
    s.y.push_back(tilt_axis ? e.tilt_arcsec : e.rotary_arcsec);
    s.err.push_back(tilt_axis ? e.tilt_sigma_arcsec : e.rotary_sigma_arcsec);
    char label[64];
    std::snprintf(label, sizeof(label), "%g/%g", pr.tilt_deg, pr.rotary_deg);
    p.categories.push_back(label);
  }
  p.series.push_back(std::move(s));
  return p;
}

}  // namespace

TableAngleError TableAngleErrorAt(const CalibrationResult& r, double tilt_deg, double rotary_deg) {
  const double t = tilt_deg * kDegToRad, q = rotary_deg * kDegToRad;
  TableAngleError e;
  AxisError(r, true, t, q, &e.tilt_arcsec, &e.tilt_sigma_arcsec);
  AxisError(r, false, t, q, &e.rotary_arcsec, &e.rotary_sigma_arcsec);
  for (double* v :
       {&e.tilt_arcsec, &e.tilt_sigma_arcsec, &e.rotary_arcsec, &e.rotary_sigma_arcsec}) {
    *v *= kRadToArcsec;
  }
  return e;
}

std::string TableCharacterisationHtml(const CalibrationResult& r, bool plots) {
  bool any = false;
  for (ParamId id : TableParams()) any |= r.IndexOf(id) >= 0;
  if (!any) return "";
  std::string h =
      "<h2>Turntable characterisation</h2>\n<div class=\"small\">The table's own errors, "
      "fitted with the sensor (docs/model.md: &theta;_true = &theta; + tilt_zero + "
      "tilt_scale&middot;&theta; + tilt_h1c&middot;cos&theta; + tilt_h1s&middot;sin&theta;, "
      "&psi;_true likewise without a zero; tilt_axis_level and rotary_nonorth tilt the axes). "
      "Properties of the table, not of the sensor.</div>\n";
  h += ParamTableHtml(r);
  std::string rows;
  for (const auto& pr : r.residuals) {
    if (pr.gravity_direction) continue;
    const TableAngleError e = TableAngleErrorAt(r, pr.tilt_deg, pr.rotary_deg);
    rows += "<tr><td class=\"l\">" + svg::EscapeXml(pr.label) + "</td><td>" +
            Fmt("%g", pr.tilt_deg) + "</td><td>" + Fmt("%g", pr.rotary_deg) + "</td><td>" +
            Fmt("%+.3f", e.tilt_arcsec) + "</td><td>" + Fmt("%.3f", e.tilt_sigma_arcsec) +
            "</td><td>" + Fmt("%+.3f", e.rotary_arcsec) + "</td><td>" +
            Fmt("%.3f", e.rotary_sigma_arcsec) + "</td></tr>\n";
  }
  if (rows.empty()) return h;
  if (plots) {
    for (bool tilt_axis : {true, false}) {
      h += "<div class=\"plot\">" + svg::RenderCategoryPlot(AnglePlot(r, tilt_axis)) + "</div>\n";
    }
  }
  h += "<table><tr><th class=\"l\">position</th><th>&theta; [deg]</th><th>&psi; [deg]</th>"
       "<th>&theta;_true &minus; &theta; [\"]</th><th>1&sigma;</th>"
       "<th>&psi;_true &minus; &psi; [\"]</th><th>1&sigma;</th></tr>\n" +
       rows + "</table>\n";
  return h;
}

}  // namespace abical
