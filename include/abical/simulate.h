// Simulated calibration runs through the one forward model (model.h).
#ifndef ABICAL_SIMULATE_H_
#define ABICAL_SIMULATE_H_

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "abical/dataset.h"
#include "abical/model.h"
#include "abical/scheme.h"
#include "abical/status.h"
#include "abical/thermal_model.h"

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

#endif  // ABICAL_SIMULATE_H_
