#include "abical/model.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <Eigen/Dense>

#include "model/thermal_result.h"
#include "model/thermal_yaml.h"
#include "util/io_util.h"
#include "util/yaml_util.h"

namespace abical {
namespace {

const char* const kGroupNames[kNumThermalGroups] = {"bias", "scale", "mis", "k2"};

int* OrderField(ThermalOrders* o, int group) {
  switch (group) {
    case 0:
      return &o->bias;
    case 1:
      return &o->scale;
    case 2:
      return &o->mis;
    default:
      return &o->k2;
  }
}

}  // namespace

int ThermalOrders::Of(Block b) const {
  switch (b) {
    case Block::kBias:
      return bias;
    case Block::kScale:
      return scale;
    case Block::kMis:
      return mis;
    case Block::kK2:
      return k2;
    default:
      return 0;
  }
}

int ThermalOrders::Max() const { return std::max({bias, scale, mis, k2}); }

Expected<ThermalOrders> ParseThermalOrders(const std::string& list) {
  ThermalOrders o;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item.empty() || item == "none") continue;
    const size_t colon = item.find(':');
    const std::string group = item.substr(0, colon);
    int g = -1;
    for (int i = 0; i < kNumThermalGroups; ++i)
      if (group == kGroupNames[i]) g = i;
    if (g < 0 || colon == std::string::npos) {
      return InvalidInput("thermal orders: bad entry '" + item +
                          "' (expected GROUP:ORDER with GROUP bias, scale, mis or k2, e.g. "
                          "bias:2,scale:2,mis:1)");
    }
    const std::string digits = item.substr(colon + 1);
    if (digits.size() != 1 || digits[0] < '0' || digits[0] > '0' + kMaxThermalOrder) {
      return InvalidInput("thermal orders: '" + item + "': the order must be 0.." +
                          std::to_string(kMaxThermalOrder));
    }
    *OrderField(&o, g) = digits[0] - '0';
  }
  return o;
}

std::string FormatThermalOrders(const ThermalOrders& o) {
  return "bias:" + std::to_string(o.bias) + ",scale:" + std::to_string(o.scale) +
         ",mis:" + std::to_string(o.mis) + ",k2:" + std::to_string(o.k2);
}

std::string ThermalTermName(ParamId param_id, int power) {
  return std::string(ParamName(param_id)) + "_t" + std::to_string(power);
}

std::optional<ThermalTerm> ThermalTermFromName(const std::string& name) {
  const size_t cut = name.rfind("_t");
  if (cut == std::string::npos || cut + 3 != name.size()) return std::nullopt;
  const char k = name[cut + 2];
  if (k < '1' || k > '0' + kMaxThermalOrder) return std::nullopt;
  auto id = ParamIdFromName(name.substr(0, cut));
  if (!id || BlockOf(*id) == Block::kTable || BlockOf(*id) == Block::kDrift) return std::nullopt;
  ThermalTerm t;
  t.param_id = *id;
  t.power = k - '0';
  return t;
}

std::vector<ThermalTerm> ThermalTermsFor(const ThermalOrders& orders) {
  std::vector<ThermalTerm> out;
  for (int g = 0; g < kNumThermalGroups; ++g) {
    const Block b = static_cast<Block>(g);
    for (int k = 1; k <= orders.Of(b); ++k)
      for (int i = 0; i < BlockSize(b); ++i) out.push_back({ParamOf(b, i), k, 0.0});
  }
  return out;
}

Calibration ThermalCalibration::At(const Calibration& base, double temp_c) const {
  const double dt = temp_c - t_ref_c;
  Calibration c = base;
  for (int g = 0; g < kNumThermalGroups; ++g) {
    const Block b = static_cast<Block>(g);
    const int n = orders.Of(b), size = BlockSize(b);
    if (n == 0) continue;
    std::vector<double> coeffs(n * size, 0.0);
    for (const ThermalTerm& t : terms) {
      if (BlockOf(t.param_id) == b && t.power <= n)
        coeffs[(t.power - 1) * size + IndexInBlock(t.param_id)] = t.value;
    }
    ThermalPolynomial(base.BlockData(b), coeffs.data(), size, n, dt, c.BlockData(b));
  }
  return c;
}

int ThermalCalibration::IndexOf(ParamId param_id, int power) const {
  for (size_t i = 0; i < terms.size(); ++i)
    if (terms[i].param_id == param_id && terms[i].power == power) return static_cast<int>(i);
  return -1;
}

