/// \file
/// "Calibrate this file" as `abical calibrate` does it, in two calls:
///
/// \verbatim
///   auto obs = LoadObservations(path, config.ingest);  ///< ingest.h: any input kind
///   auto result = Calibrate(*obs, config);  ///< the estimator the config chooses
///   std::string text = ResultFileText(*result, *obs);  ///< the -o file's content
/// \endverbatim
///
/// Calibrate dispatches to the four estimators: a tumble log (orientation
/// unknown) to the gravity-norm fit (calibrate.h's Calibrate), otherwise as
/// FitWithConfig does: thermal when the config has thermal orders, else linear
/// or full by model.type.
#ifndef ABICAL_CALIBRATE_H_
#define ABICAL_CALIBRATE_H_

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "abical/config.h"
#include "abical/ingest.h"
#include "abical/model.h"
#include "abical/noise.h"
#include "abical/qa.h"
#include "abical/result.h"
#include "abical/status.h"

namespace abical {

/// Fits `observations` as `config` says; refuses a config that does not
/// validate, and k2, turntable or thermal terms for a tumble (gravity_norm
/// estimates none of them).
Expected<CalibrationResult> Calibrate(const Observations& observations, const Config& config);

/// Positions of known orientation (linear, full or thermal by the config).
/// Used by montecarlo and the tests so that they fit exactly as
/// `abical calibrate` does.
Expected<CalibrationResult> FitWithConfig(const Dataset& data, const Config& config);

/// The result file of a calibration: ResultToYaml, then (logs only) the
/// `static_intervals:` block of the observations.
std::string ResultFileText(const CalibrationResult& result, const Observations& observations);

}  // namespace abical

// =============================================================================
/// \file
/// \details Monte Carlo check of the reported uncertainty: simulate many runs of the
/// configured plan through the one model, fit each as `calibrate` would, and
/// compare the scatter of the estimates with the sigmas the fits report.
///
/// Per parameter: mean error, empirical sigma (n - 1), mean reported sigma,
/// predicted sigma (information matrix of the plan at the truth), their ratios.
/// NEES_t = e_t^T C_t^-1 e_t over the estimated parameters (C_t the trial's
/// reported covariance) is chi2(p) when the covariance is right, so the mean
/// NEES over N trials times N is chi2(N p): the acceptance interval is
/// [chi2_q(alpha/2, N p), chi2_q(1 - alpha/2, N p)] / N.
// =============================================================================
namespace abical {

/// How RunMonteCarlo runs (the plan, noise and model come from the config).
struct MonteCarloOptions {
  /// Simulated runs, 2 to limits::kMaxTrials. Default 100.
  int trials = 100;
  /// The run's seed: trial i uses TrialSeed(seed, i), so any thread count
  /// gives the same numbers. Default 1.
  uint64_t seed = 1;  ///< the noise's seed
  /// Worker threads, up to limits::kMaxThreads. Default 0: one per core.
  int threads = 0;
  /// Two-sided level of the NEES acceptance interval. Default 0.05.
  double alpha = 0.05;
  /// k: the allowed |ratio - 1| of the sigma check and the allowed
  /// |mean_error_z| of the bias check, in standard errors. Default 4.
  double sigma_tolerance_k = 4.0;
  /// Simulate with this noise instead of the config's (the fits still assume
  /// the config's): shows what a wrong noise model does to the check.
  /// Default empty (the config's noise).
  std::optional<NoiseOptions> simulation_noise;
  /// Called after each finished trial with (done, total), serialised (one
  /// call at a time, from any worker thread); for a progress line. Default
  /// empty (none).
  std::function<void(int, int)> progress;
};

/// The Monte Carlo's statistics of one estimated parameter, file units.
struct MonteCarloParam {
  ParamId id = ParamId::kBiasX;           ///< the parameter
  double truth = 0.0;                     ///< its value in the simulation
  double mean_error = 0.0;                ///< mean(estimate - truth)
  double mean_error_z = 0.0;              ///< mean_error / (empirical_sigma / sqrt(N))
  double empirical_sigma = 0.0;           ///< sample standard deviation of the estimates
  double reported_sigma = 0.0;            ///< mean over trials of the fit's sigma
  double predicted_sigma = 0.0;           ///< sqrt(diag M^-1) of the plan at the truth
  double ratio_empirical_reported = 0.0;  ///< empirical_sigma / reported_sigma
  double ratio_reported_predicted = 0.0;  ///< reported_sigma / predicted_sigma
  bool sigma_ok = false;  ///< |ratio_empirical_reported - 1| <= sigma_ratio_tolerance
  bool bias_ok = false;   ///< |mean_error_z| <= sigma_tolerance_k
};

/// The outcome of a Monte Carlo check (RunMonteCarlo; MonteCarloToYaml's file).
struct MonteCarloSummary {
  int trials = 0;                       ///< requested
  int succeeded = 0;                    ///< fits that returned a result
  std::vector<std::string> failures;    ///< the first failure messages (at most 5)
  uint64_t seed = 0;                    ///< MonteCarloOptions::seed
  std::string scheme;                   ///< the plan's scheme
  std::string model;                    ///< the model fitted (CalibrationResult::model)
  std::vector<MonteCarloParam> params;  ///< over the estimated parameters, canonical order
  double sigma_ratio_tolerance = 0.0;   ///< k / sqrt(2 (N - 1)): the allowed |ratio - 1|
  double mean_nees = 0.0;               ///< the mean over the trials of NEES_t
  int nees_dof = 0;                     ///< p, the number of estimated parameters
  /// The acceptance interval of the mean NEES: its low end ...
  double nees_low = 0.0, nees_high = 0.0;  ///< ... and its high end
  bool nees_ok = false;                    ///< mean_nees within [nees_low, nees_high]
  /// Every trial succeeded, the NEES is accepted and every parameter's sigma
  /// and bias checks pass.
  bool AllOk() const;
};

/// The seed of trial i (SplitMix64 of seed and i): independent streams.
uint64_t TrialSeed(uint64_t seed, int trial);

/// Uses config.plan (scheme, tilt, samples), config.noise (sigma and angle
/// noise for the simulation and the fit), config.model, robust and sensor.
Expected<MonteCarloSummary> RunMonteCarlo(const Config& config, const Calibration& truth,
                                          const MonteCarloOptions& options);

/// The Monte Carlo's YAML file (montecarlo -o), read back by ParseMonteCarloYaml.
std::string MonteCarloToYaml(const MonteCarloSummary& s);
/// A table for people (values in file units).
std::string FormatMonteCarlo(const MonteCarloSummary& s);

/// Reads MonteCarloToYaml's file back (for the report's independent checks:
/// `abical report RESULT --montecarlo MC.yaml`). Errors name the file and line.
Expected<MonteCarloSummary> ParseMonteCarloYaml(const std::string& text, const std::string& source);
/// Reads the file at `path` and parses it (ParseMonteCarloYaml); kIoError
/// when it cannot be read.
Expected<MonteCarloSummary> LoadMonteCarloFile(const std::string& path);

}  // namespace abical

