#include "abical/result.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <sstream>

#include <yaml-cpp/yaml.h>
#include <Eigen/Dense>

#include "io/result_qa_yaml.h"
#include "model/covariance.h"
#include "model/thermal_yaml.h"
#include "util/io_util.h"
#include "util/yaml_util.h"

namespace abical {
namespace {

std::string F(double v) { return FormatDouble(v); }

// Control bytes too: a raw CR or tab inside quotes would not read back.
std::string Quote(const std::string& s) { return QuoteYamlString(s); }

void WriteMatrix(std::ostringstream& o, const Eigen::MatrixXd& m, const std::string& indent) {
  o << "\n";
  for (int i = 0; i < m.rows(); ++i) {
    o << indent << "- [";
    for (int j = 0; j < m.cols(); ++j) o << (j ? ", " : "") << F(m(i, j));
    o << "]\n";
  }
}

std::string Row3(const Eigen::Vector3d& v) {
  return "[" + F(v[0]) + ", " + F(v[1]) + ", " + F(v[2]) + "]";
}

}  // namespace

int CalibrationResult::IndexOf(ParamId id) const {
  for (size_t i = 0; i < estimated.size(); ++i)
    if (estimated[i] == id) return static_cast<int>(i);
  return -1;
}

double CalibrationResult::Sigma(ParamId id) const {
  const int i = IndexOf(id);
  if (i < 0 || i >= cov_estimated.rows()) return 0.0;
  return std::sqrt(std::max(0.0, cov_estimated(i, i)));
}

std::string ResultToYaml(const CalibrationResult& r) {
  std::ostringstream o;
  o << "abical_result: 1\n";
  o << "model: " << r.model << "\n";
  o << "output_unit: " << Quote(r.output_unit) << "\n";
  o << "nominal_scale: " << F(r.nominal_scale) << "\n";
  o << "gravity_unit: " << Quote(r.gravity_unit) << "\n";
  o << ProvenanceToYaml(r.provenance);
  o << "parameters:   # estimated; angles in rad, bias in output units, scale in output units/g\n";
  for (size_t i = 0; i < r.estimated.size(); ++i) {
    const ParamId id = r.estimated[i];
    o << "  " << ParamName(id) << ": {value: " << F(r.calibration.Get(id))
      << ", sigma: " << F(r.Sigma(id)) << "}\n";
  }
  o << "held:";
  if (r.held.empty()) o << " {}";
  o << "\n";
  for (ParamId id : r.held) o << "  " << ParamName(id) << ": " << F(r.calibration.Get(id)) << "\n";
  if (!r.held_unobservable.empty()) {
    o << "held_unobservable: [";  // held because the positions cannot observe them
    for (size_t i = 0; i < r.held_unobservable.size(); ++i)
      o << (i ? ", " : "") << ParamName(r.held_unobservable[i]);
    o << "]\n";
  }
  o << "K:";
  WriteMatrix(o, r.K, "  ");
  o << "K_inv:";
  WriteMatrix(o, r.K_inv, "  ");
  const KUncertainty ku = PropagateToK(r.calibration, r.estimated, r.cov_estimated);
  o << "K_sigma:   # 1 sigma of K, first order through dK/dp";
  WriteMatrix(o, ku.K_sigma, "  ");
  o << "K_inv_sigma:   # 1 sigma of K_inv";
  WriteMatrix(o, ku.K_inv_sigma, "  ");
  o << "bias: "
    << Row3(Eigen::Vector3d(r.calibration.bias[0], r.calibration.bias[1], r.calibration.bias[2]))
    << "\n";
  o << "covariance:\n  names: [";
  for (size_t i = 0; i < r.estimated.size(); ++i) o << (i ? ", " : "") << ParamName(r.estimated[i]);
  o << "]\n  estimated:";
  WriteMatrix(o, r.cov_estimated, "    ");
  o << "  predicted:";
  WriteMatrix(o, r.cov_predicted, "    ");
  o << "  correlation:   # of estimated";
  WriteMatrix(o, CorrelationFromCovariance(r.cov_estimated), "    ");
  o << "  max_sigma_rel_diff: " << F(r.sigma_rel_diff) << "   # max |sigma_est/sigma_pred - 1|\n";
  o << ThermalToYaml(r.thermal, r.estimated);
  if (std::isfinite(r.drift_t_ref_s)) {
    // bias(t) = bias + bias_dt (t - t_ref_s), t in the time_s column's seconds
    o << "drift: {model: bias, t_ref_s: " << F(r.drift_t_ref_s) << "}\n";
  }
  o << BudgetToYaml(r.budget);
  o << "fit:\n";
  o << "  positions: " << r.fit.positions << "\n";
  o << "  samples: " << r.fit.samples << "\n";
  o << "  dof: " << r.fit.dof << "\n";
  o << "  rms: " << Row3(r.fit.rms) << "\n";
  o << "  noise_sigma: " << Row3(r.fit.noise_sigma) << "\n";
  o << "  chi2: " << F(r.fit.chi2) << "\n";
  o << "  p_value: " << F(r.fit.p_value) << "\n";
  o << "  sigma_source: " << r.fit.sigma_source << "\n";
  if (!r.fit.noise_correlation.empty())
    o << "  noise_correlation: " << r.fit.noise_correlation << "\n";
  o << "  misfit: {mode: " << r.fit.misfit
    << ", applied: " << (r.fit.misfit_applied ? "true" : "false")
    << ", component: " << (r.fit.misfit_component.empty() ? "none" : r.fit.misfit_component)
    << ", value: " << F(r.fit.misfit_value) << ", value_sigma: " << F(r.fit.misfit_value_sigma)
    << ", scale: " << F(r.fit.misfit_scale) << ", chi2_given: " << F(r.fit.chi2_given)
    << ", correlation_ratio: " << Row3(r.fit.correlation_ratio) << "}\n";
  if (r.solver.used) {
    o << "  solver:\n";
    o << "    termination: " << r.solver.termination << "\n";
    o << "    message: " << Quote(r.solver.message) << "\n";
    o << "    iterations: " << r.solver.iterations << "\n";
    o << "    initial_cost: " << F(r.solver.initial_cost) << "\n";
    o << "    final_cost: " << F(r.solver.final_cost) << "\n";
  }
  o << "residuals:   # observed - model per position; normalized in sigma\n";
  for (const auto& p : r.residuals) {
    // A still interval of a gravity_norm fit has no commanded angles: its
    // fitted gravity direction instead.
    o << "  - {position: " << Quote(p.label);
    if (p.gravity_direction) {
      o << ", gravity_direction: " << Row3(*p.gravity_direction);
    } else {
      o << ", tilt_deg: " << F(p.tilt_deg) << ", rotary_deg: " << F(p.rotary_deg);
    }
    o << ", samples: " << p.count << ", residual: " << Row3(p.residual)
      << ", normalized: " << Row3(p.normalized) << ", norm: " << F(p.norm)
      << ", outlier: " << (p.outlier ? "true" : "false") << "}\n";
  }
  o << "outliers: [";
  bool first = true;
  for (const auto& p : r.residuals) {
    if (!p.outlier) continue;
    o << (first ? "" : ", ") << Quote(p.label);
    first = false;
  }
  o << "]\n";
  o << "warnings:";
  if (r.warnings.empty()) o << " []";
  o << "\n";
  for (const auto& w : r.warnings) o << "  - " << Quote(w) << "\n";
  return o.str();
}

namespace {

// One entry of `residuals:`: commanded angles, or (gravity_norm) the fitted
// gravity direction instead.
Status ReadResidual(const YAML::Node& item, const std::string& source, PositionResidual* out) {
  PositionResidual& p = *out;
  p.label = item["position"].as<std::string>();
  if (const YAML::Node g = item["gravity_direction"]) {
    if (!g.IsSequence() || g.size() != 3) {
      return InvalidInput(source + ":" + std::to_string(g.Mark().line + 1) +
                          ": residuals: 'gravity_direction' must be a list of 3 numbers");
    }
    p.gravity_direction = Eigen::Vector3d(g[0].as<double>(), g[1].as<double>(), g[2].as<double>());
  } else {
    p.tilt_deg = item["tilt_deg"].as<double>();
    p.rotary_deg = item["rotary_deg"].as<double>();
  }
  if (item["samples"]) p.count = item["samples"].as<long>();
  if (p.count < 0) {
    return InvalidInput(source + ":" + std::to_string(item.Mark().line + 1) +
                        ": residuals: 'samples' is a count: it must be >= 0");
  }
  for (int i = 0; i < 3; ++i) {
    p.residual[i] = item["residual"][i].as<double>();
    p.normalized[i] = item["normalized"][i].as<double>();
  }
  if (item["norm"]) p.norm = item["norm"].as<double>();
  if (item["outlier"]) p.outlier = item["outlier"].as<bool>();
  return Status::Ok();
}

// A bare word of the result file (model, fit.sigma_source, the solver's
// termination): written unquoted, so only [A-Za-z0-9_.-] reads back the same;
// empty (null) keeps `*out`.
Status ReadWord(const YAML::Node& n, const std::string& key, const std::string& source,
                std::string* out) {
  if (!n || n.IsNull()) return Status::Ok();
  const std::string w = n.as<std::string>();
  bool ok = !w.empty();
  for (char c : w)
    ok &= std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '-';
  if (!ok) {
    return InvalidInput(source + ":" + std::to_string(n.Mark().line + 1) + ": '" + key +
                        "' must be a word such as linear, full, scatter or CONVERGENCE");
  }
  *out = w;
  return Status::Ok();
}

// The sections of a result file; each may throw YAML::Exception (a value of
// the wrong type or shape), which ParseResultYaml reports.
Status ReadParameters(const YAML::Node& root, const std::string& source, CalibrationResult* r) {
  const YAML::Node params = root["parameters"];
  if (!params || !params.IsMap()) {
    return InvalidInput(source + ": missing 'parameters' map");
  }
  for (const auto& kv : params) {
    auto id = ParamIdFromName(kv.first.Scalar());
    if (!id) {
      return InvalidInput(source + ":" + std::to_string(kv.first.Mark().line + 1) +
                          ": unknown parameter '" + kv.first.Scalar() + "'");
    }
    if (!kv.second.IsMap() || !kv.second["value"]) {
      return InvalidInput(source + ":" + std::to_string(kv.second.Mark().line + 1) +
                          ": parameter '" + kv.first.Scalar() + "' needs {value, sigma}");
    }
    r->calibration.Set(*id, kv.second["value"].as<double>());
    r->estimated.push_back(*id);
  }
  if (r->estimated.empty()) {
    return InvalidInput(source + ": 'parameters' lists no estimated parameter");
  }
  if (const YAML::Node held = root["held"]; held && held.IsMap()) {
    for (const auto& kv : held) {
      auto id = ParamIdFromName(kv.first.Scalar());
      if (!id) {
        return InvalidInput(source + ":" + std::to_string(kv.first.Mark().line + 1) +
                            ": unknown held parameter '" + kv.first.Scalar() + "'");
      }
      r->calibration.Set(*id, kv.second.as<double>());
      r->held.push_back(*id);
    }
  }
  return Status::Ok();
}

Status ReadCovariance(const YAML::Node& root, const std::string& source, CalibrationResult* r) {
  const int n = static_cast<int>(r->estimated.size());
  const YAML::Node cov = root["covariance"];
  if (cov && cov.IsMap()) {
    if (const YAML::Node names = cov["names"]) {
      if (!names.IsSequence() || static_cast<int>(names.size()) != n) {
        return InvalidInput(source + ": covariance.names must list the " + std::to_string(n) +
                            " estimated parameters");
      }
      for (int i = 0; i < n; ++i) {
        if (names[i].as<std::string>() != ParamName(r->estimated[i])) {
          return InvalidInput(source + ": covariance.names[" + std::to_string(i) + "] is '" +
                              names[i].as<std::string>() + "', expected '" +
                              ParamName(r->estimated[i]) + "' (the order of 'parameters')");
        }
      }
    }
    Status s = yaml::ReadMatrix(cov["estimated"], n, n, source + ": covariance.estimated",
                                &r->cov_estimated);
    if (!s.ok()) return s;
    if (cov["max_sigma_rel_diff"]) r->sigma_rel_diff = cov["max_sigma_rel_diff"].as<double>();
    if (cov["predicted"] && !cov["predicted"].IsNull()) {  // empty: not given
      s = yaml::ReadMatrix(cov["predicted"], n, n, source + ": covariance.predicted",
                           &r->cov_predicted);
      if (!s.ok()) return s;
    }
  } else {
    // No covariance: use the sigmas alone.
    const YAML::Node params = root["parameters"];
    r->cov_estimated = Eigen::MatrixXd::Zero(n, n);
    for (int i = 0; i < n; ++i) {
      const YAML::Node sg = params[ParamName(r->estimated[i])]["sigma"];
      const double s = sg ? sg.as<double>() : 0.0;
      r->cov_estimated(i, i) = s * s;
    }
  }
  for (int i = 0; i < r->cov_estimated.rows(); ++i) {
    for (int j = 0; j < r->cov_estimated.cols(); ++j) {
      if (!std::isfinite(r->cov_estimated(i, j))) {
        return InvalidInput(source + ": covariance.estimated has a non-finite entry");
      }
    }
  }
  return Status::Ok();
}

// Finite parameters and an invertible K; fills K and K_inv.
Status CheckCalibration(const std::string& source, CalibrationResult* r) {
  for (ParamId id : AllParams()) {
    if (!std::isfinite(r->calibration.Get(id))) {
      return InvalidInput(source + ": parameter '" + ParamName(id) + "' is not finite");
    }
  }
  r->K = KFromCalibration(r->calibration);
  if (std::abs(r->K.determinant()) < 1e-300) {
    return InvalidInput(source + ": the calibration's K matrix is singular");
  }
  r->K_inv = r->K.inverse();
  return Status::Ok();
}

// How far a written K, K_inv or bias may be from the one its parameters give:
// the file's 17 digits round-trip exactly, 1e-9 of the block's largest entry
// leaves room for a result written by hand with fewer digits, not for an edit.
constexpr double kDerivedRelTol = 1e-9;

// "" when `written` is `derived` up to rounding; else what differs.
std::string DerivedMismatch(const Eigen::MatrixXd& written, const Eigen::MatrixXd& derived) {
  if (!written.allFinite()) return "has a non-finite entry";
  const double scale = std::max(derived.cwiseAbs().maxCoeff(), 1e-300);
  Eigen::Index i = 0, j = 0;
  const double diff = (written - derived).cwiseAbs().maxCoeff(&i, &j);
  if (!(diff > kDerivedRelTol * scale)) return "";
  return "entry (" + std::to_string(i + 1) + "," + std::to_string(j + 1) + ") is " +
         FormatDouble(written(i, j)) + ", but the parameters give " + FormatDouble(derived(i, j));
}

// The blocks derived from the parameters, as written (K, K_inv, bias: what
// other tools and the Python module read): each must be what the parameters
// give, or the file was edited in one place and not the other. A block left
// out is not checked (the reader derives it).
Status CheckDerivedBlocks(const YAML::Node& root, const std::string& source,
                          const CalibrationResult& r) {
  const Eigen::Vector3d bias(r.calibration.bias[0], r.calibration.bias[1], r.calibration.bias[2]);
  const std::pair<const char*, Eigen::MatrixXd> blocks[] = {
      {"K", r.K}, {"K_inv", r.K_inv}, {"bias", bias.transpose()}};
  for (const auto& [name, derived] : blocks) {
    const YAML::Node n = root[name];
    if (!n) continue;
    Eigen::MatrixXd written;
    const std::string what = source + ":" + std::to_string(n.Mark().line + 1) + ": " + name;
    Status s = derived.rows() == 1 && n.IsSequence() && n.size() == 3 && !n[0].IsSequence()
                   ? Status::Ok()
                   : yaml::ReadMatrix(n, static_cast<int>(derived.rows()),
                                      static_cast<int>(derived.cols()), what, &written);
    if (!s.ok()) return s;
    if (derived.rows() == 1) {
      written.resize(1, 3);
      for (int j = 0; j < 3; ++j) written(0, j) = n[j].as<double>();
    }
    if (std::string m = DerivedMismatch(written, derived); !m.empty()) {
      return InvalidInput(what + " does not match the parameters: " + m +
                          " (edit the parameters, and write the file again with abical; "
                          "K, K_inv and bias follow from them)");
    }
  }
  return Status::Ok();
}

Status ReadSolver(const YAML::Node& s, const std::string& source, SolverInfo* solver) {
  solver->used = true;
  if (Status w = ReadWord(s["termination"], "fit.solver.termination", source, &solver->termination);
      !w.ok()) {
    return w;
  }
  if (s["message"]) solver->message = s["message"].as<std::string>();
  if (s["iterations"]) solver->iterations = s["iterations"].as<int>();
  if (s["initial_cost"]) solver->initial_cost = s["initial_cost"].as<double>();
  if (s["final_cost"]) solver->final_cost = s["final_cost"].as<double>();
  return Status::Ok();
}

// fit.misfit: what the fit did about chi2 (noise.misfit).
Status ReadMisfit(const YAML::Node& m, const std::string& source, FitInfo* fit) {
  if (Status w = ReadWord(m["mode"], "fit.misfit.mode", source, &fit->misfit); !w.ok()) return w;
  if (m["applied"]) fit->misfit_applied = m["applied"].as<bool>();
  if (Status w = ReadWord(m["component"], "fit.misfit.component", source, &fit->misfit_component);
      !w.ok()) {
    return w;
  }
  if (fit->misfit_component == "none") fit->misfit_component.clear();
  if (m["value"]) fit->misfit_value = m["value"].as<double>();
  if (m["value_sigma"]) fit->misfit_value_sigma = m["value_sigma"].as<double>();
  if (m["scale"]) fit->misfit_scale = m["scale"].as<double>();
  if (m["chi2_given"]) fit->chi2_given = m["chi2_given"].as<double>();
  return Status::Ok();
}

Status ReadFit(const YAML::Node& fit, const std::string& source, CalibrationResult* r) {
  if (fit["positions"]) r->fit.positions = fit["positions"].as<int>();
  if (fit["samples"]) r->fit.samples = fit["samples"].as<long>();
  if (fit["dof"]) r->fit.dof = fit["dof"].as<int>();
  if (fit["chi2"]) r->fit.chi2 = fit["chi2"].as<double>();
  if (fit["p_value"]) r->fit.p_value = fit["p_value"].as<double>();
  if (Status w = ReadWord(fit["sigma_source"], "fit.sigma_source", source, &r->fit.sigma_source);
      !w.ok()) {
    return w;
  }
  if (Status w = ReadWord(fit["noise_correlation"], "fit.noise_correlation", source,
                          &r->fit.noise_correlation);
      !w.ok()) {
    return w;
  }
  if (!r->fit.noise_correlation.empty() && r->fit.noise_correlation != "full" &&
      r->fit.noise_correlation != "diagonal") {
    return InvalidInput(source + ":" + std::to_string(fit["noise_correlation"].Mark().line + 1) +
                        ": fit.noise_correlation must be full or diagonal");
  }
  if (r->fit.positions < 0 || r->fit.samples < 0) {
    return InvalidInput(source + ":" + std::to_string(fit.Mark().line + 1) +
                        ": fit.positions and fit.samples are counts: they must be >= 0");
  }
  for (const char* key : {"rms", "noise_sigma"}) {
    const YAML::Node v = fit[key];
    if (v && v.IsSequence() && v.size() == 3) {
      Eigen::Vector3d x(v[0].as<double>(), v[1].as<double>(), v[2].as<double>());
      if (std::string(key) == "rms")
        r->fit.rms = x;
      else
        r->fit.noise_sigma = x;
    }
  }
  if (const YAML::Node m = fit["misfit"]; m && m.IsMap()) {
    if (Status w = ReadMisfit(m, source, &r->fit); !w.ok()) return w;
  }
  if (const YAML::Node s = fit["solver"]; s && s.IsMap()) return ReadSolver(s, source, &r->solver);
  return Status::Ok();
}

Status ReadResiduals(const YAML::Node& res, const std::string& source,
                     std::vector<PositionResidual>* out) {
  for (const auto& item : res) {
    PositionResidual p;
    if (Status st = ReadResidual(item, source, &p); !st.ok()) return st;
    out->push_back(p);
  }
  return Status::Ok();
}

// held_unobservable: names among `held`. An older file without the key: the
// warnings the fit wrote for each ("... -> held at V").
Status ReadHeldUnobservable(const YAML::Node& root, const std::string& source,
                            CalibrationResult* r) {
  auto is_held = [&](ParamId id) {
    return std::find(r->held.begin(), r->held.end(), id) != r->held.end();
  };
  if (const YAML::Node h = root["held_unobservable"]) {
    if (!h.IsSequence()) return InvalidInput(source + ": 'held_unobservable' must be a list");
    for (const YAML::Node& n : h) {
      auto id = ParamIdFromName(n.as<std::string>());
      if (!id || !is_held(*id)) {
        return InvalidInput(source + ":" + std::to_string(n.Mark().line + 1) +
                            ": held_unobservable: '" + n.as<std::string>() +
                            "' is not a held parameter");
      }
      r->held_unobservable.push_back(*id);
    }
    return Status::Ok();
  }
  if (const YAML::Node w = root["warnings"]; w && w.IsSequence()) {
    for (const auto& item : w) {
      const std::string text = item.as<std::string>();
      if (text.find(" -> held at ") == std::string::npos) continue;
      for (ParamId id : r->held) {
        if (text.rfind(std::string(ParamName(id)) + " ", 0) == 0) {
          if (std::find(r->held_unobservable.begin(), r->held_unobservable.end(), id) ==
              r->held_unobservable.end())
            r->held_unobservable.push_back(id);
        }
      }
    }
  }
  return Status::Ok();
}

// drift: {model: bias, t_ref_s: T}: the reference time of the estimated
// bias_x_dt.. (a finite number of seconds).
Status ReadDrift(const YAML::Node& root, const std::string& source, CalibrationResult* r) {
  const YAML::Node d = root["drift"];
  if (!d) return Status::Ok();
  const YAML::Node t = d.IsMap() ? d["t_ref_s"] : YAML::Node();
  double v = NAN;
  if (t && t.IsScalar()) v = t.as<double>();
  if (!std::isfinite(v)) {
    return InvalidInput(source + ":" + std::to_string(d.Mark().line + 1) +
                        ": 'drift' must be a map with a finite t_ref_s (seconds)");
  }
  r->drift_t_ref_s = v;
  return Status::Ok();
}

// Every section in file order; the first problem wins.
Status ReadResultSections(const YAML::Node& root, const std::string& source, CalibrationResult* r) {
  if (Status s = ReadWord(root["model"], "model", source, &r->model); !s.ok()) return s;
  if (root["output_unit"]) r->output_unit = root["output_unit"].as<std::string>();
  if (root["nominal_scale"]) r->nominal_scale = root["nominal_scale"].as<double>();
  if (root["gravity_unit"]) r->gravity_unit = root["gravity_unit"].as<std::string>();
  if (r->gravity_unit != "g" && r->gravity_unit != "m/s2") {
    return InvalidInput(source + ": gravity_unit must be g or m/s2, not '" + r->gravity_unit + "'");
  }
  if (Status s = ReadProvenance(root, source, &r->provenance); !s.ok()) return s;
  if (Status s = ReadParameters(root, source, r); !s.ok()) return s;
  if (Status s = ReadHeldUnobservable(root, source, r); !s.ok()) return s;
  if (Status s = ReadBudget(root, source, r->estimated, &r->budget); !s.ok()) return s;
  if (Status t = ParseThermalNode(root, source, r->estimated, &r->thermal); !t.ok()) return t;
  if (Status s = ReadDrift(root, source, r); !s.ok()) return s;
  if (Status s = ReadCovariance(root, source, r); !s.ok()) return s;
  if (Status s = CheckCalibration(source, r); !s.ok()) return s;
  if (Status s = CheckDerivedBlocks(root, source, *r); !s.ok()) return s;
  if (const YAML::Node fit = root["fit"]; fit && fit.IsMap()) {
    if (Status s = ReadFit(fit, source, r); !s.ok()) return s;
  }
  if (const YAML::Node res = root["residuals"]; res && res.IsSequence()) {
    if (Status s = ReadResiduals(res, source, &r->residuals); !s.ok()) return s;
  }
  if (const YAML::Node w = root["warnings"]; w && w.IsSequence()) {
    for (const auto& item : w) r->warnings.push_back(item.as<std::string>());
  }
  return Status::Ok();
}

}  // namespace

Expected<CalibrationResult> ParseResultYaml(const std::string& text, const std::string& source) {
  auto doc = yaml::Load(text, source);
  if (!doc.ok()) return doc.status();
  const YAML::Node& root = *doc;
  if (!root.IsMap() || !root["abical_result"]) {
    return InvalidInput(source + ": not an abical result file (no 'abical_result' key)");
  }
  CalibrationResult r;
  try {
    if (Status s = ReadResultSections(root, source, &r); !s.ok()) return s;
  } catch (const YAML::Exception& e) {
    return InvalidInput(source + ":" + std::to_string(e.mark.line + 1) +
                        ": a value of the wrong type or shape: " + e.msg);
  }
  if (Status v = ValidateResult(r, source); !v.ok()) return v;
  return r;
}

namespace {

// "" when `m` (n x n) is a finite, symmetric, positive semi-definite matrix
// whose diagonal is > 0; else what is wrong with it.
std::string CovarianceProblem(const Eigen::MatrixXd& m, const std::vector<ParamId>& ids) {
  const int n = static_cast<int>(ids.size());
  if (m.rows() != n || m.cols() != n) {
    return "is " + std::to_string(m.rows()) + " x " + std::to_string(m.cols()) + ", expected " +
           std::to_string(n) + " x " + std::to_string(n) + " (the estimated parameters)";
  }
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      if (!std::isfinite(m(i, j))) return "has a non-finite entry";
    }
  }
  for (int i = 0; i < n; ++i) {
    if (!(m(i, i) > 0.0)) {
      return std::string("gives ") + ParamName(ids[i]) + " a variance of " + FormatDouble(m(i, i)) +
             " (it must be > 0)";
    }
  }
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      const double tol = 1e-8 * std::sqrt(m(i, i) * m(j, j));
      if (std::abs(m(i, j) - m(j, i)) > tol) {
        return std::string("is not symmetric (") + ParamName(ids[i]) + "/" + ParamName(ids[j]) +
               ": " + FormatDouble(m(i, j)) + " against " + FormatDouble(m(j, i)) + ")";
      }
      if (std::abs(m(i, j)) > (1.0 + 1e-9) * std::sqrt(m(i, i) * m(j, j))) {
        return std::string("is not positive semi-definite (the covariance of ") +
               ParamName(ids[i]) + " and " + ParamName(ids[j]) +
               " exceeds the product of their sigmas)";
      }
    }
  }
  // Correlation form, so that the test is free of the parameters' units.
  const Eigen::VectorXd d = m.diagonal().cwiseSqrt().cwiseInverse();
  const Eigen::MatrixXd corr = d.asDiagonal() * (0.5 * (m + m.transpose())) * d.asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(corr, Eigen::EigenvaluesOnly);
  if (es.info() != Eigen::Success || es.eigenvalues().minCoeff() < -1e-9 * n) {
    return "is not positive semi-definite (smallest eigenvalue of its correlation matrix " +
           FormatDouble(es.eigenvalues().minCoeff()) + ")";
  }
  return "";
}

}  // namespace

