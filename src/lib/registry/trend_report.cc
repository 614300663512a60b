// The trend's text table (FormatTrend) and its self-contained HTML page
// (TrendReportHtml): per parameter an SVG of the history with 1 sigma error
// bars against time, the fitted trend with its 1 sigma band, and the QA
// limits. Every string from the database goes through the report's escaping.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "abical/model.h"
#include "abical/registry.h"
#include "report/report_sections.h"
#include "util/svg_plot.h"

namespace abical {
namespace {

using report::Esc;
using report::Num;

constexpr double kSecondsPerYear = 365.25 * 86400.0;

std::string Fmt(const char* fmt, double v) {
  char b[64];
  std::snprintf(b, sizeof(b), fmt, v);
  return b;
}

std::string CrossingText(const ParamTrend& p) {
  switch (p.crossing) {
    case Crossing::kNoLimit:
      return "no limit";
    case Crossing::kNotSignificant:
      return "no significant drift";
    case Crossing::kNone:
      return "not reached";
    case Crossing::kOutside:
      return "outside its " + p.crossing_limit + " now";
    case Crossing::kAhead:
      return p.crossing_limit + " on " + FormatUtcDate(p.crossing_epoch) + " +- " +
             (p.crossing_sigma_years < 0.1 ? Fmt("%.1f", p.crossing_sigma_years * 365.25) + " days"
                                           : Fmt("%.2f", p.crossing_sigma_years) + " years");
  }
  return "";
}

struct PeopleScale {
  double factor, zero;
};

PeopleScale ScaleOf(const TrendResult& t, ParamId id) {
  const double axis = AxisScaleOf(id, t.people_axes);
  return {PeopleFactorOf(id, axis, t.nominal_scale), PeopleZeroOf(id, axis, t.nominal_scale)};
}

// Maps data to the plot's pixels.
struct Frame {
  double x0, x1, y0, y1;  // data range
  double left = 80, right = 880, top = 30, bottom = 270;
  double X(double x) const { return left + (x - x0) / (x1 - x0) * (right - left); }
  double Y(double y) const { return bottom - (y - y0) / (y1 - y0) * (bottom - top); }
};

std::string P(double v) { return Fmt("%.1f", std::isfinite(v) ? std::clamp(v, -1e5, 1e5) : 0.0); }

std::string PlotAxes(const Frame& f, const svg::Ticks& xt, const svg::Ticks& yt,
                     const std::string& y_title) {
  std::string h = "<rect x=\"" + P(f.left) + "\" y=\"" + P(f.top) + "\" width=\"" +
                  P(f.right - f.left) + "\" height=\"" + P(f.bottom - f.top) +
                  "\" fill=\"none\" stroke=\"#444\"/>\n";
  for (double v : yt.at) {
    h += "<line x1=\"" + P(f.left - 4) + "\" x2=\"" + P(f.left) + "\" y1=\"" + P(f.Y(v)) +
         "\" y2=\"" + P(f.Y(v)) + "\" stroke=\"#444\"/><text x=\"" + P(f.left - 6) + "\" y=\"" +
         P(f.Y(v) + 4) + "\" text-anchor=\"end\" font-size=\"11\">" +
         Esc(svg::TickLabel(v, yt.step)) + "</text>\n";
  }
  for (double v : xt.at) {
    if (v < f.x0 || v > f.x1) continue;  // the axis is the data's range, not the ticks'
    h += "<line x1=\"" + P(f.X(v)) + "\" x2=\"" + P(f.X(v)) + "\" y1=\"" + P(f.bottom) +
         "\" y2=\"" + P(f.bottom + 4) + "\" stroke=\"#444\"/><text x=\"" + P(f.X(v)) + "\" y=\"" +
         P(f.bottom + 17) + "\" text-anchor=\"middle\" font-size=\"11\">" +
         Esc(svg::TickLabel(v, xt.step)) + "</text>\n";
  }
  h += "<text x=\"" + P((f.left + f.right) / 2) + "\" y=\"" + P(f.bottom + 34) +
       "\" text-anchor=\"middle\" font-size=\"12\">year (UTC)</text>\n";
  h += "<text x=\"14\" y=\"" + P((f.top + f.bottom) / 2) + "\" transform=\"rotate(-90 14 " +
       P((f.top + f.bottom) / 2) + ")\" text-anchor=\"middle\" font-size=\"12\">" + Esc(y_title) +
       "</text>\n";
  return h;
}

double YearOf(double epoch) { return 1970.0 + epoch / kSecondsPerYear; }

// One parameter's plot: points with error bars, trend and band, limits.
std::string ParamPlot(const TrendResult& t, const ParamTrend& p,
                      const std::vector<RegistryRecord>& history, const TrendOptions& o) {
  const PeopleScale s = ScaleOf(t, p.id);
  auto people = [&](double v) { return (v - s.zero) * s.factor; };
  std::vector<double> xs, ys, es;
  for (const RegistryRecord& r : history) {
    const RegistryParam* q = r.Find(p.id);
    if (q == nullptr) continue;
    xs.push_back(static_cast<double>(r.run_epoch));
    ys.push_back(people(q->value));
    es.push_back(std::abs(q->sigma * s.factor));
  }
  const double first = *std::min_element(xs.begin(), xs.end());
  const double span = std::max(p.latest_epoch - first, 30 * 86400.0);
  double x_end = p.latest_epoch + 0.25 * span;
  if (p.crossing == Crossing::kAhead) {
    x_end = std::max(x_end, std::min(p.crossing_epoch + p.crossing_sigma_years * kSecondsPerYear,
                                     p.latest_epoch + 5.0 * span));
  }
  const double x_start = first - 0.05 * span;
  double lo = INFINITY, hi = -INFINITY;
  for (size_t i = 0; i < ys.size(); ++i) {
    lo = std::min(lo, ys[i] - es[i]);
    hi = std::max(hi, ys[i] + es[i]);
  }
  constexpr int kSamples = 80;
  std::vector<double> tx(kSamples + 1), ty(kSamples + 1), tsig(kSamples + 1);
  for (int k = 0; k <= kSamples; ++k) {
    tx[k] = x_start + (x_end - x_start) * k / kSamples;
    ty[k] = people(p.Predict(tx[k]));
    tsig[k] = std::abs(p.PredictSigma(tx[k]) * s.factor);
    lo = std::min(lo, ty[k] - tsig[k]);
    hi = std::max(hi, ty[k] + tsig[k]);
  }
  std::vector<std::pair<double, std::string>> limits;
  const auto lim = o.limits.find(p.id);
  if (lim != o.limits.end()) {
    const double range = hi - lo;
    for (const auto& [v, name] : {std::pair<double, std::string>{lim->second.min, "min"},
                                  std::pair<double, std::string>{lim->second.max, "max"}}) {
      if (std::abs(v) > 1e299) continue;
      const double y = people(v);
      // A limit far outside the data is named, not drawn (it would flatten the plot).
      const bool crossed = p.crossing == Crossing::kAhead || p.crossing == Crossing::kOutside;
      if ((crossed && p.crossing_limit == name) || (y > lo - 2 * range && y < hi + 2 * range)) {
        limits.push_back({y, name});
        lo = std::min(lo, y);
        hi = std::max(hi, y);
      }
    }
  }
  if (!(hi > lo)) {
    lo -= 1.0;
    hi += 1.0;
  }
  const svg::Ticks yt = svg::NiceTicks(lo, hi, 6);
  const svg::Ticks xt = svg::NiceTicks(YearOf(x_start), YearOf(x_end), 8);
  Frame f{YearOf(x_start), YearOf(x_end), yt.lo_axis, yt.hi_axis};
  const PeopleValue unit_probe = PeopleValueOf(p.id, 0.0, 0.0, 1.0, 1.0);
  std::string h =
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"900\" height=\"310\" "
      "viewBox=\"0 0 900 310\" font-family=\"sans-serif\">\n";
  h += "<text x=\"480\" y=\"18\" text-anchor=\"middle\" font-weight=\"bold\">" +
       Esc(std::string(ParamName(p.id))) + "</text>\n";
  std::string band = "<polygon fill=\"#9ecae1\" fill-opacity=\"0.5\" stroke=\"none\" points=\"";
  for (int k = 0; k <= kSamples; ++k)
    band += P(f.X(YearOf(tx[k]))) + "," + P(f.Y(ty[k] + tsig[k])) + " ";
  for (int k = kSamples; k >= 0; --k)
    band += P(f.X(YearOf(tx[k]))) + "," + P(f.Y(ty[k] - tsig[k])) + " ";
  h += band + "\"/>\n<polyline fill=\"none\" stroke=\"#08519c\" stroke-width=\"1.5\" points=\"";
  for (int k = 0; k <= kSamples; ++k) h += P(f.X(YearOf(tx[k]))) + "," + P(f.Y(ty[k])) + " ";
  h += "\"/>\n";
  for (const auto& [y, name] : limits) {
    h += "<line x1=\"" + P(f.left) + "\" x2=\"" + P(f.right) + "\" y1=\"" + P(f.Y(y)) + "\" y2=\"" +
         P(f.Y(y)) + "\" stroke=\"#d62728\" stroke-dasharray=\"6 4\"/><text x=\"" + P(f.right - 4) +
         "\" y=\"" + P(f.Y(y) - 4) +
         "\" text-anchor=\"end\" font-size=\"11\" fill=\"#d62728\">QA " + Esc(name) + "</text>\n";
  }
  for (size_t i = 0; i < xs.size(); ++i) {
    const double x = f.X(YearOf(xs[i]));
    h += "<line x1=\"" + P(x) + "\" x2=\"" + P(x) + "\" y1=\"" + P(f.Y(ys[i] - es[i])) +
         "\" y2=\"" + P(f.Y(ys[i] + es[i])) + "\" stroke=\"#000\"/><circle cx=\"" + P(x) +
         "\" cy=\"" + P(f.Y(ys[i])) + "\" r=\"3\" fill=\"#000\"/>\n";
  }
  h += PlotAxes(f, xt, yt,
                std::string(ParamName(p.id)) + " (" + report::PrettyUnit(unit_probe.unit) + ")");
  return h + "</svg>\n";
}

std::string TableHtml(const TrendResult& t) {
  std::string h =
      "<table><tr><th>parameter</th><th>points</th><th>order</th><th>drift rate at the latest "
      "calibration (1&sigma;)</th><th>z</th><th>no drift: &chi;&sup2;/dof</th><th>p</th><th>fit "
      "&chi;&sup2;/dof</th><th>leaves its QA limit</th></tr>\n";
  for (const ParamTrend& p : t.params) {
    const double z = p.rate_sigma > 0 ? p.rate / p.rate_sigma : NAN;
    h += "<tr><td>" + Esc(ParamName(p.id)) + "</td><td>" + std::to_string(p.points) + "</td><td>" +
         (p.order == 2 ? "quadratic" : "linear") + "</td><td>" + Num("%+.3f", p.rate_people.value) +
         " &plusmn; " + Num("%.3f", p.rate_people.sigma) + " " +
         report::PrettyUnit(p.rate_people.unit) + "/year</td><td>" + Num("%+.1f", z) + "</td><td>" +
         Num("%.1f", p.chi2_no_drift) + "/" + std::to_string(p.dof_no_drift) + "</td><td>" +
         Num("%.3g", p.p_no_drift) + "</td><td>" + Num("%.1f", p.chi2_fit) + "/" +
         std::to_string(p.dof_fit) + "</td><td>" + Esc(CrossingText(p)) + "</td></tr>\n";
  }
  return h + "</table>\n";
}

}  // namespace

std::string FormatTrend(const TrendResult& t) {
  std::string o = "serial " + t.serial + ": " + std::to_string(t.calibrations) +
                  " calibrations, the latest on " + FormatUtcDate(t.latest_epoch) + "\n";
  char line[512];
  std::snprintf(line, sizeof(line), "%-16s %6s %5s %32s %7s %14s %9s  %s\n", "parameter", "points",
                "order", "drift rate (1 sigma)", "z", "no-drift chi2", "p", "leaves its QA limit");
  o += line;
  for (const ParamTrend& p : t.params) {
    const std::string rate = FormatPeopleNumber(p.rate_people.value) + " +- " +
                             FormatPeopleSigma(p.rate_people.sigma) + " " + p.rate_people.unit +
                             "/year";
    const std::string chi2 = Fmt("%.1f", p.chi2_no_drift) + "/" + std::to_string(p.dof_no_drift);
    std::snprintf(line, sizeof(line), "%-16s %6d %5s %32s %+7.1f %14s %9.3g  %s\n", ParamName(p.id),
                  p.points, p.order == 2 ? "quad" : "lin", rate.c_str(),
                  p.rate_sigma > 0 ? p.rate / p.rate_sigma : 0.0, chi2.c_str(), p.p_no_drift,
                  CrossingText(p).c_str());
    o += line;
  }
  o += "advice: " + t.advice + "\n";
  for (const std::string& n : t.notes) o += "note: " + n + "\n";
  return o;
}

std::string TrendReportHtml(const TrendResult& t, const std::vector<RegistryRecord>& history,
                            const TrendOptions& o) {
  std::string h =
      "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>abical trend: " +
      Esc(t.serial) +
      "</title>\n<style>body{font-family:sans-serif;margin:2em;max-width:960px}"
      "table{border-collapse:collapse;font-size:13px}td,th{border:1px solid #ccc;padding:3px "
      "6px;text-align:right}th{background:#eee}svg{display:block;margin:1em 0}</style>\n"
      "</head><body>\n<h1>Calibration trend of serial " +
      Esc(t.serial) + "</h1>\n<p>" + std::to_string(t.calibrations) +
      " calibrations; the latest on " + Esc(FormatUtcDate(t.latest_epoch)) +
      ". Each parameter's history is fitted by weighted least squares against time with each "
      "calibration's own 1&sigma; (docs/registry.md); the band is the trend's 1&sigma;.</p>\n";
  h += "<p><b>Advice:</b> " + Esc(t.advice) + "</p>\n";
  for (const std::string& n : t.notes) h += "<p>Note: " + Esc(n) + "</p>\n";
  h += TableHtml(t);
  h += "<h2>Calibrations</h2>\n<table><tr><th>id</th><th>run (UTC)</th><th>model</th><th>QA</"
       "th><th>source</th><th>SHA-256</th></tr>\n";
  for (const RegistryRecord& r : history) {
    h += "<tr><td>" + std::to_string(r.id) + "</td><td>" + Esc(r.run_utc) + "</td><td>" +
         Esc(r.model) + "</td><td>" + Esc(r.qa_summary) + "</td><td>" + Esc(r.source) +
         "</td><td>" + Esc(r.content_sha256.substr(0, 16)) + "&hellip;</td></tr>\n";
  }
  h += "</table>\n<h2>History and trend per parameter</h2>\n";
  for (const ParamTrend& p : t.params) h += ParamPlot(t, p, history, o);
  return h + "</body></html>\n";
}

}  // namespace abical
