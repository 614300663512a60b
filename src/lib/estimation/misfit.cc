// noise.misfit (misfit.h): the one decision, variance-component estimate and warning.
#include "estimation/misfit.h"

#include <cmath>
#include <cstdio>

#include "util/stats.h"

namespace abical::estimation {
namespace {

// The component without a component (the thermal fit): chi2 / dof when chi2 rejects.
void ScaleOnly(const MisfitInput& in, FitInfo* fit) {
  const NoiseOptions& no = *in.noise;
  fit->chi2_given = in.chi2_given();
  if (in.skip || no.misfit == "none") return;
  if (Chi2SurvivalFunction(fit->chi2_given, in.dof) < no.misfit_p && fit->chi2_given > in.dof)
    fit->misfit_scale = fit->chi2_given / in.dof;
}

std::string Printf(const char* format, double a) {
  char b[600];
  std::snprintf(b, sizeof(b), format, a);
  return b;
}

}  // namespace

Status ResolveMisfit(const MisfitKind& kind, const MisfitInput& in, const SolveAtVariance& solve_at,
                     const std::function<Status()>& restore, const std::string& source,
                     FitInfo* fit) {
  const NoiseOptions& no = *in.noise;
  fit->misfit = in.angle_auto ? "auto" : no.misfit;
  if (kind.component.empty()) {
    ScaleOnly(in, fit);
    return Status::Ok();
  }
  if (in.skip) return Status::Ok();
  fit->chi2_given = in.chi2_given();
  const int dof = in.dof;
  const bool rejected = Chi2SurvivalFunction(fit->chi2_given, dof) < no.misfit_p;
  if (no.misfit == "scale" && rejected && !in.angle_auto) fit->misfit_scale = fit->chi2_given / dof;
  // A robust loss has down-weighted what does not fit; REML would count it
  // into the component (and knows no loss): not estimated there.
  if (in.robust) return Status::Ok();
  if (!in.angle_auto && !(no.misfit == "estimate" && rejected)) return Status::Ok();
  auto e = EstimateVarianceComponent(solve_at, 0.0, kind.max_value, source);
  if (!e.ok()) return e.status();
  if (e->beyond_max) {
    // Back to the fit with the given noise model; its sigma scaled by
    // chi2 / dof (as noise.misfit: scale), since the misfit is real even
    // when it is not this component: never sigma that chi2 rejects.
    fit->misfit_component = kind.beyond;
    if (rejected && fit->chi2_given > dof) fit->misfit_scale = fit->chi2_given / dof;
    // The given model's solution is restored, not solved again (a fit this far off has many
    // nearby minima).
    return restore();
  }
  fit->misfit_applied = true;
  fit->misfit_component = kind.component;
  fit->misfit_value = std::sqrt(e->value);
  // sigma of sqrt(v) by the delta method, sigma_v / (2 sqrt(v)); at v = 0
  // (the bound) sqrt(sigma_v), the scale of what the data could resolve.
  fit->misfit_value_sigma =
      e->value > e->sigma ? e->sigma / (2.0 * std::sqrt(e->value)) : std::sqrt(e->sigma);
  return Status::Ok();
}

std::string MisfitWarning(const MisfitKind& kind, const FitInfo& f) {
  char b[600];
  const double p = Chi2SurvivalFunction(f.chi2_given, f.dof);
  if (kind.component.empty()) {
    if (f.misfit_scale == 1.0) return "";
    std::snprintf(b, sizeof(b),
                  "chi2 = %.1f for %d dof (p = %.3g) with the given noise model: %s; sigma "
                  "multiplied by sqrt(chi2 / dof) = %.3g (noise.misfit: %s)",
                  f.chi2_given, f.dof, p, kind.no_component.c_str(), std::sqrt(f.misfit_scale),
                  f.misfit.c_str());
    return b;
  }
  if (f.misfit_component.rfind("beyond_", 0) == 0) {
    std::snprintf(b, sizeof(b),
                  "chi2 = %.1f for %d dof (p = %.3g): the misfit is not %s: sigma multiplied by "
                  "sqrt(chi2 / dof) = %.3g instead (as noise.misfit: scale)%s",
                  f.chi2_given, f.dof, p, kind.not_this.c_str(), std::sqrt(f.misfit_scale),
                  kind.beyond_advice.c_str());
    return b;
  }
  if (f.misfit_applied) {
    char estimated[300];
    std::snprintf(estimated, sizeof(estimated), kind.estimated_as.c_str(), f.misfit_value,
                  f.misfit_value_sigma);
    std::snprintf(b, sizeof(b),
                  "chi2 = %.1f for %d dof (p = %.3g) with the given noise model%s: estimated %s "
                  "(REML) and included it in the noise model and every sigma (noise.%s); chi2 = "
                  "%.1f after (near dof by construction: no test of the model)",
                  f.chi2_given, f.dof, p,
                  kind.say_exceeds && p < 1e-3 ? ": the residuals exceed the noise model" : "",
                  estimated, f.misfit == "auto" ? "angle_sigma_arcsec: auto" : "misfit: estimate",
                  f.chi2);
    return b;
  }
  if (f.misfit_scale != 1.0)
    return Printf("sigma multiplied by sqrt(chi2 / dof) = %.3g (noise.misfit: scale)",
                  std::sqrt(f.misfit_scale));
  return "";
}

}  // namespace abical::estimation
