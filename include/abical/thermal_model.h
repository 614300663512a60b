// Temperature-dependent triad parameters (issue 9).
//
//   p(T) = p_0 + sum_{k=1..n_g} p_tk * dT^k,   dT = T - T_ref   [degC]
//
// for every triad parameter p of group g (bias, scale, mis, k2), with n_g in
// 0..3 the group's order. p_0 keeps its docs/model.md name (bias_x, mis_xy, ...);
// p_tk is named "<p_0's name>_t<k>" (bias_x_t1, scale_y_t2, mis_zx_t1) and is
// in p_0's unit per degC^k. Turntable errors do not depend on temperature.
// The evaluated parameters go through model.h's PredictOutput unchanged.
#ifndef ABICAL_THERMAL_MODEL_H_
#define ABICAL_THERMAL_MODEL_H_

#include <array>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "abical/model.h"
#include "abical/status.h"

namespace abical {

constexpr int kMaxThermalOrder = 3;
constexpr int kNumThermalGroups = 4;  // bias, scale, mis, k2 (model.h blocks 0..3)

// Polynomial order in dT of each group; 0 = constant (the isothermal model).
struct ThermalOrders {
  int bias = 0;
  int scale = 0;
  int mis = 0;
  int k2 = 0;

  int Of(Block b) const;  // 0 for the table block
  int Max() const;
  bool Any() const { return Max() > 0; }
};

// "bias:2,scale:2,mis:1" (groups left out are 0; "none" = all 0).
Expected<ThermalOrders> ParseThermalOrders(const std::string& list);
std::string FormatThermalOrders(const ThermalOrders& o);  // "bias:2,scale:2,mis:1,k2:0"

// One coefficient p_tk.
struct ThermalTerm {
  ParamId param_id = ParamId::kBiasX;  // model.h id of p_0 (a triad parameter, id < 15)
  int power = 1;                       // k, 1..3
  double value = 0.0;                  // p_0's unit per degC^k
};

std::string ThermalTermName(ParamId param_id, int power);  // "bias_x_t1"
// Parses a thermal name; nullopt for anything else (including order-0 names).
std::optional<ThermalTerm> ThermalTermFromName(const std::string& name);

// Every term the orders ask for, in canonical order: group (bias, scale, mis,
// k2), then power, then the index in the block. This is also the layout of
// the estimator's coefficient blocks: coeffs[(k - 1) * BlockSize(g) + i].
std::vector<ThermalTerm> ThermalTermsFor(const ThermalOrders& orders);

// out[i] = base[i] + sum_{k=1..order} coeffs[(k-1) size + i] dT^k, for
// double and ceres::Jet alike (the one place the polynomial is written).
template <typename T>
void ThermalPolynomial(const T* base, const T* coeffs, int size, int order, const T& dt, T* out) {
  for (int i = 0; i < size; ++i) {
    T value = base[i];
    T power = dt;
    for (int k = 1; k <= order; ++k) {
      value += coeffs[(k - 1) * size + i] * power;
      power *= dt;
    }
    out[i] = value;
  }
}

// A temperature plateau of the data: positions whose mean temperatures are
// within the plateau tolerance of their neighbours.
struct ThermalPlateau {
  double temp_c = 0.0;  // mean of its positions' mean temperatures
  int positions = 0;
  double max_drift_c = 0.0;  // largest (max - min) temperature of a position during its dwell
};

// The temperature part of a thermal calibration result.
struct ThermalCalibration {
  double t_ref_c = 0.0;
  ThermalOrders orders;
  std::vector<ThermalTerm> terms;  // the coefficients, canonical order (ThermalTermsFor)
  // Joint covariance over (the result's `estimated` parameters, then `terms`):
  // the order-0 block equals the result's cov_estimated.
  Eigen::MatrixXd cov_estimated;
  Eigen::MatrixXd cov_predicted;  // the same from the information matrix
  std::vector<ThermalPlateau> plateaus;

  bool Empty() const { return terms.empty(); }
  // The parameters at `temp_c`, p_0 taken from `base`.
  Calibration At(const Calibration& base, double temp_c) const;
  // Index of (param_id, power) in `terms`, or -1.
  int IndexOf(ParamId param_id, int power) const;
};

// The result file's `thermal:` section (empty text for an isothermal result)
// (its reader, over the already-parsed result document, is private to the
// library: src/lib/internal/thermal_yaml.h). `estimated` names the first rows of the
// joint covariance.
std::string ThermalToYaml(const ThermalCalibration& t, const std::vector<ParamId>& estimated);

// A truth for thermal simulation: docs/model.md names, thermal names and t_ref_c
// (default 25) in one flat YAML map.
struct ThermalTruth {
  Calibration base;  // p_0
  ThermalCalibration thermal;
};
Expected<ThermalTruth> ParseThermalTruthYaml(const std::string& text, const std::string& source);
Expected<ThermalTruth> LoadThermalTruthFile(const std::string& path);

}  // namespace abical

#endif  // ABICAL_THERMAL_MODEL_H_
