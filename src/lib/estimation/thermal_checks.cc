// The thermal fit's refusals and warnings before and after its solve: the
// orders it accepts, the plateaus they need, held k2, drifting positions.
#include "estimation/thermal_checks.h"

#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "util/io_util.h"

namespace abical {

std::string DescribeNull(const NullDirection& d, const std::vector<ThermalColumn>& cols) {
  std::string s;
  for (const auto& [c, w] : d.components) {
    if (std::abs(w) < 0.05) continue;
    char buf[32];
    std::snprintf(buf, sizeof buf, " %+.2f", w);
    s += (s.empty() ? "" : ", ") + cols[c].name + buf;
  }
  return s;
}

// A k2 held as unobservable cannot carry thermal terms.
Status RefuseHeldThermalK2(const ObservabilityCheck& check, const ThermalOrders& orders,
                           const std::string& source) {
  for (size_t i = 0; i < check.unobservable.size(); ++i) {
    if (BlockOf(check.unobservable[i]) == Block::kK2 && orders.k2 > 0) {
      return Unobservable(source + ": " + check.messages[i] +
                          "; its thermal terms (thermal.k2) cannot be estimated either");
    }
  }
  return Status::Ok();
}

// The orders a thermal fit accepts.
Status CheckOrders(const Dataset& data, const FullFitOptions& fo, const ThermalOrders& orders) {
  if (!orders.Any()) {
    return InvalidInput(data.source +
                        ": a thermal fit needs at least one group of order >= 1 "
                        "(thermal.bias/scale/mis/k2 or --thermal bias:1,...)");
  }
  if (orders.Max() > kMaxThermalOrder) {
    return InvalidInput("thermal orders must be 0.." + std::to_string(kMaxThermalOrder));
  }
  if (orders.k2 > 0 && !fo.nonlinearity) {
    return InvalidInput(data.source +
                        ": thermal k2 terms need k2 estimated "
                        "(model.nonlinearity / --nonlinearity)");
  }

  return Status::Ok();
}

// Observability in temperature: order n needs n + 1 distinct plateaus.
Status RefuseFewPlateaus(const Dataset& data, const ThermalOrders& orders,
                         const std::vector<ThermalPlateau>& plateaus, double tolerance_c) {
  const int num_plateaus = static_cast<int>(plateaus.size());

  std::string temps;
  for (const ThermalPlateau& p : plateaus)
    temps += (temps.empty() ? "" : ", ") + FormatDouble(std::round(p.temp_c * 10) / 10);
  std::vector<std::string> refusals;
  for (auto [name, n] : {std::pair{"bias", orders.bias}, std::pair{"scale", orders.scale},
                         std::pair{"mis", orders.mis}, std::pair{"k2", orders.k2}}) {
    if (n + 1 > num_plateaus) {
      refusals.push_back(
          data.source + ": thermal " + name + " order " + std::to_string(n) + " needs " +
          std::to_string(n + 1) + " distinct temperature plateaus, the data has " +
          std::to_string(num_plateaus) + " (" + temps + " degC, plateaus closer than " +
          FormatDouble(tolerance_c) + " degC merged): lower the order (--thermal) or add plateaus");
    }
  }
  if (!refusals.empty()) return Unobservable(JoinLines(refusals));
  return Status::Ok();
}

// A warning for each position whose temperature drifted beyond the limit.
std::vector<std::string> DriftWarnings(const Dataset& data, const ThermalOptions& to) {
  std::vector<std::string> out;
  for (const PositionData& d : data.positions) {
    const double drift = d.temp_max_c - d.temp_min_c;
    if (drift > to.max_drift_c) {
      out.push_back(data.source + ":" + std::to_string(d.first_line) + "-" +
                    std::to_string(d.last_line) + ": position '" + d.label +
                    "': temperature drifted " + FormatDouble(std::round(drift * 100) / 100) +
                    " degC during its dwell (limit thermal.max_drift_c = " +
                    FormatDouble(to.max_drift_c) + "); its mean is used");
    }
  }
  return out;
}

}  // namespace abical