namespace {

void WriteMatrix(std::ostringstream& o, const Eigen::MatrixXd& m, const std::string& indent) {
  o << "\n";
  for (int i = 0; i < m.rows(); ++i) {
    o << indent << "- [";
    for (int j = 0; j < m.cols(); ++j) o << (j ? ", " : "") << FormatDouble(m(i, j));
    o << "]\n";
  }
}

}  // namespace

std::string ThermalToYaml(const ThermalCalibration& t, const std::vector<ParamId>& estimated) {
  if (t.Empty()) return "";
  std::ostringstream o;
  const int n0 = static_cast<int>(estimated.size());
  o << "thermal:   # p(T) = p + sum_k p_tk (T - t_ref_c)^k; p_tk in p's unit per degC^k\n";
  o << "  t_ref_c: " << FormatDouble(t.t_ref_c) << "\n";
  o << "  orders: {bias: " << t.orders.bias << ", scale: " << t.orders.scale
    << ", mis: " << t.orders.mis << ", k2: " << t.orders.k2 << "}\n";
  o << "  coefficients:\n";
  for (size_t i = 0; i < t.terms.size(); ++i) {
    const int j = n0 + static_cast<int>(i);
    const double var = j < t.cov_estimated.rows() ? t.cov_estimated(j, j) : 0.0;
    o << "    " << ThermalTermName(t.terms[i].param_id, t.terms[i].power)
      << ": {value: " << FormatDouble(t.terms[i].value)
      << ", sigma: " << FormatDouble(std::sqrt(std::max(0.0, var))) << "}\n";
  }
  o << "  plateaus:\n";
  for (const ThermalPlateau& p : t.plateaus) {
    o << "    - {temp_c: " << FormatDouble(p.temp_c) << ", positions: " << p.positions
      << ", max_drift_c: " << FormatDouble(p.max_drift_c) << "}\n";
  }
  o << "  covariance:   # joint, over the parameters then the coefficients\n    names: [";
  std::vector<std::string> names;
  for (ParamId id : estimated) names.push_back(ParamName(id));
  for (const ThermalTerm& term : t.terms)
    names.push_back(ThermalTermName(term.param_id, term.power));
  for (size_t i = 0; i < names.size(); ++i) o << (i ? ", " : "") << names[i];
  o << "]\n    estimated:";
  WriteMatrix(o, t.cov_estimated, "      ");
  o << "    predicted:";
  WriteMatrix(o, t.cov_predicted, "      ");
  return o.str();
}

Status ParseThermalNode(const YAML::Node& root, const std::string& source,
                        const std::vector<ParamId>& estimated, ThermalCalibration* out) {
  *out = ThermalCalibration();
  const YAML::Node th = root.IsMap() ? root["thermal"] : YAML::Node();
  if (!th) return Status::Ok();
  try {
    if (!th.IsMap() || !th["t_ref_c"] || !th["coefficients"] || !th["coefficients"].IsMap()) {
      return InvalidInput(yaml::Where(source, th) + ": 'thermal' needs t_ref_c and coefficients");
    }
    out->t_ref_c = th["t_ref_c"].as<double>();
    for (const auto& kv : th["coefficients"]) {
      auto term = ThermalTermFromName(kv.first.Scalar());
      if (!term) {
        return InvalidInput(yaml::Where(source, kv.first) + ": unknown thermal coefficient '" +
                            kv.first.Scalar() + "' (names like bias_x_t1, scale_y_t2)");
      }
      if (!kv.second.IsMap() || !kv.second["value"]) {
        return InvalidInput(yaml::Where(source, kv.second) + ": '" + kv.first.Scalar() +
                            "' needs {value, sigma}");
      }
      term->value = kv.second["value"].as<double>();
      if (!std::isfinite(term->value)) {
        return InvalidInput(yaml::Where(source, kv.second) + ": '" + kv.first.Scalar() +
                            "' is not finite");
      }
      int* order = OrderField(&out->orders, static_cast<int>(BlockOf(term->param_id)));
      *order = std::max(*order, term->power);
      out->terms.push_back(*term);
    }
    if (const YAML::Node p = th["plateaus"]; p && p.IsSequence()) {
      for (const auto& item : p) {
        ThermalPlateau pl;
        pl.temp_c = item["temp_c"].as<double>();
        if (item["positions"]) pl.positions = item["positions"].as<int>();
        if (item["max_drift_c"]) pl.max_drift_c = item["max_drift_c"].as<double>();
        out->plateaus.push_back(pl);
      }
    }
    const int n = static_cast<int>(estimated.size() + out->terms.size());
    const YAML::Node cov = th["covariance"];
    out->cov_estimated = Eigen::MatrixXd::Zero(n, n);
    if (cov && cov.IsMap()) {
      for (const char* key : {"estimated", "predicted"}) {
        const YAML::Node m = cov[key];
        if (!m) continue;
        if (!m.IsSequence() || static_cast<int>(m.size()) != n) {
          return InvalidInput(yaml::Where(source, m) + ": thermal.covariance." + key +
                              " must have " + std::to_string(n) +
                              " rows (parameters + coefficients)");
        }
        Eigen::MatrixXd x(n, n);
        for (int i = 0; i < n; ++i) {
          if (!m[i].IsSequence() || static_cast<int>(m[i].size()) != n) {
            return InvalidInput(yaml::Where(source, m[i]) + ": thermal.covariance." + key +
                                " row " + std::to_string(i + 1) + " must have " +
                                std::to_string(n) + " numbers");
          }
          for (int j = 0; j < n; ++j) x(i, j) = m[i][j].as<double>();
        }
        if (!x.allFinite()) {
          return InvalidInput(yaml::Where(source, m) + ": thermal.covariance." + key +
                              " has a non-finite entry");
        }
        (std::string(key) == "estimated" ? out->cov_estimated : out->cov_predicted) = x;
      }
    }
  } catch (const YAML::Exception& e) {
    return InvalidInput(source + ":" + std::to_string(e.mark.line + 1) +
                        ": thermal: a value of the wrong type or shape: " + e.msg);
  }
  return Status::Ok();
}

