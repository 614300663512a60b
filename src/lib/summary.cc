#include "abical/summary.h"

#include <cmath>
#include <cstdio>

namespace abical {

PeopleValue ToPeopleUnits(const CalibrationResult& r, ParamId id) {
  const double v = r.calibration.Get(id), s = r.Sigma(id);
  switch (BlockOf(id)) {
    case Block::kBias: {
      // Bias as the acceleration it reads as: bias / scale, in micro-g.
      const double sc = r.calibration.scale[IndexInBlock(id)];
      return {v / sc * 1e6, s / std::abs(sc) * 1e6, "ug"};
    }
    case Block::kScale: {
      // Against the nominal with the axis' sign: a reversed axis (negative
      // scale) reads as its deviation from -nominal, not as -2e6 ppm.
      const double nominal = std::copysign(std::abs(r.nominal_scale), v);
      return {(v / nominal - 1.0) * 1e6, s / std::abs(r.nominal_scale) * 1e6, "ppm"};
    }
    case Block::kK2: {
      const double sc = r.calibration.scale[IndexInBlock(id)];
      return {v / sc * 1e6, s / std::abs(sc) * 1e6, "ug/g^2"};
    }
    case Block::kMis:
    case Block::kTable:
      return {v * kRadToArcsec, s * kRadToArcsec, "arcsec"};
  }
  return {v, s, ""};
}

std::string FormatSummary(const CalibrationResult& r) {
  std::string o;
  char line[256];
  std::snprintf(line, sizeof(line),
                "abical calibration: model %s, %d positions, %ld samples, sigma from %s\n",
                r.model.c_str(), r.fit.positions, r.fit.samples, r.fit.sigma_source.c_str());
  o += line;
  std::snprintf(line, sizeof(line), "%-16s %16s %12s   %14s %12s\n", "parameter", "value",
                "1 sigma", "for people", "1 sigma");
  o += line;
  for (ParamId id : r.estimated) {
    const PeopleValue p = ToPeopleUnits(r, id);
    std::string unit;
    switch (BlockOf(id)) {
      case Block::kBias: unit = r.output_unit; break;
      case Block::kScale: unit = r.output_unit + "/g"; break;
      case Block::kK2: unit = r.output_unit + "/g^2"; break;
      default: unit = "rad";
    }
    std::snprintf(line, sizeof(line), "%-16s %16.9g %12.3g %-6s %+12.3f %10.3f %s\n",
                  ParamName(id), r.calibration.Get(id), r.Sigma(id), unit.c_str(), p.value,
                  p.sigma, p.unit);
    o += line;
  }
  for (ParamId id : r.held) {
    std::snprintf(line, sizeof(line), "%-16s %16.9g %12s (held)\n", ParamName(id),
                  r.calibration.Get(id), "-");
    o += line;
  }
  std::snprintf(line, sizeof(line), "residual rms [%s]: %.3g %.3g %.3g   per-sample sigma: %.3g %.3g %.3g\n",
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
  int outliers = 0;
  for (const auto& p : r.residuals) outliers += p.outlier;
  if (outliers > 0) {
    o += "outlier positions:";
    for (const auto& p : r.residuals)
      if (p.outlier) o += " " + p.label;
    o += "\n";
  }
  if (!r.warnings.empty()) {
    o += std::to_string(r.warnings.size()) + " warning(s), listed on stderr and in the result\n";
  }
  return o;
}

}  // namespace abical
