// The observation noise of a position mean:
//   Sigma_k = diag(c_i max(s_ki, floor)^2 / n_k) + G_k diag(sa^2, sa^2) G_k^T
// with s_ki the per-sample scatter of axis i, G_k = dv/d(tilt, rotary) of the
// model at position k, and sa the table's angle-setting sigma (rad). c_i is 1
// for independent samples; for correlated ones it is the per-axis mean over
// positions of mean_var_ki / (s_ki^2 / n_k) (batch means, dataset.h), used
// when it exceeds noise.correlation_ratio (docs/estimators.md).
#ifndef ABICAL_NOISE_OBSERVATION_NOISE_H_
#define ABICAL_NOISE_OBSERVATION_NOISE_H_

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "abical/ingest.h"
#include "abical/model.h"
#include "abical/noise.h"
#include "abical/options.h"
#include "abical/status.h"

namespace abical {

// A position with fewer samples is weighted by the per-sample scatter pooled
// over every position (its dof inflating it as (n-1)/(n-3) inflates an own
// scatter), not by its own: 1/s^2 of n <= 3 samples has no finite mean, and
// at n = 10 the own-scatter weights gave NEES 18.7 for 15 (issue 14). The
// pooled scatter assumes the same noise at every such position.
constexpr long kMinSamplesForOwnScatter = 30;

struct ObservationNoise {
  std::vector<Eigen::Matrix3d> cov;                        // per position, output units^2
  Eigen::Vector3d sample_sigma = Eigen::Vector3d::Zero();  // pooled per-sample sigma per axis
  // True when every position is a single row: the scatter is unknown, and
  // `cov` holds unit weights (or the floor) to be rescaled by the residuals.
  bool from_residuals = false;
  // True when the file gave the sigma of every position mean (columns sx,
  // sy, sz declared "mean"): `cov` holds them, nothing is estimated.
  bool given = false;
  // fit.sigma_source: "residuals", "given" or "scatter".
  const char* SigmaSource() const;
  // Per axis: variance of a position mean over s^2/n from the samples'
  // correlation (mean over the positions where it is known; 0: unknown), and
  // whether it was applied (c_i above).
  Eigen::Vector3d correlation_ratio = Eigen::Vector3d::Zero();
  bool correlation_applied = false;
  // noise.model: applied, and per axis at how many positions it (or the
  // samples' own scatter) gave the larger variance.
  bool noise_model = false;
  Eigen::Vector3i model_wins = Eigen::Vector3i::Zero(), data_wins = Eigen::Vector3i::Zero();
  // noise.model: per axis the covariance of the position means' errors
  // across positions from their time spans (mean_covariance.h: flicker and
  // random walk correlate them; n x n, output units^2), its diagonal the
  // larger of the model's and the samples' own variance; and `mean_var`
  // (n x 3) the per-axis variance `cov` carries (without the angle noise).
  // Empty without a noise model.
  std::array<Eigen::MatrixXd, 3> mean_cov;
  Eigen::MatrixXd mean_var;
  bool Correlated() const { return mean_cov[0].size() > 0; }
  std::vector<std::string> warnings;
};

// The covariance of the stacked position means (3n x 3n, row 3k + i for
// axis i of position k): blockdiag(cov) with, per axis, the noise model's
// covariance across positions (noise.mean_cov) in place of its diagonal part
// (noise.mean_var). blockdiag(cov) when !noise.Correlated(). `cov` may differ
// from noise.cov by what was added since (angle noise re-evaluated, the
// misfit component).
Eigen::MatrixXd StackedCovariance(const std::vector<Eigen::Matrix3d>& cov,
                                  const ObservationNoise& noise);
// W Sigma W' for the stacked covariance `sigma` (3n x 3n) and the positions'
// square-root informations W_k: the whitened residuals' covariance.
Eigen::MatrixXd WhitenStacked(const std::vector<Eigen::Matrix3d>& w, const Eigen::MatrixXd& sigma);

// Fails with a message naming the position when a position's scatter is
// unknown (one sample, or zero scatter) and no floor is configured.
Expected<ObservationNoise> ComputeObservationNoise(const Dataset& data, const Calibration& at,
                                                   const NoiseOptions& noise);

// The same model for a planned design (no data): per-sample sigma, n samples.
std::vector<Eigen::Matrix3d> PlannedObservationNoise(const std::vector<Position>& positions,
                                                     const Calibration& at, double sigma,
                                                     int samples, double angle_sigma_arcsec);

// Whitening: W = L^-1 for Sigma = L L^T, so that W r has unit covariance.
// False (and `w` unchanged) when Sigma is not positive definite.
bool SqrtInformation(const Eigen::Matrix3d& cov, Eigen::Matrix3d* w);

// The model's Jacobian over all kNumParams parameters (model.h order) at
// `at`, whitened position by position: rows 3k..3k+2 are W_k dv_k/dp. The
// one whitened Jacobian of the fits, the observability check and the
// conditioning warning.
Eigen::MatrixXd WhitenedModelJacobian(const std::vector<Position>& positions,
                                      const std::vector<Eigen::Matrix3d>& sqrt_info,
                                      const Calibration& at);

}  // namespace abical

#endif  // ABICAL_NOISE_OBSERVATION_NOISE_H_
