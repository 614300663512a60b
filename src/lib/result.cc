#include "abical/result.h"

#include <cctype>
#include <cmath>
#include <sstream>

#include <Eigen/Dense>
#include <yaml-cpp/yaml.h>

#include "abical/covariance.h"
#include "abical/io_util.h"
#include "thermal_yaml.h"
#include "yaml_util.h"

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

void FinishFitDiagnostics(const std::string& item, const std::string& chi2_hint,
                          CalibrationResult* r) {
  // A max with what the estimator set already (the thermal fit's joint one).
  const int p = static_cast<int>(r->cov_estimated.rows());
  if (r->cov_predicted.rows() == p) {
    for (int a = 0; a < p; ++a) {
      const double se = std::sqrt(r->cov_estimated(a, a));
      const double sp = std::sqrt(r->cov_predicted(a, a));
      if (sp > 0.0) r->sigma_rel_diff = std::max(r->sigma_rel_diff, std::abs(se / sp - 1.0));
    }
  }
  const FitInfo& f = r->fit;
  if (f.sigma_source != "residuals" && f.dof > 0 && f.p_value < 1e-3) {
    r->warnings.push_back("chi2 = " + F(f.chi2) + " for " + std::to_string(f.dof) +
                          " dof (p = " + F(f.p_value) +
                          "): the residuals exceed the noise model; " + chi2_hint);
  }
  if (r->sigma_rel_diff > 0.05) {
    r->warnings.push_back("reported and predicted sigmas differ by up to " +
                          F(std::round(r->sigma_rel_diff * 1000) / 10) +
                          "%: the noise model or the data is wrong, or a robust loss has "
                          "down-weighted some " + item + "s");
  }
  for (const auto& res : r->residuals) {
    if (res.outlier) {
      r->warnings.push_back(item + " '" + res.label + "' is an outlier: studentised residual " +
                            F(std::round(res.norm * 100) / 100) + " sigma");
    }
  }
}

int CalibrationResult::IndexOf(int id) const {
  for (size_t i = 0; i < estimated.size(); ++i)
    if (estimated[i] == id) return static_cast<int>(i);
  return -1;
}