// =============================================================================
/// \file
/// \details Checked by splitting: one log cut into two halves must give two
/// calibrations that agree within their own sigma.
///
/// \verbatim
///   time       the positions in time order (first line in the file), the
///              first ceil(n/2) against the rest: a drift or a jump inside
///              the session shows here;
///   alternate  every other position (1st, 3rd, ... against 2nd, 4th, ...):
///              the two halves share the session's conditions, so a
///              disagreement means the sigma are optimistic.
/// \endverbatim
///
/// Each half is calibrated with Calibrate (calibrate.h) as the whole is, and
/// the two are compared with CompareResults (qa.h). A split agrees when
/// the joint p-value is >= min_p_value and every |z| <= max_abs_z. A split
/// whose halves cannot be calibrated (too few positions, unobservable
/// parameters, a solver failure) is not made, and says why.
// =============================================================================
namespace abical {

/// When two halves agree (CheckSplit).
struct SplitCheckOptions {
  /// A joint p-value below this: the halves disagree. Default 1e-3.
  double min_p_value = 1e-3;
  /// Any |z| above this: the halves disagree. Default 4.
  double max_abs_z = 4.0;
  /// Called with the fits done of the four (two halves, two splits). Default
  /// empty (none).
  ProgressFn progress;
};

/// One split of a log into two halves, and whether they agree.
struct SplitHalves {
  std::string kind;         ///< time | alternate
  std::string description;  ///< which positions each half holds, for people
  /// The positions in the first half ...
  int positions_a = 0, positions_b = 0;  ///< ... and in the second
  bool made = false;                     ///< both halves calibrated and compared
  std::string problem;                   ///< when not made: why
  DriftReport drift;                     ///< when made: the comparison (z_threshold = max_abs_z)
  double max_abs_z = 0.0;                ///< over the parameters estimated in both
  std::optional<ParamId> worst_id;  ///< the parameter with that |z| (none: no parameter compared)
  bool consistent = false;          ///< made, joint p >= min_p_value and max_abs_z <= the limit
};

/// The split check of a log: both splits and the verdict.
struct SplitCheck {
  SplitCheckOptions options;        ///< the limits it was made with
  std::vector<SplitHalves> splits;  ///< time, then alternate
  /// "consistent": every split made and agreeing; "inconsistent": a split
  /// made disagrees; "undetermined": otherwise (a split could not be made).
  std::string Verdict() const;
  bool Passed() const { return Verdict() == "consistent"; }  ///< Verdict() is "consistent"
};

/// Refuses (as Calibrate does) a config that does not validate; a half that
/// cannot be calibrated is a split not made, not an error.
Expected<SplitCheck> CheckSplit(const Observations& observations, const Config& config,
                                const SplitCheckOptions& options = {});

/// For people: one block per split and the verdict.
std::string FormatSplitCheck(const SplitCheck& check);

/// The `split_check:` section (top level, appended to a result file by
/// `abical calibrate --split-check`; the whole file of `abical check-split -o`).
std::string SplitCheckToYaml(const SplitCheck& check);

/// The `split_check:` section of a YAML text (a result file), if it has one.
/// Refuses a section of the wrong shape, naming `source` and the line.
Expected<std::optional<SplitCheck>> ParseSplitCheckYaml(const std::string& text,
                                                        const std::string& source);

// =============================================================================
/// \file
/// \details Running the calibration on the table (docs/lab.md): `abical run` drives a
/// turntable through the plan and records the triad into a log that calibrate reads
/// and a crash cannot corrupt; `abical instruments` serves a simulated table and triad.
// =============================================================================

/// What a run reports while it runs (for a progress line).
struct RunProgress {
  int position = 0;         ///< 1-based, in run order
  int total = 0;            ///< positions in the plan
  std::string phase;        ///< moving | settling | recording
  double tilt_deg = 0.0;    ///< commanded tilt (deg)
  double rotary_deg = 0.0;  ///< commanded rotary (deg)
  double recorded_s = 0.0;  ///< seconds of samples recorded at this position
  double dwell_s = 0.0;     ///< seconds to record at this position
  double sigma = 0.0;       ///< the hold's running per-sample sigma, largest axis, output units
  double eta_s = 0.0;       ///< the run's remaining time, estimated
};

/// What `abical run` is asked to do: the log, resume or dry run, and how to
/// report and stop.
struct LabRunRequest {
  std::string config_path;                  ///< its SHA-256 goes into the log's header
  std::string log_path;                     ///< LOG.csv
  bool resume = false;                      ///< continue LOG.csv at its first incomplete position
  bool dry_run = false;                     ///< connect, check the limits, describe, move nothing
  const std::atomic<bool>* stop = nullptr;  ///< set (by SIGINT/SIGTERM): stop the table, return
  std::function<void(const RunProgress&)> progress;  ///< may be empty
  std::function<void(const std::string&)> note;      ///< one line for people; may be empty
};

/// What a call of RunLab did.
struct LabRunSummary {
  int positions = 0;                  ///< in the plan
  int recorded = 0;                   ///< recorded by this call
  int resumed_at = 0;                 ///< 1-based position the call started at (1: a new log)
  long samples = 0;                   ///< rows written by this call
  long skipped_lines = 0;             ///< stream lines that did not parse (within skip_invalid)
  std::vector<std::string> sequence;  ///< dry run: the moves, one line each
};

/// The config's plan on its table: every failure is a Status whose message
/// names the position and the command, and says whether the log resumes
/// (kInstrument: exit 1; bad config or log: kInvalidInput).
Expected<LabRunSummary> RunLab(const Config& config, const Scheme& plan,
                               const LabRunRequest& request);

/// abical instruments: the simulated table and triad.
struct InstrumentsOptions {
  Calibration truth;           ///< the triad and the table errors (a truth file)
  NoiseModel noise;            ///< white, flicker, random walk per axis (none: white only)
  bool noise_model = false;    ///< `noise` was given
  double sigma = 1e-5;         ///< white noise per sample, output units (no noise model)
  double rate_hz = 200.0;      ///< the triad's sample rate (also the dialect's stream.rate_hz)
  double slew_deg_s = 90.0;    ///< the table's speed on each axis
  double settle_s = 0.2;       ///< the platform rings this long after arriving
  double temp_c = 25.0;        ///< the triad's temperature
  double temp_noise_c = 0.01;  ///< its noise, 1 sigma
  uint64_t seed = 1;           ///< the noise's seed
  std::string table = "tcp://127.0.0.1:0";   ///< where the table listens
  std::string stream = "tcp://127.0.0.1:0";  ///< where the triad listens (udp://: sends to it)
  bool pty = false;                          ///< the table on a pseudo-terminal instead
  std::string dialect_path;                  ///< "" = configs/lab_sim.yaml's dialect, built in
  /// Faults for tests (docs/lab.md): NAME:K at the K-th move (1-based), e.g.
  /// no-reply:3, error:2, garbage:2, overlong:2, close:3, close-always:3,
  /// stream-stop:3, stream-garbage:3, stream-partial.
  std::vector<std::string> faults;
  std::string command_log;  ///< every command received, one line each (tests)
  /// The noise restarts at every arrival from a seed of the commanded angles,
  /// so that a position recorded again sees the same noise (tests comparing a
  /// resumed run with an uninterrupted one); off: one noise sequence.
  bool hold_seeded = false;
  /// Every bad option, one line each.
  Status Validate() const;
};

/// Serves until `stop` is set; `bound` gets one line per endpoint
/// ("table tcp://127.0.0.1:40123", "stream tcp://...") once listening.
Status ServeInstruments(const InstrumentsOptions& options,
                        const std::function<void(const std::string&)>& bound,
                        const std::atomic<bool>* stop);

/// The built-in dialect (configs/lab_sim.yaml's), as a dialect YAML.
std::string DefaultInstrumentsDialect();

}  // namespace abical

#endif  // ABICAL_CALIBRATE_H_
