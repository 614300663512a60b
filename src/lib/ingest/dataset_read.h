// The positions-CSV reader, also for pre-segmented logs whose orientations
// are unknown (no angle columns; tilt_deg and rotary_deg are then ignored).
#ifndef ABICAL_INGEST_DATASET_READ_H_
#define ABICAL_INGEST_DATASET_READ_H_

#include <string>

#include "abical/ingest.h"
#include "abical/status.h"

namespace abical {

enum class PositionAngles {
  kRequired,  // tilt_deg, rotary_deg: a turntable's positions
  kIgnored,   // a pre-segmented tumble: each position's orientation is unknown
};

Expected<Dataset> ReadPositionsCsv(const std::string& path, PositionAngles angles,
                                   const CsvColumns& columns = {});
Expected<Dataset> ParsePositionsCsv(const std::string& text, const std::string& source,
                                    PositionAngles angles);

}  // namespace abical

#endif  // ABICAL_INGEST_DATASET_READ_H_
