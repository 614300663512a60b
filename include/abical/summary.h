// The text summary of a calibration for people: units people read (ug, ppm,
// arcsec; units.h), each with its 1 sigma.
#ifndef ABICAL_SUMMARY_H_
#define ABICAL_SUMMARY_H_

#include <string>

#include "abical/result.h"
#include "abical/units.h"

namespace abical {

std::string FormatSummary(const CalibrationResult& r);

// Parameter `id` of `r` and its 1 sigma in people's units (units.h): "2100.3
// ug", "+49.2 ppm", "2.55 arcsec".
PeopleValue ToPeopleUnits(const CalibrationResult& r, ParamId id);
// What `value` of parameter `id` would read as in `r`'s people's units (a QA
// limit, say): a bias or k2 at `r`'s scale of its axis.
PeopleValue ToPeopleUnitsAt(const CalibrationResult& r, ParamId id, double value);

// A position's fitted gravity direction (gravity_norm) for people:
// "(+0.57735, -0.57735, +0.57735)".
std::string FormatDirection(const Eigen::Vector3d& d);

}  // namespace abical

#endif  // ABICAL_SUMMARY_H_
