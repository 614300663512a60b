// The full fit's output-unit normalisation: readings, options and results
// divided or multiplied by a power of two near the mean |scale| (exact).
#include "estimation/unit_scaling.h"

#include <cmath>
#include <memory>
#include <vector>

#include <Eigen/Dense>

#include "abical/noise.h"

namespace abical {
namespace estimation {

// Output-unit scaling of the full fit. Ceres' solver, its covariance (a
// relative rank tolerance over the unscaled Jacobian) and the fit's tolerances
// see bias, scale and k2 in output units next to angles in rad: at 1e9
// counts/g (or 1e-12 units/g) the Jacobian's columns differ by 1e9 and more,
// and the covariance is refused as rank-deficient. The full fit therefore runs
// on readings divided by `unit`, a power of two near the linear start's mean
// |scale|: dividing by it is exact in binary floating point, so the mapping
// back is exact too, and a sensor near 1 unit/g (unit 1) is not touched.
// Bias, scale and k2 (v = bias + scale p + k2 p^2, p in g) are in output units
// and scale by `unit`; angles and turntable errors do not; whitened residuals,
// chi2 and the solver's costs are dimensionless.
double NormalisingUnit(const Calibration& linear_start) {
  const double mean_abs_scale = (std::abs(linear_start.scale[0]) + std::abs(linear_start.scale[1]) +
                                 std::abs(linear_start.scale[2])) /
                                3.0;
  if (!(mean_abs_scale > 0.0) || !std::isfinite(mean_abs_scale)) return 1.0;
  return std::ldexp(1.0, static_cast<int>(std::lround(std::log2(mean_abs_scale))));
}

namespace {

bool InOutputUnits(ParamId id) {
  const Block b = BlockOf(id);
  return b == Block::kBias || b == Block::kScale || b == Block::kK2 || b == Block::kDrift;
}

void ScaleCovariance(double f, const std::vector<ParamId>& ids, Eigen::MatrixXd* cov) {
  if (cov->rows() != static_cast<int>(ids.size())) return;
  Eigen::VectorXd d(ids.size());
  for (size_t i = 0; i < ids.size(); ++i) d[i] = InOutputUnits(ids[i]) ? f : 1.0;
  *cov = d.asDiagonal() * *cov * d.asDiagonal();
}

}  // namespace

// Multiplies everything in output units by `f` (a power of two: exact).
void ScaleCalibration(double f, Calibration* c) {
  for (ParamId id : AllParams())
    if (InOutputUnits(id)) c->Set(id, c->Get(id) * f);
}

void ScaleResult(double f, CalibrationResult* r) {
  ScaleCalibration(f, &r->calibration);
  ScaleCovariance(f, r->estimated, &r->cov_estimated);
  ScaleCovariance(f, r->estimated, &r->cov_predicted);
  r->K = KFromCalibration(r->calibration);
  r->K_inv = r->K.inverse();
  r->fit.rms *= f;
  r->fit.noise_sigma *= f;
  for (PositionResidual& p : r->residuals) p.residual *= f;
}

Dataset ScaledDataset(const Dataset& data, double f) {
  Dataset out = data;
  for (PositionData& p : out.positions) {
    p.mean *= f;
    p.stddev *= f;
    p.mean_var *= f * f;
  }
  return out;
}

FullFitOptions ScaledOptions(const FullFitOptions& options, double f) {
  FullFitOptions out = options;
  out.noise.sigma_floor *= f;
  if (out.noise.model) {  // in output units too
    auto m = std::make_shared<NoiseModel>(*out.noise.model);
    for (AxisNoise& a : m->axis)
      for (NoiseTerm* t : {&a.quantization, &a.white, &a.bias_instability, &a.random_walk})
        t->value *= f, t->sigma *= f;
    out.noise.model = m;
  }
  for (auto& [id, v] : out.held)
    if (InOutputUnits(id)) v *= f;
  return out;
}

}  // namespace estimation
}  // namespace abical