double CalibrationResult::Sigma(int id) const {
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
  o << "parameters:   # estimated; angles in rad, bias in output units, scale in output units/g\n";
  for (size_t i = 0; i < r.estimated.size(); ++i) {
    const int id = r.estimated[i];
    o << "  " << ParamName(id) << ": {value: " << F(r.calibration.Get(id))
      << ", sigma: " << F(r.Sigma(id)) << "}\n";
  }
  o << "held:";
  if (r.held.empty()) o << " {}";
  o << "\n";
  for (int id : r.held) o << "  " << ParamName(id) << ": " << F(r.calibration.Get(id)) << "\n";
  o << "K:";
  WriteMatrix(o, r.K, "  ");
  o << "K_inv:";
  WriteMatrix(o, r.K_inv, "  ");
  const KUncertainty ku = PropagateToK(r.calibration, r.estimated, r.cov_estimated);
  o << "K_sigma:   # 1 sigma of K, first order through dK/dp";
  WriteMatrix(o, ku.K_sigma, "  ");
  o << "K_inv_sigma:   # 1 sigma of K_inv";
  WriteMatrix(o, ku.K_inv_sigma, "  ");
  o << "bias: " << Row3(Eigen::Vector3d(r.calibration.bias[0], r.calibration.bias[1],
                                        r.calibration.bias[2]))
    << "\n";
  o << "covariance:\n  names: [";
  for (size_t i = 0; i < r.estimated.size(); ++i)
    o << (i ? ", " : "") << ParamName(r.estimated[i]);
  o << "]\n  estimated:";
  WriteMatrix(o, r.cov_estimated, "    ");
  o << "  predicted:";
  WriteMatrix(o, r.cov_predicted, "    ");
  o << "  correlation:   # of estimated";
  WriteMatrix(o, CorrelationFromCovariance(r.cov_estimated), "    ");
  o << "  max_sigma_rel_diff: " << F(r.sigma_rel_diff) << "   # max |sigma_est/sigma_pred - 1|\n";
  o << ThermalToYaml(r.thermal, r.estimated);
  o << "fit:\n";
  o << "  positions: " << r.fit.positions << "\n";
  o << "  samples: " << r.fit.samples << "\n";
  o << "  dof: " << r.fit.dof << "\n";
  o << "  rms: " << Row3(r.fit.rms) << "\n";
  o << "  noise_sigma: " << Row3(r.fit.noise_sigma) << "\n";
  o << "  chi2: " << F(r.fit.chi2) << "\n";
  o << "  p_value: " << F(r.fit.p_value) << "\n";
  o << "  sigma_source: " << r.fit.sigma_source << "\n";
  o << "  misfit: {mode: " << r.fit.misfit << ", applied: " << (r.fit.misfit_applied ? "true" : "false")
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
    o << "  - {position: " << Quote(p.label) << ", tilt_deg: " << F(p.tilt_deg)
      << ", rotary_deg: " << F(p.rotary_deg) << ", samples: " << p.count
      << ", residual: " << Row3(p.residual) << ", normalized: " << Row3(p.normalized)
      << ", norm: " << F(p.norm) << ", outlier: " << (p.outlier ? "true" : "false") << "}\n";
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

// A bare word of the result file (model, fit.sigma_source, the solver's
// termination): written unquoted, so only [A-Za-z0-9_.-] reads back the same;
// empty (null) keeps `*out`.
Status ReadWord(const YAML::Node& n, const std::string& key, const std::string& source,
                std::string* out) {
  if (!n || n.IsNull()) return Status::Ok();
  const std::string w = n.as<std::string>();
  bool ok = !w.empty();
  for (char c : w) ok &= std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '-';
  if (!ok) {
    return InvalidInput(source + ":" + std::to_string(n.Mark().line + 1) + ": '" + key +
                        "' must be a word such as linear, full, scatter or CONVERGENCE");
  }
  *out = w;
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
    if (Status s = ReadWord(root["model"], "model", source, &r.model); !s.ok()) return s;
    if (root["output_unit"]) r.output_unit = root["output_unit"].as<std::string>();
    if (root["nominal_scale"]) r.nominal_scale = root["nominal_scale"].as<double>();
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
      r.calibration.Set(*id, kv.second["value"].as<double>());
      r.estimated.push_back(*id);
    }
    if (r.estimated.empty()) {
      return InvalidInput(source + ": 'parameters' lists no estimated parameter");
    }
    if (const YAML::Node held = root["held"]; held && held.IsMap()) {
      for (const auto& kv : held) {
        auto id = ParamIdFromName(kv.first.Scalar());
        if (!id) {
          return InvalidInput(source + ":" + std::to_string(kv.first.Mark().line + 1) +
                              ": unknown held parameter '" + kv.first.Scalar() + "'");
        }
        r.calibration.Set(*id, kv.second.as<double>());
        r.held.push_back(*id);
      }
    }
    if (Status t = ParseThermalNode(root, source, r.estimated, &r.thermal); !t.ok()) return t;
    const int n = static_cast<int>(r.estimated.size());
    const YAML::Node cov = root["covariance"];
    if (cov && cov.IsMap()) {
      if (const YAML::Node names = cov["names"]) {
        if (!names.IsSequence() || static_cast<int>(names.size()) != n) {
          return InvalidInput(source + ": covariance.names must list the " +
                              std::to_string(n) + " estimated parameters");
        }
        for (int i = 0; i < n; ++i) {
          if (names[i].as<std::string>() != ParamName(r.estimated[i])) {
            return InvalidInput(source + ": covariance.names[" + std::to_string(i) + "] is '" +
                                names[i].as<std::string>() + "', expected '" +
                                ParamName(r.estimated[i]) + "' (the order of 'parameters')");
          }
        }
      }
      Status s = yaml::ReadMatrix(cov["estimated"], n, n, source + ": covariance.estimated", &r.cov_estimated);
      if (!s.ok()) return s;
      if (cov["max_sigma_rel_diff"]) r.sigma_rel_diff = cov["max_sigma_rel_diff"].as<double>();
      if (cov["predicted"] && !cov["predicted"].IsNull()) {  // empty: not given
        s = yaml::ReadMatrix(cov["predicted"], n, n, source + ": covariance.predicted", &r.cov_predicted);
        if (!s.ok()) return s;
      }
    } else {
      // No covariance: use the sigmas alone.
      r.cov_estimated = Eigen::MatrixXd::Zero(n, n);
      for (int i = 0; i < n; ++i) {
        const YAML::Node sg = params[ParamName(r.estimated[i])]["sigma"];
        const double s = sg ? sg.as<double>() : 0.0;
        r.cov_estimated(i, i) = s * s;
      }
    }
    for (int i = 0; i < r.cov_estimated.rows(); ++i) {
      for (int j = 0; j < r.cov_estimated.cols(); ++j) {
        if (!std::isfinite(r.cov_estimated(i, j))) {
          return InvalidInput(source + ": covariance.estimated has a non-finite entry");
        }
      }
    }
    for (int id = 0; id < kNumParams; ++id) {
      if (!std::isfinite(r.calibration.Get(id))) {
        return InvalidInput(source + ": parameter '" + ParamName(id) + "' is not finite");
      }
    }
    r.K = KFromCalibration(r.calibration);
    if (std::abs(r.K.determinant()) < 1e-300) {
      return InvalidInput(source + ": the calibration's K matrix is singular");
    }
    r.K_inv = r.K.inverse();
    if (const YAML::Node fit = root["fit"]; fit && fit.IsMap()) {
      if (fit["positions"]) r.fit.positions = fit["positions"].as<int>();
      if (fit["samples"]) r.fit.samples = fit["samples"].as<long>();
      if (fit["dof"]) r.fit.dof = fit["dof"].as<int>();
      if (fit["chi2"]) r.fit.chi2 = fit["chi2"].as<double>();
      if (fit["p_value"]) r.fit.p_value = fit["p_value"].as<double>();
      if (Status w = ReadWord(fit["sigma_source"], "fit.sigma_source", source, &r.fit.sigma_source);
          !w.ok()) {
        return w;
      }
      if (r.fit.positions < 0 || r.fit.samples < 0) {
        return InvalidInput(source + ":" + std::to_string(fit.Mark().line + 1) +
                            ": fit.positions and fit.samples are counts: they must be >= 0");
      }
      if (const YAML::Node m = fit["misfit"]; m && m.IsMap()) {
        if (Status w = ReadWord(m["mode"], "fit.misfit.mode", source, &r.fit.misfit); !w.ok())
          return w;
        if (m["applied"]) r.fit.misfit_applied = m["applied"].as<bool>();
        if (Status w = ReadWord(m["component"], "fit.misfit.component", source,
                                &r.fit.misfit_component);
            !w.ok())
          return w;
        if (r.fit.misfit_component == "none") r.fit.misfit_component.clear();
        if (m["value"]) r.fit.misfit_value = m["value"].as<double>();
        if (m["value_sigma"]) r.fit.misfit_value_sigma = m["value_sigma"].as<double>();
        if (m["scale"]) r.fit.misfit_scale = m["scale"].as<double>();
        if (m["chi2_given"]) r.fit.chi2_given = m["chi2_given"].as<double>();
      }
      for (const char* key : {"rms", "noise_sigma"}) {
        const YAML::Node v = fit[key];
        if (v && v.IsSequence() && v.size() == 3) {
          Eigen::Vector3d x(v[0].as<double>(), v[1].as<double>(), v[2].as<double>());
          if (std::string(key) == "rms") r.fit.rms = x; else r.fit.noise_sigma = x;
        }
      }
      if (const YAML::Node s = fit["solver"]; s && s.IsMap()) {
        r.solver.used = true;
        if (Status w = ReadWord(s["termination"], "fit.solver.termination", source,
                                &r.solver.termination);
            !w.ok()) {
          return w;
        }
        if (s["message"]) r.solver.message = s["message"].as<std::string>();
        if (s["iterations"]) r.solver.iterations = s["iterations"].as<int>();
        if (s["initial_cost"]) r.solver.initial_cost = s["initial_cost"].as<double>();
        if (s["final_cost"]) r.solver.final_cost = s["final_cost"].as<double>();
      }
    }
    if (const YAML::Node res = root["residuals"]; res && res.IsSequence()) {
      for (const auto& item : res) {
        PositionResidual p;
        p.label = item["position"].as<std::string>();
        p.tilt_deg = item["tilt_deg"].as<double>();
        p.rotary_deg = item["rotary_deg"].as<double>();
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
        r.residuals.push_back(p);
      }
    }
    if (const YAML::Node w = root["warnings"]; w && w.IsSequence()) {
      for (const auto& item : w) r.warnings.push_back(item.as<std::string>());
    }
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
std::string CovarianceProblem(const Eigen::MatrixXd& m, const std::vector<int>& ids) {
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
      return std::string("gives ") + ParamName(ids[i]) + " a variance of " +
             FormatDouble(m(i, i)) + " (it must be > 0)";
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
  if (!e.empty()) return InvalidInput(JoinLines(e));
  return Status::Ok();
}

Expected<CalibrationResult> LoadResultFile(const std::string& path) {
  auto text = ReadWholeFile(path);
  if (!text.ok()) return text.status();
  return ParseResultYaml(*text, path);
}

}  // namespace abical
