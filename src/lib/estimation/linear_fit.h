// The paper's estimator: per axis i, weighted linear least squares of
//   v_ki = K_i . f_k + V0_i      over the positions k,
// with f_k the ideal table's specific force (docs/model.md), then the exact
// parameters from K (scale_i = |K_i|, angles from u_i = K_i / scale_i) and
// their covariance through the Jacobian of that conversion.
#ifndef ABICAL_ESTIMATION_LINEAR_FIT_H_
#define ABICAL_ESTIMATION_LINEAR_FIT_H_

#include <string>
#include <vector>

#include "abical/ingest.h"
#include "abical/options.h"
#include "abical/result.h"
#include "abical/status.h"
#include "model/observability.h"

namespace abical {

struct LinearFitOptions {
  NoiseOptions noise;              // floor and angle-setting noise
  double outlier_threshold = 4.0;  // Mahalanobis norm of a position's studentised residual
  std::string output_unit = "g";
  double nominal_scale = 1.0;
  // Check the whitened Jacobian's conditioning and warn (a rank analysis per
  // call). Off where the fit is only a start and the caller checks itself.
  bool check_conditioning = true;
  // Only what a start needs: the calibration, K, the fit statistics and the
  // noise sigma; no covariance, residuals or warnings (the full fit's start,
  // which computes its own). Implies no conditioning check.
  bool start_only = false;
};

// Refuses a dataset with fewer than 4 positions, a design whose positions
// cannot separate the 12 parameters (naming them), and unknown scatter.
Expected<CalibrationResult> FitLinear(const Dataset& data, const LinearFitOptions& options);

// Warnings about a dataset that a user should see (angles that look like
// radians, ...). Shared by every estimator.
std::vector<std::string> DatasetWarnings(const Dataset& data);

// A warning when `whitened` (the rank analysis of the fit's whitened
// Jacobian over r.estimated) has a condition number above
// kIllConditionedThreshold: it names the weakest combination and the sigma
// of its main parameters. "" for a well-conditioned design.
std::string ConditioningWarning(const RankAnalysis& whitened, const CalibrationResult& r);

}  // namespace abical

#endif  // ABICAL_ESTIMATION_LINEAR_FIT_H_
