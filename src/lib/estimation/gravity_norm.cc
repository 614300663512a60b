// The gravity-norm fit's fixed parts: its parameters and gauge, the g of its
// scale factors, the readings' units, and the |f| check of a calibration.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "abical/model.h"
#include "estimation/gravity_fit.h"
#include "util/io_util.h"

namespace abical {

const std::vector<ParamId>& GravityNormEstimated() {
  static const std::vector<ParamId> ids = {pid::kBiasX,  pid::kBiasY,  pid::kBiasZ,
                                           pid::kScaleX, pid::kScaleY, pid::kScaleZ,
                                           pid::kMisYX,  pid::kMisZX,  pid::kMisZY};
  return ids;
}

const std::vector<ParamId>& GravityNormHeld() {
  static const std::vector<ParamId> ids = {pid::kMisXY, pid::kMisXZ, pid::kMisYZ};
  return ids;
}

double GravityNormG(const GravityOptions& g) {
  return g.unit == "m/s2" ? g.local / kStandardGravityMs2 : g.local;
}

double GravityUnitMs2(const GravityOptions& g) {
  return g.unit == "m/s2" ? kStandardGravityMs2 : 0.0;
}
// What the gauge of the gravity-norm fit means, for people.
std::string GaugeWarning(const GravityFitOptions& options) {
  return "gravity_norm: the body frame is the instrument's own (x along the x input axis, y in "
         "the plane of the x and y input axes), so mis_xy, mis_xz and mis_yz are 0 by "
         "definition, not measured; the orientation of the triad against a mounting frame is "
         "not determined, and the scales are per " +
         std::string(options.gravity.unit == "m/s2" ? "9.80665 m/s^2"
                                                    : "g of the given local gravity") +
         " (local gravity " + FormatDouble(options.gravity.local) + " " + options.gravity.unit +
         ", an input: it cannot be estimated); |f| cannot see the sign of an axis either, so every "
         "scale is positive by this convention: an axis mounted reversed reads with a positive "
         "scale (and, with one or three reversed, the instrument frame is mirrored); the magnitude "
         "of the corrected readings is right either way";
}

// The readings' units as units.h resolves them: with gravity.unit m/s2 and
// the sensor's units left at their defaults, the readings are in m/s2.
void SetReadingUnits(const GravityFitOptions& options, CalibrationResult* out) {
  const ReadingUnits units =
      ResolveReadingUnits(options.output_unit, options.nominal_scale, options.gravity.unit);
  out->output_unit = units.output_unit;
  out->nominal_scale = units.nominal_scale;
}

NormCheck CheckGravityNorm(const Calibration& c, const std::vector<Eigen::Vector3d>& samples,
                           const GravityOptions& gravity) {
  NormCheck out;
  const double g = GravityNormG(gravity);
  double ss = 0.0;
  for (const auto& v : samples) {
    const double e = CorrectReading(c, v).norm() - g;
    ss += e * e;
    out.max_abs_g = std::max(out.max_abs_g, std::abs(e));
  }
  out.samples = static_cast<long>(samples.size());
  if (out.samples > 0) out.rms_g = std::sqrt(ss / static_cast<double>(out.samples));
  const double unit = GravityUnitMs2(gravity);
  out.rms_ms2 = out.rms_g * unit;
  out.max_abs_ms2 = out.max_abs_g * unit;
  return out;
}

}  // namespace abical
