// The noise file (YAML), its summary, its HTML report, and reading it back (allan.h).
#include <cmath>
#include <cstdio>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "abical/noise.h"
#include "util/io_util.h"
#include "util/svg_plot.h"

namespace abical {
namespace {

const char* const kAxis[3] = {"x", "y", "z"};

std::string G(double v) {
  if (!std::isfinite(v)) return ".nan";
  char b[40];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

std::string TermYaml(const NoiseTerm& t, const std::string& extra = "") {
  if (!t.present) return "{absent: true}";
  return "{value: " + G(t.value) + ", sigma: " + G(t.sigma) + extra + "}";
}

// ug from output units: 1e6 / nominal_scale.
std::string People(const NoiseTerm& t, double factor, const char* unit) {
  if (!t.present) return "absent";
  char b[96];
  std::snprintf(b, sizeof b, "%.4g +- %.2g %s", t.value * factor, t.sigma * factor, unit);
  return b;
}

std::string Html(const std::string& s) { return svg::EscapeXml(s); }

}  // namespace

std::string AllanToYaml(const AllanAnalysis& a) {
  std::ostringstream o;
  o << "abical_noise: 1\n";
  o << "source: " << QuoteYamlString(a.source) << "\n";
  o << "samples: " << a.samples << "\n";
  o << "sample_interval_s: " << G(a.sample_interval_s) << "\n";
  o << "start_s: " << G(a.start_s) << "\nend_s: " << G(a.end_s) << "\n";
  o << "# white: N (output units/sqrt(Hz), sigma_A = N/sqrt(tau)); bias_instability: B (output\n"
       "# units, floor sigma_A = 0.664 B at tau_s); random_walk: K (output units sqrt(Hz),\n"
       "# sigma_A = K sqrt(tau/3)); quantization: Q (output units s, sigma_A = sqrt(3) Q/tau)\n";
  o << "noise:\n";
  for (int k = 0; k < 3; ++k) {
    const AxisNoise& n = a.axis[k];
    o << "  " << kAxis[k] << ":\n";
    o << "    white: " << TermYaml(n.white) << "\n";
    o << "    bias_instability: "
      << TermYaml(n.bias_instability, ", tau_s: " + G(n.bias_instability_tau_s)) << "\n";
    o << "    random_walk: " << TermYaml(n.random_walk) << "\n";
    o << "    quantization: " << TermYaml(n.quantization) << "\n";
    o << "    fit: {method: gls, converged: " << (n.converged ? "true" : "false");
    if (!n.converged) o << ", reason: " << QuoteYamlString(n.fit_failure);
    o << ", chi2: " << G(n.chi2) << ", dof: " << n.dof << ", widened: " << G(n.widened)
      << ", correlation: [";
    for (int t = 0; t < 4; ++t) {
      o << (t ? ", [" : "[");
      for (int u = 0; u < 4; ++u) o << (u ? ", " : "") << G(n.correlation(t, u));
      o << "]";
    }
    o << "]}\n";
  }
  o << "allan:\n";
  for (int k = 0; k < 3; ++k) {
    o << "  " << kAxis[k] << ":\n";
    for (const auto& p : a.points) {
      o << "    - {tau_s: " << G(p.tau_s) << ", m: " << p.m << ", adev: " << G(p.adev[k])
        << ", lo: " << G(p.lo[k]) << ", hi: " << G(p.hi[k]) << ", edf: " << G(p.edf[k]) << "}\n";
    }
  }
  if (!a.warnings.empty()) {
    o << "warnings:\n";
    for (const auto& w : a.warnings) o << "  - " << QuoteYamlString(w) << "\n";
  }
  return o.str();
}

std::string FormatAllan(const AllanAnalysis& a, double nominal_scale) {
  std::ostringstream o;
  const double ug = 1e6 / nominal_scale;
  char b[200];
  std::snprintf(b, sizeof b, "%ld samples, sample interval %.6g s (%.6g Hz), %.6g-%.6g s\n",
                a.samples, a.sample_interval_s, 1.0 / a.sample_interval_s, a.start_s, a.end_s);
  o << b;
  for (int k = 0; k < 3; ++k) {
    const AxisNoise& n = a.axis[k];
    o << "axis " << kAxis[k] << ":\n";
    o << "  white (VRW)       N = " << People(n.white, ug, "ug/sqrt(Hz)") << "\n";
    std::snprintf(b, sizeof b, " at tau %.4g s", n.bias_instability_tau_s);
    o << "  bias instability  B = " << People(n.bias_instability, ug, "ug")
      << (n.bias_instability.present ? b : "") << "\n";
    o << "  rate random walk  K = " << People(n.random_walk, ug, "ug*sqrt(Hz)") << "\n";
    o << "  quantization      Q = " << People(n.quantization, ug, "ug*s") << "\n";
  }
  o << "\n      tau_s      adev_x (lo..hi)                 adev_y                  adev_z\n";
  for (const auto& p : a.points) {
    std::snprintf(b, sizeof b, "%11.5g", p.tau_s);
    o << b;
    for (int k = 0; k < 3; ++k) {
      std::snprintf(b, sizeof b, "  %.4g (%.3g..%.3g)", p.adev[k] * ug, p.lo[k] * ug, p.hi[k] * ug);
      o << b;
    }
    o << "\n";
  }
  o << "(adev in ug at nominal scale " << G(nominal_scale)
    << " output units per g; 68.3 % interval)\n";
  for (const auto& w : a.warnings) o << "warning: " << w << "\n";
  return o.str();
}

std::string AllanReportHtml(const AllanAnalysis& a, double nominal_scale) {
  std::ostringstream o;
  o << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
       "<title>abical noise: "
    << Html(a.source)
    << "</title><style>body{font-family:sans-serif;margin:2em;max-width:1100px}"
       "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 6px;"
       "text-align:right}</style></head><body>\n";
  o << "<h1>Allan deviation</h1>\n<p>" << Html(a.source) << "</p>\n";
  const char* colors[3] = {"#1f77b4", "#d62728", "#2ca02c"};
  const double ug = 1e6 / nominal_scale;
  for (int k = 0; k < 3; ++k) {
    svg::LogLogPlot plot;
    plot.title = std::string("axis ") + kAxis[k] + ": overlapping Allan deviation";
    plot.x_title = "tau (s)";
    plot.y_title = "sigma_A (ug)";
    svg::XySeries data;
    data.name = "measured, 68% interval";
    data.color = colors[k];
    svg::XySeries fit{"fitted model", "#000000", false, {}, {}, {}, {}};
    for (const auto& p : a.points) {
      data.x.push_back(p.tau_s);
      data.y.push_back(p.adev[k] * ug);
      data.lo.push_back(p.lo[k] * ug);
      data.hi.push_back(p.hi[k] * ug);
    }
    plot.series.push_back(data);
    if (!a.points.empty() && a.axis[k].any()) {
      const double lo = std::log(a.points.front().tau_s), hi = std::log(a.points.back().tau_s);
      for (int i = 0; i <= 60; ++i) {
        const double tau = std::exp(lo + (hi - lo) * i / 60.0);
        fit.x.push_back(tau);
        fit.y.push_back(std::sqrt(a.axis[k].Avar(tau)) * ug);
      }
      plot.series.push_back(fit);
    }
    o << "<h2>axis " << kAxis[k] << "</h2>\n" << svg::RenderLogLogPlot(plot) << "\n";
  }
  o << "<h2>Fitted terms</h2>\n<pre>" << Html(FormatAllan(a, nominal_scale)) << "</pre>\n";
  o << "</body></html>\n";
  return o.str();
}

namespace {

Status ReadTerm(const YAML::Node& n, const std::string& where, NoiseTerm* t, double* tau_s) {
  if (!n || n.IsNull()) return Status::Ok();
  if (!n.IsMap()) return InvalidInput(where + ": expected {value, sigma} or {absent: true}");
  if (n["absent"] && n["absent"].as<bool>()) return Status::Ok();
  if (!n["value"]) return InvalidInput(where + ": no value");
  t->value = n["value"].as<double>();
  t->sigma = n["sigma"] ? n["sigma"].as<double>() : 0.0;
  if (!std::isfinite(t->value) || t->value < 0 || !std::isfinite(t->sigma) || t->sigma < 0)
    return InvalidInput(where + ": value and sigma must be finite and >= 0");
  t->present = t->value > 0;
  if (tau_s && n["tau_s"]) *tau_s = n["tau_s"].as<double>();
  return Status::Ok();
}

}  // namespace

Expected<NoiseModel> ParseNoiseModelYaml(const std::string& text, const std::string& source) {
  NoiseModel model;
  model.source = source;
  try {
    const YAML::Node root = YAML::Load(text);
    const YAML::Node noise = root.IsMap() && root["noise"] ? root["noise"] : root;
    if (!noise.IsMap() || !noise["x"] || !noise["y"] || !noise["z"])
      return InvalidInput(source + ": expected a noise: block with x, y and z");
    for (int k = 0; k < 3; ++k) {
      const YAML::Node ax = noise[kAxis[k]];
      const std::string w = source + ": noise." + kAxis[k];
      AxisNoise& a = model.axis[k];
      Status s = ReadTerm(ax["white"], w + ".white", &a.white, nullptr);
      if (s.ok())
        s = ReadTerm(ax["bias_instability"], w + ".bias_instability", &a.bias_instability,
                     &a.bias_instability_tau_s);
      if (s.ok()) s = ReadTerm(ax["random_walk"], w + ".random_walk", &a.random_walk, nullptr);
      if (s.ok()) s = ReadTerm(ax["quantization"], w + ".quantization", &a.quantization, nullptr);
      if (!s.ok()) return s;
      if (!a.any()) return InvalidInput(w + ": no noise term present");
      // A fit that did not converge: its terms are not the estimates.
      const YAML::Node fit = ax["fit"];
      if (fit && fit.IsMap() && fit["converged"] && !fit["converged"].as<bool>()) {
        std::string why = fit["reason"] ? fit["reason"].as<std::string>() : "no reason given";
        if (why.size() > 200) why.resize(200);
        for (char& ch : why)
          if (static_cast<unsigned char>(ch) < 0x20 || static_cast<unsigned char>(ch) > 0x7e)
            ch = '?';
        return InvalidInput(w + ": the noise fit did not converge (" + why +
                            "); its terms are not estimates to use: record a longer log, or "
                            "write the terms by hand without fit.converged: false");
      }
    }
  } catch (const YAML::Exception& e) {
    return InvalidInput(source + ": " + e.what());
  }
  return model;
}

Expected<NoiseModel> LoadNoiseModelFile(const std::string& path) {
  auto text = ReadWholeFile(path);
  if (!text.ok()) return text.status();
  return ParseNoiseModelYaml(*text, path);
}

}  // namespace abical
