// The text summary of a calibration for people: units people read (ug, ppm,
// arcsec), each with its 1 sigma.
#ifndef ABICAL_SUMMARY_H_
#define ABICAL_SUMMARY_H_

#include <string>

#include "abical/result.h"

namespace abical {

std::string FormatSummary(const CalibrationResult& r);

// One parameter value in people's units: "2100.3 ug", "+49.2 ppm", "2.55 arcsec".
struct PeopleValue {
  double value;
  double sigma;
  const char* unit;
};
PeopleValue ToPeopleUnits(const CalibrationResult& r, ParamId id);

}  // namespace abical

#endif  // ABICAL_SUMMARY_H_
