// Temperature plateaus of a dataset (plateaus.cc; internal).
#ifndef ABICAL_INGEST_PLATEAUS_H_
#define ABICAL_INGEST_PLATEAUS_H_

#include <vector>

#include "abical/ingest.h"
#include "abical/model.h"
#include "abical/status.h"

namespace abical {

// Groups positions into plateaus: sorted by mean temperature, a gap larger
// than `tolerance_c` starts a new plateau. `plateau_of` (optional) gets each
// position's plateau index. Fails, naming the position and its line, when a
// position has no temp_c.
Expected<std::vector<ThermalPlateau>> FindPlateaus(const Dataset& data, double tolerance_c,
                                                   std::vector<int>* plateau_of = nullptr);

}  // namespace abical

#endif  // ABICAL_INGEST_PLATEAUS_H_
