// Calibrating: Calibrate and FitWithConfig, the Monte Carlo check of the
// reported sigma and the split check of a log's two halves (sections in that order).
//
// "Calibrate this file" as `abical calibrate` does it, in two calls:
//
//   auto obs = LoadObservations(path, config.ingest);   // ingest.h: any input kind
//   auto result = Calibrate(*obs, config);               // the estimator the config chooses
//   std::string text = ResultFileText(*result, *obs);    // the -o file's content
//
// Calibrate dispatches to the four estimators: a tumble log (orientation
// unknown) to the gravity-norm fit (gravity_fit.h), otherwise as
// FitWithConfig does: thermal when the config has thermal orders, else linear
// or full by model.type.
#ifndef ABICAL_CALIBRATE_H_
#define ABICAL_CALIBRATE_H_

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "abical/config.h"
#include "abical/ingest.h"
#include "abical/model.h"
#include "abical/qa.h"
#include "abical/result.h"
#include "abical/status.h"

namespace abical {

// Fits `observations` as `config` says; refuses a config that does not
// validate, and k2, turntable or thermal terms for a tumble (gravity_norm
// estimates none of them).
Expected<CalibrationResult> Calibrate(const Observations& observations, const Config& config);

// Positions of known orientation (linear, full or thermal by the config).
// Used by montecarlo and the tests so that they fit exactly as
// `abical calibrate` does.
Expected<CalibrationResult> FitWithConfig(const Dataset& data, const Config& config);

// The result file of a calibration: ResultToYaml, then (logs only) the
// `static_intervals:` block of the observations.
std::string ResultFileText(const CalibrationResult& result, const Observations& observations);

}  // namespace abical

// =============================================================================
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
// =============================================================================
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

// =============================================================================
// Checked by splitting (issue 14): one log cut into two halves must give two
// calibrations that agree within their own sigma.
//
//   time       the positions in time order (first line in the file), the
//              first ceil(n/2) against the rest: a drift or a jump inside
//              the session shows here;
//   alternate  every other position (1st, 3rd, ... against 2nd, 4th, ...):
//              the two halves share the session's conditions, so a
//              disagreement means the sigma are optimistic.
//
// Each half is calibrated with Calibrate (calibrate.h) as the whole is, and
// the two are compared with CompareResults (compare.h). A split agrees when
// the joint p-value is >= min_p_value and every |z| <= max_abs_z. A split
// whose halves cannot be calibrated (too few positions, unobservable
// parameters, a solver failure) is not made, and says why.
// =============================================================================
namespace abical {

struct SplitCheckOptions {
  double min_p_value = 1e-3;  // joint p below this: the halves disagree
  double max_abs_z = 4.0;     // any |z| above this: the halves disagree
  ProgressFn progress;        // fits done of the four (two halves, two splits)
};

struct SplitHalves {
  std::string kind;         // time | alternate
  std::string description;  // which positions each half holds, for people
  int positions_a = 0, positions_b = 0;
  bool made = false;                // both halves calibrated and compared
  std::string problem;              // when not made: why
  DriftReport drift;                // when made: the comparison (z_threshold = max_abs_z)
  double max_abs_z = 0.0;           // over the parameters estimated in both
  std::optional<ParamId> worst_id;  // the parameter with that |z| (none: no parameter compared)
  bool consistent = false;          // made, joint p >= min_p_value and max_abs_z <= the limit
};

struct SplitCheck {
  SplitCheckOptions options;
  std::vector<SplitHalves> splits;  // time, then alternate
  // "consistent": every split made and agreeing; "inconsistent": a split
  // made disagrees; "undetermined": otherwise (a split could not be made).
  std::string Verdict() const;
  bool Passed() const { return Verdict() == "consistent"; }
};

// Refuses (as Calibrate does) a config that does not validate; a half that
// cannot be calibrated is a split not made, not an error.
Expected<SplitCheck> CheckSplit(const Observations& observations, const Config& config,
                                const SplitCheckOptions& options = {});

// For people: one block per split and the verdict.
std::string FormatSplitCheck(const SplitCheck& check);

// The `split_check:` section (top level, appended to a result file by
// `abical calibrate --split-check`; the whole file of `abical check-split -o`).
std::string SplitCheckToYaml(const SplitCheck& check);

// The `split_check:` section of a YAML text (a result file), if it has one.
// Refuses a section of the wrong shape, naming `source` and the line.
Expected<std::optional<SplitCheck>> ParseSplitCheckYaml(const std::string& text,
                                                        const std::string& source);

}  // namespace abical

#endif  // ABICAL_CALIBRATE_H_
