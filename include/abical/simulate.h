// Simulated runs: positions CSVs, continuous logs and thermal plateaus.
//
// Simulated calibration runs through the one forward model (model.h).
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

struct SimulationOptions {
  int samples_per_position = 100;   // rows per position
  double sigma = 1e-5;              // per-sample output noise, output units (all axes)
  double angle_sigma_arcsec = 0.0;  // one random tilt and rotary error per position
  uint64_t seed = 1;
  double sample_rate_hz = 100.0;  // for the time_s column
  // samples_per_position in 1..limits::kMaxSamplesPerPosition, the sigmas
  // finite and >= 0, the rate finite and > 0 (one line per bad field, named by
  // its flag): the CLI and the Python module check through this one function.
  Status Validate() const;
};

// A truth file: a flat map of docs/model.md names to values (angles in rad); a
// name left out is 0, a scale left out is 1.
Expected<Calibration> ParseTruthYaml(const std::string& text, const std::string& source);
Expected<Calibration> LoadTruthFile(const std::string& path);
std::string TruthToYaml(const Calibration& truth);

// The CSV text (position,tilt_deg,rotary_deg,time_s,vx,vy,vz), given to
// `sink` in consecutive pieces of about 1 MiB (constant memory for any run).
void SimulateCsvTo(const Calibration& truth, const Scheme& scheme, const SimulationOptions& options,
                   const std::function<void(std::string_view)>& sink);
// The same text whole (tests).
std::string SimulateCsv(const Calibration& truth, const Scheme& scheme,
                        const SimulationOptions& options);

// The same run as per-position statistics, without text (for Monte Carlo):
// identical numbers to reading SimulateCsv's output, up to text rounding.
Dataset SimulateDataset(const Calibration& truth, const Scheme& scheme,
                        const SimulationOptions& options);

// The same run's per-position statistics drawn from their sampling
// distribution instead of from the samples: with white Gaussian noise of
// sigma per sample and n samples, a position's mean is N(clean, sigma^2 / n)
// per axis and (n - 1) s^2 / sigma^2 is chi-square with n - 1 degrees of
// freedom, independent of the mean (Cochran's theorem). Equal in distribution
// to SimulateDataset (which the fits see only through count, mean and
// stddev), not equal in numbers: what the Monte Carlo uses, at a cost that
// does not grow with the samples per position (docs/performance.md).
Dataset SimulateDatasetStatistics(const Calibration& truth, const Scheme& scheme,
                                  const SimulationOptions& options);

// Simulated plateaus: the scheme run once at each temperature of `temps_c`
// with the parameters at that temperature; the CSV has a temp_c column and
// positions labelled "<temp>C_<n>". Each sample's temperature is the
// plateau's plus `temp_noise_c` white noise (0: exact).
// The text goes to `sink` in pieces of about 1 MiB (constant memory).
void SimulateThermalCsvTo(const ThermalTruth& truth, const Scheme& scheme,
                          const std::vector<double>& temps_c, const SimulationOptions& options,
                          double temp_noise_c, const std::function<void(std::string_view)>& sink);
std::string SimulateThermalCsv(const ThermalTruth& truth, const Scheme& scheme,
                               const std::vector<double>& temps_c, const SimulationOptions& options,
                               double temp_noise_c = 0.0);
// The same run as per-position statistics (no text), for tests.
Dataset SimulateThermalDataset(const ThermalTruth& truth, const Scheme& scheme,
                               const std::vector<double>& temps_c, const SimulationOptions& options,
                               double temp_noise_c = 0.0);

}  // namespace abical

// =============================================================================
// A simulated continuous log: the table dwells at each position of a scheme
// and moves between them (cosine ramps, a damped overshoot at arrival,
// vibration while moving), the triad sampled throughout through the one
// forward model (model.h). Streams its text, so a log of any length takes
// bounded memory.
// =============================================================================
namespace abical {

struct ContinuousSimulationOptions {
  double sample_rate_hz = 100.0;
  double sigma = 1e-5;              // per-sample output noise, output units
  double angle_sigma_arcsec = 0.0;  // one tilt and rotary setting error per position
  double dwell_s = 10.0;            // mean dwell at each position, from arrival
  double dwell_jitter = 0.0;        // each dwell is dwell_s * (1 + jitter * U(-1, 1))
  double rate_deg_s = 30.0;         // peak table rate of the cosine ramps
  double overshoot_deg = 0.0;       // arrival overshoot amplitude on each moving axis
  double overshoot_tau_s = 0.15;    // its decay time (cut to zero after 6 tau)
  double overshoot_hz = 3.0;        // its oscillation
  double vibration = 0.0;           // output units, sine plus noise on every axis while moving
  double vibration_hz = 37.0;
  bool temperature = true;  // write a slowly drifting temp_c column
  // Write position,tilt_deg,rotary_deg and only the dwell rows (a positions
  // log for ReadDatasetCsv) instead of the continuous columns.
  bool labelled = false;
  int decimals = 9;  // of vx, vy, vz (fixed point, like acquisition systems)
  uint64_t seed = 1;
  // Real-log shapes (static detection tests):
  bool back_to_back = false;            // no motion: each dwell follows the last at once
  std::vector<double> sigma_factors;    // per position, times sigma (empty: all 1)
  double ar1 = 0.0;                     // lag-1 correlation of the noise (AR(1), variance sigma^2)
  bool time_column = true;              // write time_s (false: a log read with a sample rate)
  double time_resolution_s = 0.0;       // stamps floored to this (repeated stamps); 0: exact
  double gap_at_s = -1.0, gap_s = 0.0;  // rows in [gap_at_s, gap_at_s + gap_s) not written
};

// Where the table stood at a position: arrival (start of the overshoot) to departure.
struct SimulatedDwell {
  double start_s = 0.0, end_s = 0.0;
};

// Calls `sink` with consecutive pieces of the CSV text (header first).
std::vector<SimulatedDwell> SimulateContinuous(const Calibration& truth, const Scheme& scheme,
                                               const ContinuousSimulationOptions& options,
                                               const std::function<void(std::string_view)>& sink);
// An upper bound on the rows SimulateContinuous writes (its duration times
// the sample rate; inf when that overflows): what a caller checks against
// limits::kMaxSimulatedRows before writing.
double ContinuousLogRows(const Scheme& scheme, const ContinuousSimulationOptions& options);
// The whole text (tests).
std::string SimulateContinuousCsv(const Calibration& truth, const Scheme& scheme,
                                  const ContinuousSimulationOptions& options,
                                  std::vector<SimulatedDwell>* dwells = nullptr);
// Streams to a file (atomically, never over an input).
Status WriteContinuousCsv(const std::string& path, const Calibration& truth, const Scheme& scheme,
                          const ContinuousSimulationOptions& options,
                          std::vector<SimulatedDwell>* dwells = nullptr);

}  // namespace abical

#endif  // ABICAL_SIMULATE_H_
