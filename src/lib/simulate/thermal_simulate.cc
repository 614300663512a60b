// Simulated temperature plateaus through the one forward model (model.h),
// with the parameters evaluated at each sample's temperature.
#include <cmath>
#include <limits>

#include "abical/simulate.h"
#include "ingest/csv_text.h"
#include "util/io_util.h"
#include "util/stats.h"

namespace abical {
namespace {

// The position label of plateau temp_c's position k, as its CSV cell: a
// plateau below 0 C starts with '-', which the one text-cell guard
// (CsvTextCell) neutralises like any other formula-leading text.
std::string PlateauCell(double temp_c, size_t k) {
  return CsvTextCell(FormatDouble(temp_c) + "C_" + std::to_string(k + 1));
}

// Calls on_sample(plateau, position, temp_c, v) in file order.
template <typename Fn>
void GenerateThermal(const ThermalTruth& truth, const Scheme& scheme,
                     const std::vector<double>& temps_c, const SimulationOptions& o,
                     double temp_noise_c, Fn&& on_sample) {
  NormalRng rng(o.seed);
  const double sa = o.angle_sigma_arcsec * kArcsecToRad;
  for (size_t t = 0; t < temps_c.size(); ++t) {
    for (size_t k = 0; k < scheme.positions.size(); ++k) {
      const Position& p = scheme.positions[k];
      const double dt = sa * rng.Normal();
      const double dr = sa * rng.Normal();
      for (int s = 0; s < o.samples_per_position; ++s) {
        const double temp = temps_c[t] + temp_noise_c * rng.Normal();
        const Calibration c = truth.thermal.At(truth.base, temp);
        const Eigen::Vector3d clean = PredictOutput<double>(
            c.bias.data(), c.scale.data(), c.mis.data(), c.k2.data(), c.table.data(),
            p.tilt_deg * kDegToRad + dt, p.rotary_deg * kDegToRad + dr);
        Eigen::Vector3d v;
        for (int i = 0; i < 3; ++i) v[i] = clean[i] + o.sigma * rng.Normal();
        on_sample(t, k, temp, v);
      }
    }
  }
}

}  // namespace

void SimulateThermalCsvTo(const ThermalTruth& truth, const Scheme& scheme,
                          const std::vector<double>& temps_c, const SimulationOptions& o,
                          double temp_noise_c, const std::function<void(std::string_view)>& sink) {
  constexpr size_t kPiece = 1 << 20;  // constant memory for any run
  std::string out = "position,tilt_deg,rotary_deg,time_s,temp_c,vx,vy,vz\n";
  out.reserve(kPiece + 512);
  long sample = 0;
  GenerateThermal(truth, scheme, temps_c, o, temp_noise_c,
                  [&](size_t t, size_t k, double temp, const Eigen::Vector3d& v) {
                    const Position& p = scheme.positions[k];
                    out += PlateauCell(temps_c[t], k) + "," + FormatDouble(p.tilt_deg) + "," +
                           FormatDouble(p.rotary_deg) + "," +
                           FormatDouble(static_cast<double>(sample++) / o.sample_rate_hz) + "," +
                           FormatDouble(temp) + "," + FormatDouble(v[0]) + "," +
                           FormatDouble(v[1]) + "," + FormatDouble(v[2]) + "\n";
                    if (out.size() >= kPiece) {
                      sink(out);
                      out.clear();
                    }
                  });
  if (!out.empty()) sink(out);
}

std::string SimulateThermalCsv(const ThermalTruth& truth, const Scheme& scheme,
                               const std::vector<double>& temps_c, const SimulationOptions& o,
                               double temp_noise_c) {
  std::string text;
  SimulateThermalCsvTo(truth, scheme, temps_c, o, temp_noise_c,
                       [&](std::string_view piece) { text.append(piece); });
  return text;
}

Dataset SimulateThermalDataset(const ThermalTruth& truth, const Scheme& scheme,
                               const std::vector<double>& temps_c, const SimulationOptions& o,
                               double temp_noise_c) {
  const size_t np = scheme.positions.size();
  std::vector<RunningStats> stats(temps_c.size() * np);
  std::vector<double> temp_sum(stats.size(), 0.0);
  std::vector<double> temp_min(stats.size(), std::numeric_limits<double>::infinity());
  std::vector<double> temp_max(stats.size(), -std::numeric_limits<double>::infinity());
  GenerateThermal(truth, scheme, temps_c, o, temp_noise_c,
                  [&](size_t t, size_t k, double temp, const Eigen::Vector3d& v) {
                    const size_t i = t * np + k;
                    stats[i].Add(v);
                    temp_sum[i] += temp;
                    temp_min[i] = std::min(temp_min[i], temp);
                    temp_max[i] = std::max(temp_max[i], temp);
                  });
  Dataset d;
  d.source = "simulated";
  long line = 2;
  for (size_t t = 0; t < temps_c.size(); ++t) {
    for (size_t k = 0; k < np; ++k) {
      const size_t i = t * np + k;
      PositionData p;
      p.label = CsvUnquote(PlateauCell(temps_c[t], k));  // as read back
      p.tilt_deg = scheme.positions[k].tilt_deg;
      p.rotary_deg = scheme.positions[k].rotary_deg;
      p.count = stats[i].count;
      p.mean = stats[i].mean;
      p.stddev = stats[i].Stddev();
      p.temp_mean_c = temp_sum[i] / static_cast<double>(p.count);
      p.temp_min_c = temp_min[i];
      p.temp_max_c = temp_max[i];
      p.time_first_s = p.time_last_s = NAN;
      p.first_line = line;
      line += p.count;
      p.last_line = line - 1;
      d.positions.push_back(p);
      d.total_samples += p.count;
    }
  }
  return d;
}

}  // namespace abical
