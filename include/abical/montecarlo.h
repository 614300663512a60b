// Monte Carlo check of the reported uncertainty: simulate many runs of the
// configured plan through the one model, fit each as `calibrate` would, and
// compare the scatter of the estimates with the sigmas the fits report.
//
// Per parameter: mean error, empirical sigma (n - 1), mean reported sigma,
// predicted sigma (information matrix of the plan at the truth), their ratios.
// NEES_t = e_t^T C_t^-1 e_t over the estimated parameters (C_t the trial's
// reported covariance) is chi2(p) when the covariance is right, so the mean
// NEES over N trials times N is chi2(N p): the acceptance interval is
// [chi2_q(alpha/2, N p), chi2_q(1 - alpha/2, N p)] / N.
#ifndef ABICAL_MONTECARLO_H_
#define ABICAL_MONTECARLO_H_

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "abical/config.h"
#include "abical/model.h"
#include "abical/status.h"

namespace abical {

struct MonteCarloOptions {
  int trials = 100;     // simulated runs
  uint64_t seed = 1;    // trial i uses TrialSeed(seed, i): any thread count, same numbers
  int threads = 0;      // 0: every core
  double alpha = 0.05;  // two-sided level of the NEES acceptance interval
  double sigma_tolerance_k = 4.0;  // |ratio - 1| allowed, in standard errors of the ratio
  // Simulate with this noise instead of the config's (the fits still assume
  // the config's): shows what a wrong noise model does to the check.
  std::optional<NoiseOptions> simulation_noise;
  // Called after each finished trial with (done, total), serialised (one
  // call at a time, from any worker thread); for a progress line.
  std::function<void(int, int)> progress;
};

struct MonteCarloParam {
  ParamId id = ParamId::kBiasX;
  double truth = 0.0;
  double mean_error = 0.0;       // mean(estimate - truth)
  double mean_error_z = 0.0;     // mean_error / (empirical_sigma / sqrt(N))
  double empirical_sigma = 0.0;  // sample standard deviation of the estimates
  double reported_sigma = 0.0;   // mean over trials of the fit's sigma
  double predicted_sigma = 0.0;  // sqrt(diag M^-1) of the plan at the truth
  double ratio_empirical_reported = 0.0;
  double ratio_reported_predicted = 0.0;
  bool sigma_ok = false;  // |ratio_empirical_reported - 1| <= tolerance
  bool bias_ok = false;   // |mean_error_z| <= sigma_tolerance_k
};

struct MonteCarloSummary {
  int trials = 0;                     // requested
  int succeeded = 0;                  // fits that returned a result
  std::vector<std::string> failures;  // first few failure messages
  uint64_t seed = 0;
  std::string scheme;
  std::string model;
  std::vector<MonteCarloParam> params;  // over the estimated parameters, canonical order
  double sigma_ratio_tolerance = 0.0;   // k / sqrt(2 (N - 1)): the allowed |ratio - 1|
  double mean_nees = 0.0;
  int nees_dof = 0;                        // p, the number of estimated parameters
  double nees_low = 0.0, nees_high = 0.0;  // acceptance interval of the mean NEES
  bool nees_ok = false;
  bool AllOk() const;
};

// The seed of trial i (SplitMix64 of seed and i): independent streams.
uint64_t TrialSeed(uint64_t seed, int trial);

// Uses config.plan (scheme, tilt, samples), config.noise (sigma and angle
// noise for the simulation and the fit), config.model, robust and sensor.
Expected<MonteCarloSummary> RunMonteCarlo(const Config& config, const Calibration& truth,
                                          const MonteCarloOptions& options);

std::string MonteCarloToYaml(const MonteCarloSummary& s);
// A table for people (values in file units).
std::string FormatMonteCarlo(const MonteCarloSummary& s);

// Reads MonteCarloToYaml's file back (for the report's independent checks:
// `abical report RESULT --montecarlo MC.yaml`). Errors name the file and line.
Expected<MonteCarloSummary> ParseMonteCarloYaml(const std::string& text, const std::string& source);
Expected<MonteCarloSummary> LoadMonteCarloFile(const std::string& path);

}  // namespace abical

#endif  // ABICAL_MONTECARLO_H_
