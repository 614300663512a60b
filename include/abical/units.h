// People's units, written once: what summary, report, compare, design and the
// command line print next to (or instead of) the file units of docs/model.md.
//
//   parameter  file unit            for people
//   bias_i     output unit          bias_i / scale_i in ug: the acceleration it reads as
//   scale_i    output unit per g    scale_i / (+-nominal_scale) - 1 in ppm, against the
//                                   nominal with the axis' own sign (a reversed axis reads
//                                   as its deviation from -nominal, not as -2e6 ppm)
//   k2_i       output unit per g^2  k2_i / scale_i in ug/g^2
//   angles     rad                  arcsec (misalignments and turntable errors)
//
// The "g" of every row is the g of the scale factors (gravity.unit: the local
// g, or 9.80665 m/s^2). A bias or k2 is read against the fitted scale of its
// own axis, so the people's value is right whatever the output unit (g, mA, V,
// counts, m/s2) and whether or not nominal_scale was given; only the ppm of a
// scale needs the nominal. Layer 0: depends on model.h only.
#ifndef ABICAL_UNITS_H_
#define ABICAL_UNITS_H_

#include <string>

#include "abical/model.h"

namespace abical {

// One parameter value in people's units: "2100.3 ug", "+49.2 ppm", "2.55 arcsec".
struct PeopleValue {
  double value;
  double sigma;
  const char* unit;
};

// The unit of a parameter in files: bias `output_unit`, scale `output_unit/g`,
// k2 `output_unit/g^2`, angles `rad`.
std::string FileUnit(ParamId id, const std::string& output_unit);

// The people's unit of a parameter: "ug", "ppm", "ug/g^2" or "arcsec".
const char* PeopleUnitOf(ParamId id);

// The scale a parameter is read against: the scale of its own axis for a
// bias or k2 (and for a scale, the scale itself: its sign picks +-nominal);
// 1 for angles.
double AxisScaleOf(ParamId id, const Calibration& c);

// People's units per file unit (signed): multiply a change by it. Bias, k2:
// 1e6 / axis_scale; scale: 1e6 / (+-|nominal_scale|, the sign of axis_scale);
// angles: arcsec per rad. A sigma converts with its absolute value.
double PeopleFactorOf(ParamId id, double axis_scale, double nominal_scale);

// The file value that reads as 0 for people: +-|nominal_scale| (the sign of
// axis_scale) for a scale, 0 for everything else.
double PeopleZeroOf(ParamId id, double axis_scale, double nominal_scale);

// A value and its 1 sigma in people's units.
PeopleValue PeopleValueOf(ParamId id, double value, double sigma, double axis_scale,
                          double nominal_scale);
// A change (new - old) and its sigma in people's units: no zero offset.
PeopleValue PeopleChangeOf(ParamId id, double change, double sigma, double axis_scale,
                           double nominal_scale);

// The fixed formats every table uses: value "%+.3f", sigma "%.3f", and
// "value +- sigma unit" ("+2100.300 +- 1.250 ug") for running text.
std::string FormatPeopleNumber(double value);
std::string FormatPeopleSigma(double sigma);
std::string FormatValueSigma(const PeopleValue& p);

// One sentence that says what the people's columns mean ("bias for people:
// bias/scale in ug; scale: (scale/nominal - 1) in ppm against nominal 1.25 mA/g;
// angles in arcsec."), plain text.
std::string PeopleUnitsLegend(const std::string& output_unit, double nominal_scale);

// The output unit and nominal scale of readings fitted against a gravity unit
// (gravity.unit). With gravity.unit m/s2 and the sensor's units left at their
// defaults (output unit "g", nominal scale 1), the readings are taken to be in
// m/s2: output unit "m/s2", nominal 9.80665 m/s2 per g (the g of the scale
// factors is then the standard g). Anything the user gave is kept as given.
struct ReadingUnits {
  std::string output_unit;
  double nominal_scale;
};
ReadingUnits ResolveReadingUnits(const std::string& output_unit, double nominal_scale,
                                 const std::string& gravity_unit);

}  // namespace abical

#endif  // ABICAL_UNITS_H_
