// Internal (not installed): the report's turntable characterisation, the
// fitted table errors with their 1 sigma and the angle errors they give at
// each commanded position (theta_true - theta, psi_true - psi, docs/model.md
// "Angle-dependent errors") with a 1 sigma band from the result's covariance.
#ifndef ABICAL_REPORT_REPORT_TABLE_H_
#define ABICAL_REPORT_REPORT_TABLE_H_

#include <string>
#include <vector>

#include "abical/result.h"

namespace abical {

// The angle error the table makes at one commanded position, in arcsec, and
// its 1 sigma (0 where every table error it depends on is held).
struct TableAngleError {
  double tilt_arcsec = 0.0, tilt_sigma_arcsec = 0.0;
  double rotary_arcsec = 0.0, rotary_sigma_arcsec = 0.0;
};
TableAngleError TableAngleErrorAt(const CalibrationResult& r, double tilt_deg, double rotary_deg);

// The report's section (HTML, with two inline SVG plots when `plots`); empty
// when the result estimates no turntable error.
std::string TableCharacterisationHtml(const CalibrationResult& r, bool plots);

}  // namespace abical

#endif  // ABICAL_REPORT_REPORT_TABLE_H_
