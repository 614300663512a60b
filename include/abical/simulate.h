/// \file
/// Simulated calibration runs through the one forward model (model.h).
#ifndef ABICAL_SIMULATE_H_
#define ABICAL_SIMULATE_H_

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "abical/ingest.h"
#include "abical/model.h"
#include "abical/status.h"

namespace abical {

/// How a positions run is simulated (simulate, montecarlo).
struct SimulationOptions {
  /// Rows (samples) per position. Default 100.
  int samples_per_position = 100;
  /// Per-sample output noise, white Gaussian, 1 sigma on every axis, output
  /// units. Default 1e-5 (output units).
  double sigma = 1e-5;
  /// The table's angle-setting error, arcsec, 1 sigma: one random tilt and
  /// rotary error drawn per position. Default 0 (exact angles).
  double angle_sigma_arcsec = 0.0;
  /// Seed of the random numbers: the same seed, the same run. Default 1.
  uint64_t seed = 1;
  /// Sample rate, Hz, for the time_s column. Default 100.
  double sample_rate_hz = 100.0;
  /// samples_per_position in 1..limits::kMaxSamplesPerPosition, the sigmas
  /// finite and >= 0, the rate finite and > 0 (one line per bad field, named by
  /// its flag): the CLI and the Python module check through this one function.
  Status Validate() const;
};

/// A truth file: a flat map of docs/model.md names to values (angles in rad); a
/// name left out is 0, a scale left out is 1.
Expected<Calibration> ParseTruthYaml(const std::string& text, const std::string& source);
/// Reads the truth file at `path` (ParseTruthYaml); kIoError when it cannot
/// be read.
Expected<Calibration> LoadTruthFile(const std::string& path);
/// A truth file of `truth`, read back by ParseTruthYaml.
std::string TruthToYaml(const Calibration& truth);

/// The CSV text (position,tilt_deg,rotary_deg,time_s,vx,vy,vz), given to
/// `sink` in consecutive pieces of about 1 MiB (constant memory for any run).
void SimulateCsvTo(const Calibration& truth, const Scheme& scheme, const SimulationOptions& options,
                   const std::function<void(std::string_view)>& sink);
/// The same text whole (tests).
std::string SimulateCsv(const Calibration& truth, const Scheme& scheme,
                        const SimulationOptions& options);

/// The same run as per-position statistics, without text (for Monte Carlo):
/// identical numbers to reading SimulateCsv's output, up to text rounding.
Dataset SimulateDataset(const Calibration& truth, const Scheme& scheme,
                        const SimulationOptions& options);

/// The same run's per-position statistics drawn from their sampling
/// distribution instead of from the samples: with white Gaussian noise of
/// sigma per sample and n samples, a position's mean is N(clean, sigma^2 / n)
/// per axis and (n - 1) s^2 / sigma^2 is chi-square with n - 1 degrees of
/// freedom, independent of the mean (Cochran's theorem). Equal in distribution
/// to SimulateDataset (which the fits see only through count, mean and
/// stddev), not equal in numbers: what the Monte Carlo uses, at a cost that
/// does not grow with the samples per position (docs/performance.md).
Dataset SimulateDatasetStatistics(const Calibration& truth, const Scheme& scheme,
                                  const SimulationOptions& options);

/// Simulated plateaus: the scheme run once at each temperature of `temps_c`
/// with the parameters at that temperature; the CSV has a temp_c column and
/// positions labelled "<temp>C_<n>". Each sample's temperature is the
/// plateau's plus `temp_noise_c` white noise (0: exact).
/// The text goes to `sink` in pieces of about 1 MiB (constant memory).
void SimulateThermalCsvTo(const ThermalTruth& truth, const Scheme& scheme,
                          const std::vector<double>& temps_c, const SimulationOptions& options,
                          double temp_noise_c, const std::function<void(std::string_view)>& sink);
/// The same text whole (tests).
std::string SimulateThermalCsv(const ThermalTruth& truth, const Scheme& scheme,
                               const std::vector<double>& temps_c, const SimulationOptions& options,
                               double temp_noise_c = 0.0);
/// The same run as per-position statistics (no text), for tests.
Dataset SimulateThermalDataset(const ThermalTruth& truth, const Scheme& scheme,
                               const std::vector<double>& temps_c, const SimulationOptions& options,
                               double temp_noise_c = 0.0);

}  // namespace abical