Expected<ThermalTruth> ParseThermalTruthYaml(const std::string& text, const std::string& source) {
  auto root = yaml::Load(text, source);
  if (!root.ok()) return root.status();
  if (!root->IsMap()) {
    return InvalidInput(source + ": a truth file is a map of parameter names to values");
  }
  ThermalTruth truth;
  truth.thermal.t_ref_c = 25.0;
  std::vector<ThermalTerm> given;
  std::vector<std::string> errors;
  yaml::ForEachNumber(
      *root, source, "abical_truth",
      [&](const std::string& key, double v, const std::string& where) {
        if (key == "t_ref_c") {
          truth.thermal.t_ref_c = v;
        } else if (auto id = ParamIdFromName(key)) {
          truth.base.Set(*id, v);
        } else if (auto term = ThermalTermFromName(key)) {
          term->value = v;
          given.push_back(*term);
          int* order = OrderField(&truth.thermal.orders, static_cast<int>(BlockOf(term->param_id)));
          *order = std::max(*order, term->power);
        } else {
          errors.push_back(
              where + ": unknown parameter '" + key +
              "' (the names of docs/model.md, thermal names such as bias_x_t1, or t_ref_c)");
        }
      },
      &errors);
  for (int i = 0; i < 3; ++i) {
    if (truth.base.scale[i] == 0.0)
      errors.push_back(source + ": scale_" + "xyz"[i] + " must not be 0");
  }
  if (!errors.empty()) return InvalidInput(JoinLines(errors));
  truth.thermal.terms = ThermalTermsFor(truth.thermal.orders);
  for (const ThermalTerm& g : given)
    truth.thermal.terms[truth.thermal.IndexOf(g.param_id, g.power)].value = g.value;
  return truth;
}

Expected<ThermalTruth> LoadThermalTruthFile(const std::string& path) {
  auto text = ReadWholeFile(path);
  if (!text.ok()) return text.status();
  return ParseThermalTruthYaml(*text, path);
}

CalibrationResult AtTemperature(const CalibrationResult& r, double temp_c) {
  if (r.thermal.Empty()) return r;
  CalibrationResult out = r;
  const ThermalCalibration& th = r.thermal;
  const double dt = temp_c - th.t_ref_c;
  out.calibration = th.At(r.calibration, temp_c);
  const int n0 = static_cast<int>(r.estimated.size());
  const int m = static_cast<int>(th.terms.size());
  // dp(T)/d(p_0, p_tk): identity on p_0, dT^k on the coefficients.
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n0, n0 + m);
  a.leftCols(n0).setIdentity();
  for (int j = 0; j < m; ++j) {
    const int i = r.IndexOf(th.terms[j].param_id);
    if (i >= 0) a(i, n0 + j) = std::pow(dt, th.terms[j].power);
  }
  if (th.cov_estimated.rows() == n0 + m) out.cov_estimated = a * th.cov_estimated * a.transpose();
  if (th.cov_predicted.rows() == n0 + m) out.cov_predicted = a * th.cov_predicted * a.transpose();
  out.K = KFromCalibration(out.calibration);
  out.K_inv = out.K.inverse();
  out.model = "full";
  out.thermal = ThermalCalibration();
  return out;
}

}  // namespace abical
