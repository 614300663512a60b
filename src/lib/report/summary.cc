#include "abical/report.h"

#include <cmath>
#include <cstdio>

#include "abical/qa.h"

namespace abical {

PeopleValue ToPeopleUnits(const CalibrationResult& r, ParamId id) {
  return PeopleValueOf(id, r.calibration.Get(id), r.Sigma(id), AxisScaleOf(id, r.calibration),
                       r.nominal_scale);
}

PeopleValue ToPeopleUnitsAt(const CalibrationResult& r, ParamId id, double value) {
  Calibration c = r.calibration;
  c.Set(id, value);
  return PeopleValueOf(id, value, 0.0, AxisScaleOf(id, c), r.nominal_scale);
}

std::string FormatDirection(const Eigen::Vector3d& d) {
  char b[96];
  std::snprintf(b, sizeof(b), "(%+.5f, %+.5f, %+.5f)", d[0], d[1], d[2]);
  return b;
}

namespace {

// One row per parameter: file value, sigma and unit, then people's value,
// sigma and unit; held parameters without sigma.
std::string ParameterTable(const CalibrationResult& r) {
  std::string o;
  char line[256];
  std::snprintf(line, sizeof(line), "%-16s %16s %12s   %14s %12s\n", "parameter", "value",
                "1 sigma", "for people", "1 sigma");
  o += line;
  for (ParamId id : r.estimated) {
    const PeopleValue p = ToPeopleUnits(r, id);
    const std::string unit = FileUnit(id, r.output_unit);
    std::snprintf(line, sizeof(line), "%-16s %16.9g %12.3g %-6s %12s %10s %s\n", ParamName(id),
                  r.calibration.Get(id), r.Sigma(id), unit.c_str(),
                  FormatPeopleNumber(p.value).c_str(), FormatPeopleSigma(p.sigma).c_str(), p.unit);
    o += line;
  }
  for (ParamId id : r.held) {
    std::snprintf(line, sizeof(line), "%-16s %16.9g %12s (held)\n", ParamName(id),
                  r.calibration.Get(id), "-");
    o += line;
  }
  return o;
}

// The still intervals of a gravity_norm fit: no commanded angles, so the
// direction the fitted calibration gives each interval's mean.
std::string DirectionTable(const CalibrationResult& r) {
  bool any = false;
  for (const auto& p : r.residuals) any |= p.gravity_direction.has_value();
  if (!any) return "";
  std::string o = "fitted gravity direction per still interval (body frame, f/|f|):\n";
  char line[256];
  for (const auto& p : r.residuals) {
    if (!p.gravity_direction) continue;
    std::snprintf(line, sizeof(line), "  %-8s %s  %ld samples, norm %.2f%s\n", p.label.c_str(),
                  FormatDirection(*p.gravity_direction).c_str(), p.count, p.norm,
                  p.outlier ? " (outlier)" : "");
    o += line;
  }
  return o;
}

// The thermal coefficients with sigma (the order-0 values above are at t_ref_c).
std::string ThermalTable(const CalibrationResult& r) {
  if (r.thermal.Empty()) return "";
  std::string o;
  char line[256];
  std::snprintf(line, sizeof(line),
                "thermal coefficients (p(T) = p0 + sum p_k (T - t_ref)^k, t_ref_c = %.3f degC; "
                "the values above are at t_ref_c):\n",
                r.thermal.t_ref_c);
  o += line;
  const int n0 = static_cast<int>(r.estimated.size());
  for (size_t k = 0; k < r.thermal.terms.size(); ++k) {
    const ThermalTerm& t = r.thermal.terms[k];
    const int i = n0 + static_cast<int>(k);
    const double sigma = i < r.thermal.cov_estimated.rows()
                             ? std::sqrt(std::max(0.0, r.thermal.cov_estimated(i, i)))
                             : 0.0;
    const std::string unit =
        FileUnit(t.param_id, r.output_unit) + "/degC^" + std::to_string(t.power);
    std::snprintf(line, sizeof(line), "  %-16s %16.9g %12.3g %s\n",
                  ThermalTermName(t.param_id, t.power).c_str(), t.value, sigma, unit.c_str());
    o += line;
  }
  return o;
}

}  // namespace

std::string FormatSummary(const CalibrationResult& r) {
  std::string o;
  char line[256];
  std::snprintf(line, sizeof(line),
                "abical calibration: model %s, %d positions, %ld samples, sigma from %s\n",
                r.model.c_str(), r.fit.positions, r.fit.samples, r.fit.sigma_source.c_str());
  o += line;
  o += ParameterTable(r);
  o += ThermalTable(r);
  std::snprintf(line, sizeof(line),
                "residual rms [%s]: %.3g %.3g %.3g   per-sample sigma: %.3g %.3g %.3g\n",
                r.output_unit.c_str(), r.fit.rms[0], r.fit.rms[1], r.fit.rms[2],
                r.fit.noise_sigma[0], r.fit.noise_sigma[1], r.fit.noise_sigma[2]);
  o += line;
  std::snprintf(line, sizeof(line), "chi2 = %.4g for %d dof (p = %.3g)\n", r.fit.chi2, r.fit.dof,
                r.fit.p_value);
  o += line;
  if (r.solver.used) {
    std::snprintf(line, sizeof(line), "solver: %s after %d iterations, cost %.6g -> %.6g\n",
                  r.solver.termination.c_str(), r.solver.iterations, r.solver.initial_cost,
                  r.solver.final_cost);
    o += line;
  }
  o += DirectionTable(r);
  int outliers = 0;
  for (const auto& p : r.residuals) outliers += p.outlier;
  if (outliers > 0) {
    o += "outlier positions:";
    for (const auto& p : r.residuals)
      if (p.outlier) o += " " + p.label;
    o += "\n";
  }
  o += FormatTableNotices(UnobservedTableErrors(r), r);
  if (!r.warnings.empty()) {
    o += std::to_string(r.warnings.size()) + " warning(s), listed on stderr and in the result\n";
  }
  return o;
}

}  // namespace abical
