#include "report/report_sections.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "abical/model.h"
#include "abical/report.h"
#include "util/io_util.h"
#include "util/stats.h"
#include "util/svg_plot.h"

namespace abical::report {

std::string Esc(const std::string& s) { return svg::EscapeXml(s); }

std::string Num(const char* fmt, double v) {
  if (!std::isfinite(v)) return "&ndash;";
  char b[64];
  std::snprintf(b, sizeof(b), fmt, v);
  return b;
}

namespace {

// The standard normal quantile by bisection on erfc (enough for a plot).
double NormalQuantile(double p) {
  double lo = -10.0, hi = 10.0;
  for (int i = 0; i < 100; ++i) {
    const double mid = 0.5 * (lo + hi);
    (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

struct XYSeries {
  std::string name, color;
  std::vector<double> x, y;
  bool line = false;  // a polyline instead of points
};

// A small x-y plot: points or lines, a legend, ticks on both axes.
std::string RenderXY(const std::string& title, const std::string& x_title,
                     const std::string& y_title, const std::vector<XYSeries>& series) {
  const double W = 520, H = 380, L = 70, R = 20, T = 34, B = 52;
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  for (const auto& s : series) {
    for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      x0 = std::min(x0, s.x[i]);
      x1 = std::max(x1, s.x[i]);
      y0 = std::min(y0, s.y[i]);
      y1 = std::max(y1, s.y[i]);
    }
  }
  std::string h =
      "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 520 380\" width=\"520\" "
      "height=\"380\" font-family=\"sans-serif\" font-size=\"12\">\n";
  h += "<text x=\"260\" y=\"20\" text-anchor=\"middle\" font-weight=\"bold\">" + Esc(title) +
       "</text>\n";
  if (!std::isfinite(x0)) return h + "<text x=\"260\" y=\"190\">no data</text></svg>\n";
  if (x1 - x0 < 1e-300) x1 = x0 + 1.0, x0 -= 1.0;
  if (y1 - y0 < 1e-300) y1 = y0 + 1.0, y0 -= 1.0;
  const svg::Ticks tx = svg::NiceTicks(x0, x1, 6), ty = svg::NiceTicks(y0, y1, 6);
  // Clamped to the frame: every coordinate written is finite and on the plot.
  auto clamp = [](double v, double lo, double hi) {
    return std::isfinite(v) ? std::min(hi, std::max(lo, v)) : lo;
  };
  auto X = [&](double v) {
    return clamp(L + (v - tx.lo_axis) / (tx.hi_axis - tx.lo_axis) * (W - L - R), L, W - R);
  };
  auto Y = [&](double v) {
    return clamp(H - B - (v - ty.lo_axis) / (ty.hi_axis - ty.lo_axis) * (H - T - B), T, H - B);
  };
  h += "<rect x=\"" + Num("%.1f", L) + "\" y=\"" + Num("%.1f", T) + "\" width=\"" +
       Num("%.1f", W - L - R) + "\" height=\"" + Num("%.1f", H - T - B) +
       "\" fill=\"none\" stroke=\"#444\"/>\n";
  for (double v : tx.at) {
    h += "<text class=\"tick\" x=\"" + Num("%.1f", X(v)) + "\" y=\"" + Num("%.1f", H - B + 16) +
         "\" text-anchor=\"middle\">" + Esc(svg::TickLabel(v, tx.step)) + "</text>\n";
  }
  for (double v : ty.at) {
    h += "<text class=\"tick\" x=\"" + Num("%.1f", L - 6) + "\" y=\"" + Num("%.1f", Y(v) + 4) +
         "\" text-anchor=\"end\">" + Esc(svg::TickLabel(v, ty.step)) + "</text>\n";
    h += "<path d=\"M" + Num("%.1f", L) + " " + Num("%.1f", Y(v)) + " L" + Num("%.1f", W - R) +
         " " + Num("%.1f", Y(v)) + "\" stroke=\"#eee\"/>\n";
  }
  h += "<text x=\"" + Num("%.1f", (L + W - R) / 2) + "\" y=\"" + Num("%.1f", H - 12) +
       "\" text-anchor=\"middle\">" + Esc(x_title) + "</text>\n";
  h += "<text transform=\"translate(16," + Num("%.1f", (T + H - B) / 2) +
       ") rotate(-90)\" text-anchor=\"middle\">" + Esc(y_title) + "</text>\n";
  double ly = T + 14;
  for (const auto& s : series) {
    // Paths only (as the other plots): a polyline, or a small circle per point.
    std::string d;
    for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      const std::string x = Num("%.1f", X(s.x[i])), y = Num("%.1f", Y(s.y[i]));
      if (s.line) {
        d += (d.empty() ? "M" : " L") + x + " " + y;
      } else {
        d += " M" + Num("%.1f", X(s.x[i]) - 3) + " " + y + " a3 3 0 1 0 6 0 a3 3 0 1 0 -6 0";
      }
    }
    if (!d.empty()) {
      h += "<path class=\"series\" d=\"" + d + "\" " +
           (s.line ? "fill=\"none\" stroke=\"" : "stroke=\"none\" fill=\"") + Esc(s.color) +
           "\"/>\n";
    }
    h += "<text x=\"" + Num("%.1f", L + 8) + "\" y=\"" + Num("%.1f", ly) + "\" fill=\"" +
         Esc(s.color) + "\">" + Esc(s.name) + "</text>\n";
    ly += 15;
  }
  return h + "</svg>\n";
}

std::string Row(const std::string& k, const std::string& v) {
  return "<tr><th class=\"l\">" + k + "</th><td class=\"l\">" + v + "</td></tr>\n";
}

}  // namespace

std::string PrettyUnit(const std::string& unit) {
  if (unit == "ug") return "µg";
  if (unit == "ug/g^2") return "µg/g²";
  return unit;
}

std::string PrintCss() {
  return "<style media=\"print\">\n"
         "@page{size:A4;margin:12mm}\n"
         "body{margin:0;max-width:none;font-size:8.5pt}\n"
         "table{font-size:7.5pt;page-break-inside:auto;max-width:100%}\n"
         "tr,.plot,svg,.signoff{page-break-inside:avoid;break-inside:avoid}\n"
         "h2{page-break-after:avoid;break-after:avoid}\n"
         ".heat td{width:auto;height:auto;font-size:6pt}\n"
         "td,th{padding:1px 3px}\n"
         "svg{max-width:100%;height:auto}\n"
         ".noprint{display:none}\n"
         "</style>\n";
}

std::string ProvenanceHtml(const CalibrationResult& r) {
  const Provenance& p = r.provenance;
  std::string h = "<h2>Unit and traceability</h2>\n";
  if (!p.present) {
    return h +
           "<p class=\"small\">This result records no traceability data (it was not written by "
           "<code>abical calibrate</code>, or by an older abical).</p>\n";
  }
  h += "<table>\n";
  const UnitInfo& u = p.unit;
  auto text = [&](const char* k, const std::string& v) {
    if (!v.empty()) h += Row(k, Esc(v));
  };
  text("serial number", u.serial);
  text("model", u.model);
  text("operator", u.operator_name);
  text("turntable", u.turntable_id);
  if (!std::isnan(u.local_gravity)) {
    h += Row("local gravity",
             Esc(FormatDouble(u.local_gravity)) + " " +
                 Esc(u.gravity_unit.empty() ? r.gravity_unit : u.gravity_unit) +
                 (u.gravity_source.empty() ? "" : " (" + Esc(u.gravity_source) + ")"));
  } else {
    text("gravity source", u.gravity_source);
  }
  if (!std::isnan(u.ambient_temp_c))
    h += Row("ambient temperature", Num("%.2f", u.ambient_temp_c) + " &deg;C");
  h += Row("abical", Esc(p.abical_version) + " (git " + Esc(p.git_hash) + ")");
  h += Row("run (UTC)", Esc(p.run_utc));
  h += Row("command line", "<code>" + Esc(p.command_line) + "</code>");
  h += "</table>\n<table><tr><th class=\"l\">input</th><th class=\"l\">file</th><th>bytes</th>"
       "<th class=\"l\">SHA-256</th></tr>\n";
  for (const InputFile& f : p.inputs) {
    h += "<tr><td class=\"l\">" + Esc(f.role) + "</td><td class=\"l\">" + Esc(f.path) +
         "</td><td>" + std::to_string(f.size) + "</td><td class=\"l\"><code>" + Esc(f.sha256) +
         "</code></td></tr>\n";
  }
  return h + "</table>\n";
}

std::string BudgetHtml(const CalibrationResult& r, const UncertaintyBudget& b) {
  std::string h = "<h2>Uncertainty budget</h2>\n";
  if (b.entries.empty()) return h + "<p>no budget in the result</p>\n";
  h += "<p class=\"small\">Standard uncertainties in people's units (GUM): type A from the fit's "
       "covariance; type B from what the lab declares (qa.table_angle_uncertainty_arcsec " +
       Esc(FormatDouble(b.table_angle_uncertainty_arcsec)) +
       "&Prime; and qa.table_step_uncertainty_ppm " +
       Esc(FormatDouble(b.table_step_uncertainty_ppm)) +
       " ppm through the alias of the turntable errors the positions do not estimate";
  std::string tables;
  for (ParamId id : b.table_errors)
    tables += (tables.empty() ? "" : ", ") + std::string(ParamName(id));
  h += tables.empty() ? "" : " (" + Esc(tables) + ")";
  h += "; qa.gravity_uncertainty_ppm " + Esc(FormatDouble(b.gravity_uncertainty_ppm)) +
       " into the scales; qa.temperature_uncertainty_c " +
       Esc(FormatDouble(b.temperature_uncertainty_c)) +
       " &deg;C through the first-order thermal coefficients). Expanded U = k u<sub>c</sub>, k = " +
       Esc(FormatDouble(b.coverage_factor)) + ".</p>\n";
  h += "<table><tr><th class=\"l\">parameter</th><th>type A</th><th>table (B)</th>"
       "<th>gravity (B)</th><th>temperature (B)</th><th>u<sub>c</sub></th><th>U (k = " +
       Esc(FormatDouble(b.coverage_factor)) + ")</th><th class=\"l\">unit</th></tr>\n";
  for (const BudgetEntry& e : b.entries) {
    const double f =
        std::abs(PeopleFactorOf(e.id, AxisScaleOf(e.id, r.calibration), r.nominal_scale));
    h += "<tr><td class=\"l\">" + std::string(ParamName(e.id)) + "</td>";
    for (double v : {e.type_a, e.table, e.gravity, e.temperature, e.combined, e.expanded})
      h += "<td>" + Num("%.3g", v * f) + "</td>";
    h += "<td class=\"l\">" + Esc(PrettyUnit(PeopleUnitOf(e.id))) + "</td></tr>\n";
  }
  return h + "</table>\n";
}

std::string SignOffHtml(const CalibrationResult& r) {
  const std::string who = r.provenance.unit.operator_name;
  const std::string date = r.provenance.present ? r.provenance.run_utc.substr(0, 10) : "";
  return "<h2>Sign-off</h2>\n<table class=\"signoff\" style=\"width:100%\">"
         "<tr><th class=\"l\" style=\"width:20%\">calibrated by</th><td class=\"l\">" +
         Esc(who) +
         "</td><th class=\"l\" style=\"width:12%\">signature</th><td style=\"width:30%\">"
         "</td></tr>\n<tr><th class=\"l\">checked by</th><td class=\"l\"></td>"
         "<th class=\"l\">signature</th><td></td></tr>\n<tr><th class=\"l\">date</th>"
         "<td class=\"l\">" +
         Esc(date) + "</td><th class=\"l\"></th><td></td></tr>\n</table>\n";
}

std::string IndependentChecksHtml(const CalibrationResult& r, bool split_check, bool monte_carlo,
                                  bool plots) {
  std::string h =
      "<h2>Which checks are independent</h2>\n<p class=\"small\">In a fit without a "
      "robust loss the estimated covariance <em>is</em> (J&#7488;&Sigma;&#8315;&sup1;J)"
      "&#8315;&sup1; at the solution, so &sigma;<sub>est</sub> and &sigma;<sub>pred"
      "</sub> agree to rounding by construction and their comparison checks nothing "
      "there. The independent checks are: &chi;&sup2; in both tails (below), the split "
      "check (" +
      std::string(split_check ? "in this report" : "not run: abical calibrate --split-check") +
      ") and a Monte Carlo of the plan (" +
      std::string(monte_carlo ? "in this report"
                              : "not given: abical montecarlo CONFIG TRUTH -o MC.yaml, then "
                                "abical report RESULT --montecarlo MC.yaml") +
      ").</p>\n<table>\n";
  if (r.fit.sigma_source != "residuals" && r.fit.dof > 0) {
    const double chi2 = r.fit.chi2_given > 0.0 ? r.fit.chi2_given : r.fit.chi2;
    const double p = Chi2SurvivalFunction(chi2, r.fit.dof);
    h += Row("&chi;&sup2; (noise model as given)",
             Num("%.5g", chi2) + " for " + std::to_string(r.fit.dof) + " dof: upper-tail p = " +
                 Num("%.3g", p) + ", lower-tail p = " + Num("%.3g", 1.0 - p));
  } else {
    h += Row("&chi;&sup2;", "not a test here: the noise was estimated from the residuals");
  }
  h +=
      "</table>\n<table><tr><th class=\"l\">parameter</th><th>&sigma;<sub>est</sub></th>"
      "<th>&sigma;<sub>pred</sub></th><th>&sigma;<sub>est</sub>/&sigma;<sub>pred</sub></th></tr>\n";
  const int n = static_cast<int>(r.estimated.size());
  for (int i = 0; i < n; ++i) {
    const double se = std::sqrt(std::max(0.0, r.cov_estimated(i, i)));
    const bool has_pred = r.cov_predicted.rows() == n;
    const double sp = has_pred ? std::sqrt(std::max(0.0, r.cov_predicted(i, i))) : NAN;
    h += "<tr><td class=\"l\">" + std::string(ParamName(r.estimated[i])) + "</td><td>" +
         Num("%.4g", se) + "</td><td>" + Num("%.4g", sp) + "</td><td>" +
         Num("%.6f", sp > 0 ? se / sp : NAN) + "</td></tr>\n";
  }
  h += "</table>\n";
  // QQ plot of the studentised residuals (every value of every position).
  std::vector<double> z;
  for (const auto& p : r.residuals) {
    const int d = p.gravity_direction ? 1 : 3;
    for (int i = 0; i < d; ++i)
      if (std::isfinite(p.normalized[i])) z.push_back(p.normalized[i]);
  }
  if (plots && z.size() >= 3) {
    std::sort(z.begin(), z.end());
    XYSeries pts{"studentised residuals", "#1f77b4", {}, z, false};
    for (size_t i = 0; i < z.size(); ++i)
      pts.x.push_back(
          NormalQuantile((static_cast<double>(i) + 0.5) / static_cast<double>(z.size())));
    const double m = std::max(std::abs(pts.x.front()), std::abs(pts.x.back()));
    XYSeries line{"y = x (normal)", "#888888", {-m, m}, {-m, m}, true};
    h += "<div class=\"plot\">" +
         RenderXY("normal probability plot of the studentised residuals", "normal quantile",
                  "studentised residual (sorted)", {pts, line}) +
         "</div>\n";
  }
  return h;
}

std::string ThermalHtml(const CalibrationResult& r, bool plots) {
  const ThermalCalibration& t = r.thermal;
  if (t.Empty()) return "";
  std::string h =
      "<h2>Thermal model</h2>\n<p>p(T) = p<sub>0</sub> + &Sigma; p<sub>k</sub> (T "
      "&minus; t<sub>ref</sub>)<sup>k</sup>, t_ref_c = " +
      Num("%.3f", t.t_ref_c) +
      " &deg;C: every order-0 value on this page is at t_ref_c.</p>\n<table><tr>"
      "<th class=\"l\">coefficient</th><th>value</th><th>1&sigma;</th>"
      "<th class=\"l\">unit</th></tr>\n";
  const int n0 = static_cast<int>(r.estimated.size());
  auto sigma_of = [&](int i) {
    return i < t.cov_estimated.rows() ? std::sqrt(std::max(0.0, t.cov_estimated(i, i))) : 0.0;
  };
  for (size_t k = 0; k < t.terms.size(); ++k) {
    const ThermalTerm& term = t.terms[k];
    h += "<tr><td class=\"l\">" + Esc(ThermalTermName(term.param_id, term.power)) + "</td><td>" +
         Num("%.6g", term.value) + "</td><td>" + Num("%.3g", sigma_of(n0 + static_cast<int>(k))) +
         "</td><td class=\"l\">" + Esc(FileUnit(term.param_id, r.output_unit)) + "/&deg;C" +
         (term.power > 1 ? "<sup>" + std::to_string(term.power) + "</sup>" : std::string()) +
         "</td></tr>\n";
  }
  h += "</table>\n";
  if (!plots || t.plateaus.empty() || t.cov_estimated.rows() < n0) return h;
  double lo = t.t_ref_c, hi = t.t_ref_c;
  for (const auto& p : t.plateaus) lo = std::min(lo, p.temp_c), hi = std::max(hi, p.temp_c);
  if (hi - lo < 1e-9) return h;
  // Each parameter with a coefficient: its change from t_ref_c in people's units, +-1 sigma.
  for (ParamId id : r.estimated) {
    std::vector<int> idx;  // joint-covariance indices of p0 and its terms
    std::vector<int> powers;
    for (size_t k = 0; k < t.terms.size(); ++k) {
      if (t.terms[k].param_id != id) continue;
      idx.push_back(n0 + static_cast<int>(k));
      powers.push_back(t.terms[k].power);
    }
    if (idx.empty()) continue;
    const double f = PeopleFactorOf(id, AxisScaleOf(id, r.calibration), r.nominal_scale);
    XYSeries mid{ParamName(id), "#d62728", {}, {}, true}, up{"+1σ", "#999999", {}, {}, true},
        dn{"−1σ", "#999999", {}, {}, true};
    for (int s = 0; s <= 40; ++s) {
      const double T = lo + (hi - lo) * s / 40.0, dt = T - t.t_ref_c;
      double v = 0.0, var = 0.0;
      std::vector<double> g(idx.size());
      for (size_t j = 0; j < idx.size(); ++j) {
        g[j] = std::pow(dt, powers[j]);
        v += t.terms[idx[j] - n0].value * g[j];
      }
      for (size_t a = 0; a < idx.size(); ++a)
        for (size_t b = 0; b < idx.size(); ++b)
          var += g[a] * g[b] * t.cov_estimated(idx[a], idx[b]);
      const double sd = std::sqrt(std::max(0.0, var));
      for (XYSeries* x : {&mid, &up, &dn}) x->x.push_back(T);
      mid.y.push_back(v * f);
      up.y.push_back((v + sd) * f);
      dn.y.push_back((v - sd) * f);
    }
    h += "<div class=\"plot\" style=\"display:inline-block\">" +
         RenderXY(std::string(ParamName(id)) + " against temperature (change from t_ref_c)",
                  "temperature [°C]", "change [" + PrettyUnit(PeopleUnitOf(id)) + "]",
                  {mid, up, dn}) +
         "</div>\n";
  }
  return h;
}

std::string GravityNormHtml(const CalibrationResult& r, double gravity_local, bool plots) {
  bool any = false;
  for (const auto& p : r.residuals) any |= p.gravity_direction.has_value();
  if (!any) return "";
  const bool assumed = !(gravity_local > 0.0) || !std::isfinite(gravity_local);
  const double g = assumed ? 1.0 : gravity_local;
  const Calibration& c = r.calibration;
  std::string h =
      "<h2>Gravity norm per still interval</h2>\n<p class=\"small\">|a| &minus; g in "
      "&micro;g of the local g = " +
      Esc(FormatDouble(g)) + " " + Esc(r.gravity_unit) +
      (assumed ? " (assumed: pass --config for gravity.local)" : "") +
      ": before calibration the reading over the nominal scale " +
      Esc(FormatDouble(r.nominal_scale)) +
      ", after it the calibrated specific force. The mean reading of each interval "
      "is the fitted model plus its residual.</p>\n";
  svg::CategoryPlot plot;
  plot.title = "|a| − g per still interval, before and after calibration";
  plot.x_title = "still interval";
  plot.y_title = "|a| − g [µg]";
  svg::Series before{"before", "#d62728", svg::Mark::kBar, {}};
  svg::Series after{"after", "#1f77b4", svg::Mark::kBar, {}};
  h += "<table><tr><th class=\"l\">interval</th><th>before [&micro;g]</th><th>after "
       "[&micro;g]</th></tr>\n";
  for (const auto& p : r.residuals) {
    if (!p.gravity_direction) continue;
    const Eigen::Vector3d f = g * *p.gravity_direction;
    const Eigen::Vector3d v =
        TriadOutput(c.bias.data(), c.scale.data(), c.mis.data(), c.k2.data(), f) + p.residual;
    const double b = (v.norm() / std::abs(r.nominal_scale) - g) / g * 1e6;
    const double a = (CorrectReading(c, v).norm() - g) / g * 1e6;
    plot.categories.push_back(p.label);
    before.y.push_back(b);
    after.y.push_back(a);
    h += "<tr><td class=\"l\">" + Esc(p.label) + "</td><td>" + Num("%+.1f", b) + "</td><td>" +
         Num("%+.1f", a) + "</td></tr>\n";
  }
  h += "</table>\n";
  plot.series = {before, after};
  if (plots) h += "<div class=\"plot\">" + svg::RenderCategoryPlot(plot) + "</div>\n";
  return h;
}

}  // namespace abical::report
