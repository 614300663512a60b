// A simulated continuous log: the table dwells at each position of a scheme
// and moves between them (cosine ramps, a damped overshoot at arrival,
// vibration while moving), the triad sampled throughout through the one
// forward model (model.h). Streams its text, so a log of any length takes
// bounded memory.
#ifndef ABICAL_SIMULATE_CONTINUOUS_H_
#define ABICAL_SIMULATE_CONTINUOUS_H_

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "abical/model.h"
#include "abical/scheme.h"
#include "abical/status.h"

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

#endif  // ABICAL_SIMULATE_CONTINUOUS_H_
