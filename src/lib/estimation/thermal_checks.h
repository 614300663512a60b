// The thermal fit's checks of its orders, plateaus and held k2, and its drift
// warnings (thermal_checks.cc; internal).
#ifndef ABICAL_ESTIMATION_THERMAL_CHECKS_H_
#define ABICAL_ESTIMATION_THERMAL_CHECKS_H_

#include <string>
#include <vector>

#include "abical/ingest.h"
#include "abical/model.h"
#include "abical/options.h"
#include "abical/status.h"
#include "estimation/fit.h"
#include "model/observability.h"

namespace abical {

// One column of the joint Jacobian / covariance: a parameter in a block.
struct ThermalColumn {
  int block = 0;
  int index = 0;
  std::string name;
};

// The main components of a null direction of the joint Jacobian, by name.
std::string DescribeNull(const NullDirection& d, const std::vector<ThermalColumn>& cols);

// A k2 held as unobservable cannot carry thermal terms.
Status RefuseHeldThermalK2(const ObservabilityCheck& check, const ThermalOrders& orders,
                           const std::string& source);

// The orders a thermal fit accepts.
Status CheckOrders(const Dataset& data, const FullFitOptions& fo, const ThermalOrders& orders);

// Observability in temperature: order n needs n + 1 distinct plateaus.
Status RefuseFewPlateaus(const Dataset& data, const ThermalOrders& orders,
                         const std::vector<ThermalPlateau>& plateaus, double tolerance_c);

// A warning for each position whose temperature drifted beyond the limit.
std::vector<std::string> DriftWarnings(const Dataset& data, const ThermalOptions& to);

}  // namespace abical

#endif  // ABICAL_ESTIMATION_THERMAL_CHECKS_H_
