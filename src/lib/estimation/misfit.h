// noise.misfit, once for every estimator: the decision from chi2 of the given noise model, the
// one variance-component estimate (REML around the estimator's solve) and its one warning.
#ifndef ABICAL_SRC_LIB_ESTIMATION_MISFIT_H_
#define ABICAL_SRC_LIB_ESTIMATION_MISFIT_H_

#include <functional>
#include <string>

#include "abical/result.h"
#include "abical/status.h"
#include "estimation/problem.h"
#include "noise/observation_noise.h"

namespace abical::estimation {

// What the misfit component is in one estimator (its residual kind), and the words of its
// warning. `component` empty: the estimator has no component (the thermal fit): both
// noise.misfit estimate and scale multiply the covariance by chi2 / dof when chi2 rejects the
// noise model (and exceeds its dof); none only warns.
struct MisfitKind {
  std::string component;      // "angle_sigma_arcsec": the name of v's square root
  std::string beyond;         // "beyond_360_arcsec": REML asked for more than max_value
  double max_value = 0.0;     // the largest v the component's linear model describes
  std::string not_this;       // "an angle-setting error (it would need more than 360 arcsec ...)"
  std::string beyond_advice;  // appended to the beyond warning ("; look at the outliers")
  std::string estimated_as;   // printf: "an angle-setting error of %.3g +- %.2g arcsec ..."
  bool say_exceeds = false;   // applied: ": the residuals exceed the noise model" at p < 1e-3
  std::string no_component;   // component empty: "the thermal fit estimates no misfit component"
};

// The fit's state for the decision. `chi2_given` is evaluated only where it is used.
struct MisfitInput {
  const NoiseOptions* noise = nullptr;
  bool angle_auto = false;  // angle_sigma_arcsec: auto (the component always estimated)
  bool robust = false;      // a robust loss: no component (REML knows no loss)
  bool skip = false;        // sigma from the residuals, or no dof: nothing to decide
  int dof = 0;
  std::function<double()> chi2_given;
};

// Sets fit->misfit, chi2_given, misfit_scale and, where the component is estimated,
// misfit_applied / misfit_component / misfit_value(_sigma): `solve_at(v)` re-solves the fit
// with the component v (EstimateVarianceComponent); `restore()` puts the fit back at the given
// noise model's solution when REML asks for more than kind.max_value (its sigma then scaled
// by chi2 / dof: never sigma that chi2 rejects).
Status ResolveMisfit(const MisfitKind& kind, const MisfitInput& in, const SolveAtVariance& solve_at,
                     const std::function<Status()>& restore, const std::string& source,
                     FitInfo* fit);

// The warning that says what ResolveMisfit did ("" when nothing).
std::string MisfitWarning(const MisfitKind& kind, const FitInfo& f);

}  // namespace abical::estimation

#endif  // ABICAL_SRC_LIB_ESTIMATION_MISFIT_H_
