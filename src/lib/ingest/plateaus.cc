// Temperature plateaus of a dataset: its positions grouped by mean temperature.
#include "ingest/plateaus.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>
#include <vector>

namespace abical {

Expected<std::vector<ThermalPlateau>> FindPlateaus(const Dataset& data, double tolerance_c,
                                                   std::vector<int>* plateau_of) {
  const int n = static_cast<int>(data.positions.size());
  for (const PositionData& p : data.positions) {
    if (!std::isfinite(p.temp_mean_c)) {
      return InvalidInput(data.source + ":" + std::to_string(p.first_line) + ": position '" +
                          p.label +
                          "' has no temp_c: a thermal fit needs the temperature of every "
                          "position (a temp_c column)");
    }
  }
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return data.positions[a].temp_mean_c < data.positions[b].temp_mean_c;
  });
  std::vector<ThermalPlateau> plateaus;
  std::vector<int> of(n, 0);
  double last = -INFINITY;
  for (int k : order) {
    const PositionData& p = data.positions[k];
    if (plateaus.empty() || p.temp_mean_c - last > tolerance_c) plateaus.push_back({});
    ThermalPlateau& pl = plateaus.back();
    pl.temp_c += p.temp_mean_c;
    ++pl.positions;
    pl.max_drift_c = std::max(pl.max_drift_c, p.temp_max_c - p.temp_min_c);
    of[k] = static_cast<int>(plateaus.size()) - 1;
    last = p.temp_mean_c;
  }
  for (ThermalPlateau& pl : plateaus) pl.temp_c /= pl.positions;
  if (plateau_of) *plateau_of = of;
  return plateaus;
}

}  // namespace abical