// =============================================================================
/// \file
/// \details A simulated continuous log: the table dwells at each position of a scheme
/// and moves between them (cosine ramps, a damped overshoot at arrival,
/// vibration while moving), the triad sampled throughout through the one
/// forward model (model.h). Streams its text, so a log of any length takes
/// bounded memory.
// =============================================================================
namespace abical {

/// How a continuous log is simulated (simulate --continuous).
struct ContinuousSimulationOptions {
  /// Sample rate, Hz. Default 100.
  double sample_rate_hz = 100.0;
  /// Per-sample output noise, 1 sigma on every axis, output units. Default 1e-5.
  double sigma = 1e-5;
  /// The table's angle-setting error, arcsec, 1 sigma: one tilt and one
  /// rotary error per position. Default 0 (exact angles).
  double angle_sigma_arcsec = 0.0;
  /// Mean dwell at each position, s, from arrival. Default 10.
  double dwell_s = 10.0;
  /// Each dwell is dwell_s * (1 + jitter * U(-1, 1)). Default 0 (all equal).
  double dwell_jitter = 0.0;
  /// Peak table rate of the cosine ramps, deg/s. Default 30.
  double rate_deg_s = 30.0;
  /// Arrival overshoot amplitude on each moving axis, deg. Default 0 (none).
  double overshoot_deg = 0.0;
  /// The overshoot's decay time, s (cut to zero after 6 tau). Default 0.15.
  double overshoot_tau_s = 0.15;
  /// The overshoot's oscillation frequency, Hz. Default 3.
  double overshoot_hz = 3.0;
  /// Vibration amplitude while moving, output units: a sine plus noise on
  /// every axis. Default 0 (none).
  double vibration = 0.0;
  /// The vibration's sine frequency, Hz. Default 37.
  double vibration_hz = 37.0;
  /// Write a slowly drifting temp_c column. Default true.
  bool temperature = true;
  /// Write position,tilt_deg,rotary_deg and only the dwell rows (a positions
  /// log for ReadDatasetCsv) instead of the continuous columns. Default false.
  bool labelled = false;
  /// Decimals of vx, vy, vz (fixed point, like acquisition systems). Default 9.
  int decimals = 9;
  /// Seed of the random numbers: the same seed, the same log. Default 1.
  uint64_t seed = 1;
  /// Real-log shapes (static detection tests): no motion, each dwell follows
  /// the last at once. Default false.
  bool back_to_back = false;
  /// Per position, a factor on sigma. Default empty (all 1).
  std::vector<double> sigma_factors;
  /// Lag-1 correlation of the noise (AR(1), variance sigma^2). Default 0 (white).
  double ar1 = 0.0;
  /// Write time_s; false: a log to be read with a sample rate. Default true.
  bool time_column = true;
  /// Time stamps floored to this, s (repeated stamps). Default 0 (exact).
  double time_resolution_s = 0.0;
  /// A gap: the rows in [gap_at_s, gap_at_s + gap_s) are not written. gap_at_s
  /// defaults to -1 ...
  double gap_at_s = -1.0, gap_s = 0.0;  ///< ... and gap_s to 0 (no gap).
};

/// Where the table stood at a position: arrival (start of the overshoot) to departure.
struct SimulatedDwell {
  /// Arrival time, s ...
  double start_s = 0.0, end_s = 0.0;  ///< ... and departure time, s
};

/// Simulates a continuous log of `scheme`: calls `sink` with consecutive
/// pieces of the CSV text (header first), and returns the dwells, one per
/// position in scheme order.
std::vector<SimulatedDwell> SimulateContinuous(const Calibration& truth, const Scheme& scheme,
                                               const ContinuousSimulationOptions& options,
                                               const std::function<void(std::string_view)>& sink);
/// An upper bound on the rows SimulateContinuous writes (its duration times
/// the sample rate; inf when that overflows): what a caller checks against
/// limits::kMaxSimulatedRows before writing.
double ContinuousLogRows(const Scheme& scheme, const ContinuousSimulationOptions& options);
/// The whole text (tests).
std::string SimulateContinuousCsv(const Calibration& truth, const Scheme& scheme,
                                  const ContinuousSimulationOptions& options,
                                  std::vector<SimulatedDwell>* dwells = nullptr);
/// Streams to a file (atomically, never over an input).
Status WriteContinuousCsv(const std::string& path, const Calibration& truth, const Scheme& scheme,
                          const ContinuousSimulationOptions& options,
                          std::vector<SimulatedDwell>* dwells = nullptr);

}  // namespace abical

#endif  // ABICAL_SIMULATE_H_