Status ValidateResult(const CalibrationResult& r, const std::string& source) {
  std::vector<std::string> e;
  if (!std::isfinite(r.nominal_scale) || r.nominal_scale == 0.0) {
    e.push_back(source + ": nominal_scale must be a finite non-zero number, not " +
                FormatDouble(r.nominal_scale));
  }
  if (!std::isfinite(r.fit.chi2) || r.fit.chi2 < 0.0) {
    e.push_back(source + ": fit.chi2 must be a finite number >= 0, not " +
                FormatDouble(r.fit.chi2));
  }
  if (!(r.fit.p_value >= 0.0 && r.fit.p_value <= 1.0)) {
    e.push_back(source + ": fit.p_value must be in [0, 1], not " + FormatDouble(r.fit.p_value));
  }
  if (r.fit.dof < 0) e.push_back(source + ": fit.dof must be >= 0");
  if (!std::isfinite(r.sigma_rel_diff) || r.sigma_rel_diff < 0.0) {
    e.push_back(source + ": covariance.max_sigma_rel_diff must be a finite number >= 0");
  }
  // K and K_inv as the parameters give them (a reader derives them; a result
  // built in memory must hold the same).
  const Eigen::Matrix3d k = KFromCalibration(r.calibration);
  if (std::string m = DerivedMismatch(r.K, k); !m.empty()) {
    e.push_back(source + ": K does not match the parameters: " + m);
  } else if (std::string mi = DerivedMismatch(r.K_inv, k.inverse()); !mi.empty()) {
    e.push_back(source + ": K_inv does not match the parameters: " + mi);
  }
  if (std::string p = CovarianceProblem(r.cov_estimated, r.estimated); !p.empty()) {
    e.push_back(source + ": covariance.estimated " + p);
  }
  if (r.cov_predicted.size() > 0) {
    if (std::string p = CovarianceProblem(r.cov_predicted, r.estimated); !p.empty()) {
      e.push_back(source + ": covariance.predicted " + p);
    }
  }
  for (const auto& res : r.residuals) {
    if (!res.residual.allFinite() || !res.normalized.allFinite() || !std::isfinite(res.norm) ||
        res.norm < 0.0) {
      e.push_back(source + ": residuals: position '" + res.label +
                  "' has a non-finite residual or a negative norm");
      break;
    }
  }
  // A unit vector (as written, to round-trip digits; 1e-6 leaves room for a hand edit).
  constexpr double kUnitTol = 1e-6;
  for (const auto& res : r.residuals) {
    if (res.gravity_direction && (!res.gravity_direction->allFinite() ||
                                  std::abs(res.gravity_direction->norm() - 1.0) > kUnitTol)) {
      e.push_back(source + ": residuals: position '" + res.label +
                  "' has a gravity_direction that is not a unit vector");
      break;
    }
  }
  if (!e.empty()) return InvalidInput(JoinLines(e));
  return Status::Ok();
}

Expected<CalibrationResult> LoadResultFile(const std::string& path) {
  auto text = ReadWholeFile(path);
  if (!text.ok()) return text.status();
  return ParseResultYaml(*text, path);
}

}  // namespace abical
