// Position schemes: lists of commanded (tilt, rotary) pairs, in degrees.
#ifndef ABICAL_SCHEME_H_
#define ABICAL_SCHEME_H_

#include <string>
#include <vector>

#include "abical/status.h"

namespace abical {

// atan(1/sqrt(2)): the eight gravity directions are the corners of a cube.
constexpr double kOptimalTiltDeg = 35.264389682754654;

struct Position {
  double tilt_deg = 0.0;    // commanded tilt (outer axis, about x_w)
  double rotary_deg = 0.0;  // commanded rotary (inner axis, about z_b)
  // Seconds from the run's reference time t_ref (the mean time of the
  // positions) to this position's mean time: where the linear bias drift
  // (bias_i_dt) enters. 0 when the positions carry no time.
  double dt_s = 0.0;
};

struct Scheme {
  std::string name;  // "eight", "twelve", or the file it came from
  std::vector<Position> positions;
};

// The paper's scheme: (t1, psi) and (t1 + 180, psi), psi = 0, 90, 180, 270.
Scheme EightPositionScheme(double tilt1_deg = kOptimalTiltDeg);
// The classical 12-position tumble of docs/model.md.
Scheme TwelvePositionScheme();

// A scheme YAML:
//   abical_scheme: 1            # optional
//   name: my_design             # optional
//   positions:                  # list of [tilt_deg, rotary_deg]
//     - [35.26, 0]
//     - {tilt_deg: 35.26, rotary_deg: 90}   # this form too
Expected<Scheme> LoadSchemeFile(const std::string& path);
Expected<Scheme> ParseSchemeYaml(const std::string& text, const std::string& source);
// A calibration needs at least this many distinct positions: 12 parameters,
// 3 readings per position (a design may still analyse fewer).
constexpr int kMinCalibrationPositions = 4;
// Positions with different (tilt, rotary), compared exactly.
int DistinctPositions(const Scheme& scheme);
// Refuses a scheme with fewer than kMinCalibrationPositions distinct
// positions; `where` names it (the file) in the message.
Status CheckCalibrationScheme(const Scheme& scheme, const std::string& where);

// "eight" (with tilt1_deg), "twelve", or a path to a scheme YAML.
Expected<Scheme> ResolveScheme(const std::string& spec, double tilt1_deg);
// The YAML text of a scheme (the format above), with optional extra
// top-level lines (e.g. the design criteria) appended verbatim.
std::string SchemeToYaml(const Scheme& scheme, const std::string& extra = "");

}  // namespace abical

#endif  // ABICAL_SCHEME_H_
