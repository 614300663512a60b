/// \file
/// The measurement model of docs/model.md, written once.
///
/// Turntable:  f_b = Rz(psi_t)^T Ry(rotary_nonorth)^T Rx(theta_t)^T
/// \verbatim
///                   Rz(tilt_axis_level)^T (0, 1, 0)^T            [g]
///             theta_t = theta + tilt_zero + tilt_scale theta
///                       + tilt_h1c cos(theta) + tilt_h1s sin(theta)
///             psi_t   = psi + rotary_scale psi
///                       + rotary_h1c cos(psi) + rotary_h1s sin(psi)
/// \endverbatim
/// Triad:      v_i = bias_i + scale_i (u_i . f_b) + k2_i (u_i . f_b)^2
/// \verbatim
///                   + bias_i_dt (t - t_ref)     (linear bias drift, optional)
/// \endverbatim
/// Input axes: u_x = ( cos(mis_xy) cos(mis_xz), sin(mis_xy) cos(mis_xz), sin(mis_xz) )
/// \verbatim
///             u_y = ( sin(mis_yx) cos(mis_yz), cos(mis_yx) cos(mis_yz), sin(mis_yz) )
///             u_z = ( sin(mis_zx) cos(mis_zy), sin(mis_zy), cos(mis_zx) cos(mis_zy) )
/// \endverbatim
///
/// The templates take double or ceres::Jet; the simulator, the fits, the
/// Jacobians and the design analysis all call these and nothing else.
#ifndef ABICAL_MODEL_H_
#define ABICAL_MODEL_H_

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "abical/status.h"

namespace abical {

/// Parameter blocks, by meaning.
enum class Block {
  kBias = 0,  ///< bias_x, bias_y, bias_z
  kScale,     ///< scale_x, scale_y, scale_z
  kMis,       ///< the six misalignments mis_xy .. mis_zy
  kK2,        ///< k2_x, k2_y, k2_z
  kTable,     ///< the nine turntable errors
  kDrift      ///< bias_x_dt, bias_y_dt, bias_z_dt
};
constexpr int kNumBlocks = 6;  ///< the number of blocks
/// The blocks of the static model (no time): what the thermal and gravity-norm
/// fits take; the drift block follows them.
constexpr int kNumStaticBlocks = 5;
/// The parameters in block `b`: 6 for kMis, 9 for kTable, 3 otherwise.
constexpr int BlockSize(Block b) { return b == Block::kMis ? 6 : b == Block::kTable ? 9 : 3; }

/// Every parameter of docs/model.md in its canonical order (the order of result
/// files and covariance matrices).
constexpr int kNumParams = 27;
constexpr int kNumStaticParams = 24;  ///< all but the drift: bias .. rotary_h1s
constexpr int kNumTable = 9;         ///< the turntable errors: three constants, six angle-dependent
constexpr int kNumDrift = 3;         ///< bias_x_dt, bias_y_dt, bias_z_dt
constexpr int kNumTriadLinear = 12;  ///< bias, scale, mis: the paper's 12

/// A parameter's identity. A type of its own, so that a column index of some
/// matrix cannot be passed where a parameter is meant: the conversions are
/// explicit (Index, ParamFromIndex).
enum class ParamId : int {
  kBiasX = 0,      ///< bias_x, output units
  kBiasY,          ///< bias_y, output units
  kBiasZ,          ///< bias_z, output units
  kScaleX,         ///< scale_x, output units per g
  kScaleY,         ///< scale_y, output units per g
  kScaleZ,         ///< scale_z, output units per g
  kMisXY,          ///< mis_xy, rad
  kMisXZ,          ///< mis_xz, rad
  kMisYX,          ///< mis_yx, rad
  kMisYZ,          ///< mis_yz, rad
  kMisZX,          ///< mis_zx, rad
  kMisZY,          ///< mis_zy, rad
  kK2X,            ///< k2_x, output units per g^2
  kK2Y,            ///< k2_y, output units per g^2
  kK2Z,            ///< k2_z, output units per g^2
  kTiltZero,       ///< tilt_zero, rad
  kTiltAxisLevel,  ///< tilt_axis_level, rad
  kRotaryNonorth,  ///< rotary_nonorth, rad
  kTiltScale,      ///< tilt_scale, rad/rad
  kRotaryScale,    ///< rotary_scale, rad/rad
  kTiltH1c,        ///< tilt_h1c, rad
  kTiltH1s,        ///< tilt_h1s, rad
  kRotaryH1c,      ///< rotary_h1c, rad
  kRotaryH1s,      ///< rotary_h1s, rad
  kBiasXDt,        ///< bias_x_dt: linear bias drift in time, output units per second, about t_ref
  kBiasYDt,        ///< bias_y_dt, output units per second
  kBiasZDt,        ///< bias_z_dt, output units per second
};
/// Position of the parameter in the canonical order (0 .. kNumParams-1).
constexpr int Index(ParamId id) { return static_cast<int>(id); }
/// The parameter at canonical position i; i must be in [0, kNumParams).
constexpr ParamId ParamFromIndex(int i) { return static_cast<ParamId>(i); }
/// The parameter k places after `id` in canonical order (bias_x + 1 = bias_y);
/// the result must be a parameter.
constexpr ParamId operator+(ParamId id, int k) { return ParamFromIndex(Index(id) + k); }
/// Every parameter in canonical order: for (ParamId id : AllParams()) ...
const std::array<ParamId, kNumParams>& AllParams();
/// The paper's 12 (bias, scale, mis) in canonical order.
const std::array<ParamId, kNumTriadLinear>& TriadLinearParams();

/// Name <-> id <-> (block, index in block): the one table that knows.
/// ParamName: the docs/model.md name ("bias_x", "tilt_zero", ...).
const char* ParamName(ParamId id);
/// The id of a docs/model.md name; nullopt for anything else.
std::optional<ParamId> ParamIdFromName(const std::string& name);
Block BlockOf(ParamId id);     ///< the block `id` belongs to
int IndexInBlock(ParamId id);  ///< `id`'s index within its block
/// The parameter at `index_in_block` (0 .. BlockSize(b) - 1) of block `b`.
ParamId ParamOf(Block b, int index_in_block);
/// Is the parameter an angle (radians in files, arcseconds for people)? The
/// step-size errors (tilt_scale, rotary_scale, rad/rad) count as angles here
/// (no output units) but are read by people in ppm: IsStepSize.
bool IsAngle(ParamId id);
/// Is the parameter a step-size error (tilt_scale, rotary_scale: ppm for people)?
bool IsStepSize(ParamId id);
/// The nine turntable errors in canonical order.
const std::array<ParamId, kNumTable>& TableParams();
/// The three drift parameters bias_x_dt, bias_y_dt, bias_z_dt.
const std::array<ParamId, kNumDrift>& DriftParams();
/// Convenience ids (the enumerators under their historical short names).
namespace pid {
///@{
/// The ParamId enumerator of the same name.
constexpr ParamId kBiasX = ParamId::kBiasX, kBiasY = ParamId::kBiasY, kBiasZ = ParamId::kBiasZ;
constexpr ParamId kScaleX = ParamId::kScaleX, kScaleY = ParamId::kScaleY,
                  kScaleZ = ParamId::kScaleZ;
constexpr ParamId kMisXY = ParamId::kMisXY, kMisXZ = ParamId::kMisXZ, kMisYX = ParamId::kMisYX,
                  kMisYZ = ParamId::kMisYZ, kMisZX = ParamId::kMisZX, kMisZY = ParamId::kMisZY;
constexpr ParamId kK2X = ParamId::kK2X, kK2Y = ParamId::kK2Y, kK2Z = ParamId::kK2Z;
constexpr ParamId kTiltZero = ParamId::kTiltZero, kTiltAxisLevel = ParamId::kTiltAxisLevel,
                  kRotaryNonorth = ParamId::kRotaryNonorth;
constexpr ParamId kTiltScale = ParamId::kTiltScale, kRotaryScale = ParamId::kRotaryScale;
constexpr ParamId kTiltH1c = ParamId::kTiltH1c, kTiltH1s = ParamId::kTiltH1s,
                  kRotaryH1c = ParamId::kRotaryH1c, kRotaryH1s = ParamId::kRotaryH1s;
constexpr ParamId kBiasXDt = ParamId::kBiasXDt, kBiasYDt = ParamId::kBiasYDt,
                  kBiasZDt = ParamId::kBiasZDt;
///@}
}  // namespace pid

/// A full set of model parameters, stored by block. Default = ideal sensor on
/// an ideal table: unit scale, everything else zero.
struct Calibration {
  std::array<double, 3> bias{0.0, 0.0, 0.0};   ///< output units
  std::array<double, 3> scale{1.0, 1.0, 1.0};  ///< output units per g
  std::array<double, 6> mis{};                 ///< rad: xy xz yx yz zx zy
  std::array<double, 3> k2{0.0, 0.0, 0.0};     ///< output units per g^2
  std::array<double, kNumTable> table{};       ///< rad: tilt_zero,
                                               ///< tilt_axis_level,
                                               ///< rotary_nonorth, tilt_scale,
                                               ///< rotary_scale (rad/rad),
                                               ///< tilt_h1c, tilt_h1s,
                                               ///< rotary_h1c, rotary_h1s
  std::array<double, 3> drift{0.0, 0.0, 0.0};  ///< output units per second: bias_i_dt
  /// The first parameter of block `b` (BlockSize(b) consecutive doubles).
  double* BlockData(Block b);
  /// The first parameter of block `b` (BlockSize(b) consecutive doubles).
  const double* BlockData(Block b) const;
  /// The value of parameter `id`, file units.
  double Get(ParamId id) const { return BlockData(BlockOf(id))[IndexInBlock(id)]; }
  /// Sets parameter `id` to `v`, file units.
  void Set(ParamId id, double v) { BlockData(BlockOf(id))[IndexInBlock(id)] = v; }
  /// Every parameter in canonical order, file units.
  std::array<double, kNumParams> ToArray() const;
};

constexpr double kPi = 3.14159265358979323846;         ///< pi
constexpr double kDegToRad = kPi / 180.0;              ///< rad per deg
constexpr double kRadToArcsec = 180.0 / kPi * 3600.0;  ///< arcsec per rad
constexpr double kArcsecToRad = 1.0 / kRadToArcsec;    ///< rad per arcsec

/// A 3-vector of double or ceres::Jet.
template <typename T>
using Vec3 = Eigen::Matrix<T, 3, 1>;
/// A 3 x 3 matrix of double or ceres::Jet.
template <typename T>
using Mat3 = Eigen::Matrix<T, 3, 3>;

/// The tilt angle the table reaches (docs/model.md, "Angle-dependent
/// errors") for the commanded `tilt_rad`, rad, with the nine turntable errors
/// `table` (tilt_zero, tilt_scale and the tilt harmonics enter).
template <typename T>
T TrueTiltAngle(const T& tilt_rad, const T* table) {
  using std::cos;
  using std::sin;
  return tilt_rad + table[0] + table[3] * tilt_rad + table[5] * cos(tilt_rad) +
         table[6] * sin(tilt_rad);
}
/// The rotary angle the table reaches for the commanded `rotary_rad`, rad
/// (rotary_scale and the rotary harmonics of `table`).
template <typename T>
T TrueRotaryAngle(const T& rotary_rad, const T* table) {
  using std::cos;
  using std::sin;
  return rotary_rad + table[4] * rotary_rad + table[7] * cos(rotary_rad) +
         table[8] * sin(rotary_rad);
}

/// Specific force in the body frame, in g, for the angles the table reaches
/// (tilt a, rotary p) and its axis errors g = tilt_axis_level, e = rotary_nonorth.
template <typename T>
Vec3<T> SpecificForceAtTrueAngles(const T& a, const T& p, const T& g, const T& e) {
  using std::cos;
  using std::sin;
  /// Rz(g)^T (0,1,0) = (sin g, cos g, 0)
  Vec3<T> f(sin(g), cos(g), T(0.0));
  /// Rx(a)^T f: (x, c y + s z, -s y + c z)
  const T ca = cos(a), sa = sin(a);
  f = Vec3<T>(f[0], ca * f[1] + sa * f[2], -sa * f[1] + ca * f[2]);
  /// Ry(e)^T f: (c x - s z, y, s x + c z)
  const T ce = cos(e), se = sin(e);
  f = Vec3<T>(ce * f[0] - se * f[2], f[1], se * f[0] + ce * f[2]);
  /// Rz(p)^T f: (c x + s y, -s x + c y, z)
  const T cp = cos(p), sp = sin(p);
  return Vec3<T>(cp * f[0] + sp * f[1], -sp * f[0] + cp * f[1], f[2]);
}

/// Specific force in the body frame, in g, for the commanded angles and the
/// nine turntable errors `table` (canonical order: tilt_zero, tilt_axis_level,
/// rotary_nonorth, tilt_scale, rotary_scale, tilt_h1c, tilt_h1s, rotary_h1c,
/// rotary_h1s).
template <typename T>
Vec3<T> SpecificForceBody(const T& tilt_rad, const T& rotary_rad, const T* table) {
  return SpecificForceAtTrueAngles(TrueTiltAngle(tilt_rad, table),
                                   TrueRotaryAngle(rotary_rad, table), table[1], table[2]);
}

/// Rows are the unit input axes u_x, u_y, u_z in the body frame.
template <typename T>
Mat3<T> InputAxes(const T* mis) {
  using std::cos;
  using std::sin;
  const T& xy = mis[0];
  const T& xz = mis[1];
  const T& yx = mis[2];
  const T& yz = mis[3];
  const T& zx = mis[4];
  const T& zy = mis[5];
  Mat3<T> u;
  u << cos(xy) * cos(xz), sin(xy) * cos(xz), sin(xz),  ///<
      sin(yx) * cos(yz), cos(yx) * cos(yz), sin(yz),   ///<
      sin(zx) * cos(zy), sin(zy), cos(zx) * cos(zy);
  return u;
}

/// v = bias + scale .* p + k2 .* p.^2 with p = U f_b.
template <typename T>
Vec3<T> TriadOutput(const T* bias, const T* scale, const T* mis, const T* k2,
                    const Vec3<T>& f_body_g) {
  const Vec3<T> p = InputAxes(mis) * f_body_g;
  Vec3<T> v;
  for (int i = 0; i < 3; ++i) {
    v[i] = bias[i] + scale[i] * p[i] + k2[i] * p[i] * p[i];
  }
  return v;
}

/// K = diag(scale) U, the matrix of the paper's linear model.
template <typename T>
Mat3<T> KMatrix(const T* scale, const T* mis) {
  Mat3<T> k = InputAxes(mis);
  for (int i = 0; i < 3; ++i) k.row(i) *= scale[i];
  return k;
}

/// The whole forward model for one commanded position.
template <typename T>
Vec3<T> PredictOutput(const T* bias, const T* scale, const T* mis, const T* k2, const T* table,
                      const T& tilt_rad, const T& rotary_rad) {
  return TriadOutput(bias, scale, mis, k2, SpecificForceBody(tilt_rad, rotary_rad, table));
}

/// Double precision over a Calibration: the specific force in the body frame,
/// g, at the commanded angles (deg).
Eigen::Vector3d SpecificForceBody(const Calibration& c, double tilt_deg, double rotary_deg);
/// Double precision over a Calibration: the output at the commanded angles
/// (deg), output units. Without a time the drift block does not enter (t = t_ref).
Eigen::Vector3d PredictOutput(const Calibration& c, double tilt_deg, double rotary_deg);
/// With the drift: + bias_i_dt * dt_s, dt_s = t - t_ref in seconds.
Eigen::Vector3d PredictOutput(const Calibration& c, double tilt_deg, double rotary_deg,
                              double dt_s);

/// The linear model of the paper: v = K f_b + V0, K = diag(scale) U.
Eigen::Matrix3d KFromCalibration(const Calibration& c);
/// Exact inverse: scale_i = +-|K_i|, u_i = K_i / scale_i, angles by
/// asin/atan2. Sets bias, scale and mis only. Fails (returns false) when a row
/// of K is zero.
///
/// Sign branch: (scale_i, u_i) and (-scale_i, -u_i) give the same row K_i, i.e.
/// (s, atan2 angle a, asin angle b) ~ (-s, a + pi, -b). The branch returned is
/// the one with the atan2 angle in (-pi/2, pi/2] (the input axis' own body
/// component of u_i positive): a reversed axis comes back as a negative scale
/// with small misalignments, never as +|s| with a misalignment near 180 deg.
bool CalibrationFromK(const Eigen::Matrix3d& K, const Eigen::Vector3d& V0, Calibration* c);

/// True when every axis of `c` is on CalibrationFromK's branch: the atan2
/// angles (mis_xy, mis_yx, mis_zx) in (-pi/2, pi/2] and the asin angles
/// (mis_xz, mis_yz, mis_zy) in [-pi/2, pi/2].
bool OnCanonicalBranch(const Calibration& c);

/// Moves `c` onto that branch without changing K, bias, k2 or the table
/// (k2 is unchanged: p_i and scale_i flip together, k2_i p_i^2 does not), and
/// returns the diagonal of d(new parameters)/d(old) over kNumParams, so that a
/// covariance follows as D C D: per axis, scale_i and the asin angle change
/// sign when the axis flips (the asin angle also when it was beyond +-pi/2),
/// the atan2 angle only moves by a multiple of pi. All ones (and `c`
/// untouched) when `c` is already canonical.
Eigen::Matrix<double, kNumParams, 1> CanonicalizeAxisSigns(Calibration* c);

/// Readings back to specific force in the body frame [g]: first order
/// a = K^-1 (v - V0), and exactly per axis when k2 != 0 (the root of the
/// quadratic nearest the linear one).
Eigen::Vector3d CorrectReading(const Calibration& c, const Eigen::Vector3d& v);

}  // namespace abical

// =============================================================================
/// \file
/// \details People's units, written once: what summary, report, compare, design and the
/// command line print next to (or instead of) the file units of docs/model.md.
///
/// \verbatim
///   parameter  file unit            for people
///   bias_i     output unit          bias_i / scale_i in ug: the acceleration it reads as
///   scale_i    output unit per g    scale_i / (+-nominal_scale) - 1 in ppm, against the
///                                   nominal with the axis' own sign (a reversed axis reads
///                                   as its deviation from -nominal, not as -2e6 ppm)
///   k2_i       output unit per g^2  k2_i / scale_i in ug/g^2
///   angles     rad                  arcsec (misalignments and turntable errors)
/// \endverbatim
///
/// The "g" of every row is the g of the scale factors (gravity.unit: the local
/// g, or 9.80665 m/s^2). A bias or k2 is read against the fitted scale of its
/// own axis, so the people's value is right whatever the output unit (g, mA, V,
/// counts, m/s2) and whether or not nominal_scale was given; only the ppm of a
/// scale needs the nominal. Layer 0: depends on model.h only.
// =============================================================================
namespace abical {

/// One parameter value in people's units: "2100.3 ug", "+49.2 ppm", "2.55 arcsec".
struct PeopleValue {
  double value;      ///< the value, people's units
  double sigma;      ///< its 1 sigma, people's units
  const char* unit;  ///< "ug", "ppm", "ug/g^2" or "arcsec" (a static string)
};

/// The unit of a parameter in files: bias `output_unit`, scale `output_unit/g`,
/// k2 `output_unit/g^2`, angles `rad`.
std::string FileUnit(ParamId id, const std::string& output_unit);

/// The people's unit of a parameter: "ug", "ppm", "ug/g^2" or "arcsec".
const char* PeopleUnitOf(ParamId id);

/// The scale a parameter is read against: the scale of its own axis for a
/// bias or k2 (and for a scale, the scale itself: its sign picks +-nominal);
/// 1 for angles.
double AxisScaleOf(ParamId id, const Calibration& c);

/// People's units per file unit (signed): multiply a change by it. Bias, k2:
/// 1e6 / axis_scale; scale: 1e6 / (+-|nominal_scale|, the sign of axis_scale);
/// angles: arcsec per rad. A sigma converts with its absolute value.
double PeopleFactorOf(ParamId id, double axis_scale, double nominal_scale);

/// The file value that reads as 0 for people: +-|nominal_scale| (the sign of
/// axis_scale) for a scale, 0 for everything else.
double PeopleZeroOf(ParamId id, double axis_scale, double nominal_scale);

/// A value and its 1 sigma in people's units.
PeopleValue PeopleValueOf(ParamId id, double value, double sigma, double axis_scale,
                          double nominal_scale);
/// A change (new - old) and its sigma in people's units: no zero offset.
PeopleValue PeopleChangeOf(ParamId id, double change, double sigma, double axis_scale,
                           double nominal_scale);

/// The fixed formats every table uses: a value as "%+.3f".
std::string FormatPeopleNumber(double value);
/// A sigma as "%.3f".
std::string FormatPeopleSigma(double sigma);
/// "value +- sigma unit" ("+2100.300 +- 1.250 ug") for running text.
std::string FormatValueSigma(const PeopleValue& p);

/// One sentence that says what the people's columns mean ("bias for people:
/// bias/scale in ug; scale: (scale/nominal - 1) in ppm against nominal 1.25 mA/g;
/// angles in arcsec."), plain text.
std::string PeopleUnitsLegend(const std::string& output_unit, double nominal_scale);

/// The output unit and nominal scale of readings fitted against a gravity unit
/// (gravity.unit). With gravity.unit m/s2 and the sensor's units left at their
/// defaults (output unit "g", nominal scale 1), the readings are taken to be in
/// m/s2: output unit "m/s2", nominal 9.80665 m/s2 per g (the g of the scale
/// factors is then the standard g). Anything the user gave is kept as given.
struct ReadingUnits {
  std::string output_unit;  ///< the readings' unit
  double nominal_scale;     ///< output units per g
};
/// The ReadingUnits of a config's sensor.output_unit, sensor.nominal_scale
/// and gravity.unit (see ReadingUnits).
ReadingUnits ResolveReadingUnits(const std::string& output_unit, double nominal_scale,
                                 const std::string& gravity_unit);

}  // namespace abical

// =============================================================================
/// \file
/// \details Position schemes: lists of commanded (tilt, rotary) pairs, in degrees.
// =============================================================================
namespace abical {

/// atan(1/sqrt(2)): the eight gravity directions are the corners of a cube.
constexpr double kOptimalTiltDeg = 35.264389682754654;

/// One commanded position of the table.
struct Position {
  double tilt_deg = 0.0;    ///< commanded tilt (outer axis, about x_w)
  double rotary_deg = 0.0;  ///< commanded rotary (inner axis, about z_b)
  /// Seconds from the run's reference time t_ref (the mean time of the
  /// positions) to this position's mean time: where the linear bias drift
  /// (bias_i_dt) enters. 0 when the positions carry no time.
  double dt_s = 0.0;
};

/// A list of positions, visited in order.
struct Scheme {
  std::string name;                 ///< "eight", "twelve", or the file it came from
  std::vector<Position> positions;  ///< in the order of the run
};

/// The paper's scheme: (t1, psi) and (t1 + 180, psi), psi = 0, 90, 180, 270.
Scheme EightPositionScheme(double tilt1_deg = kOptimalTiltDeg);
/// The classical 12-position tumble of docs/model.md.
Scheme TwelvePositionScheme();

/// A scheme YAML:
/// \verbatim
///   abical_scheme: 1            # optional
///   name: my_design             # optional
///   positions:                  # list of [tilt_deg, rotary_deg]
/// \endverbatim
///     - [35.26, 0]
///     - {tilt_deg: 35.26, rotary_deg: 90}   # this form too
Expected<Scheme> LoadSchemeFile(const std::string& path);
/// Parses a scheme YAML `text` (the format of LoadSchemeFile); errors name
/// `source` and the line.
Expected<Scheme> ParseSchemeYaml(const std::string& text, const std::string& source);
/// A calibration needs at least this many distinct positions: 12 parameters,
/// 3 readings per position (a design may still analyse fewer).
constexpr int kMinCalibrationPositions = 4;
/// Positions with different (tilt, rotary), compared exactly.
int DistinctPositions(const Scheme& scheme);
/// Refuses a scheme with fewer than kMinCalibrationPositions distinct
/// positions; `where` names it (the file) in the message.
Status CheckCalibrationScheme(const Scheme& scheme, const std::string& where);

/// "eight" (with tilt1_deg), "twelve", or a path to a scheme YAML.
Expected<Scheme> ResolveScheme(const std::string& spec, double tilt1_deg);
/// The YAML text of a scheme (the format above), with optional extra
/// top-level lines (e.g. the design criteria) appended verbatim.
std::string SchemeToYaml(const Scheme& scheme, const std::string& extra = "");

}  // namespace abical

// =============================================================================
/// \file
/// \details Temperature-dependent triad parameters.
///
/// \verbatim
///   p(T) = p_0 + sum_{k=1..n_g} p_tk * dT^k,   dT = T - T_ref   [degC]
/// \endverbatim
///
/// for every triad parameter p of group g (bias, scale, mis, k2), with n_g in
/// 0..3 the group's order. p_0 keeps its docs/model.md name (bias_x, mis_xy, ...);
/// p_tk is named "<p_0's name>_t<k>" (bias_x_t1, scale_y_t2, mis_zx_t1) and is
/// in p_0's unit per degC^k. Turntable errors do not depend on temperature.
/// The evaluated parameters go through model.h's PredictOutput unchanged.
// =============================================================================
namespace abical {

constexpr int kMaxThermalOrder = 3;   ///< the highest polynomial order of a group
constexpr int kNumThermalGroups = 4;  ///< bias, scale, mis, k2 (model.h blocks 0..3)

/// Polynomial order in dT of each group; 0 = constant (the isothermal model).
struct ThermalOrders {
  int bias = 0;   ///< order of bias_x, bias_y, bias_z, 0..kMaxThermalOrder. Default 0
  int scale = 0;  ///< order of the scales. Default 0
  int mis = 0;    ///< order of the misalignments. Default 0
  int k2 = 0;     ///< order of k2. Default 0

  int Of(Block b) const;                  ///< 0 for the table block
  int Max() const;                        ///< the highest order of the four
  bool Any() const { return Max() > 0; }  ///< some group depends on temperature
};

/// "bias:2,scale:2,mis:1" (groups left out are 0; "none" = all 0).
Expected<ThermalOrders> ParseThermalOrders(const std::string& list);
std::string FormatThermalOrders(const ThermalOrders& o);  ///< "bias:2,scale:2,mis:1,k2:0"

/// One coefficient p_tk.
struct ThermalTerm {
  ParamId param_id = ParamId::kBiasX;  ///< model.h id of p_0 (a triad parameter, id < 15)
  int power = 1;                       ///< k, 1..3
  double value = 0.0;                  ///< p_0's unit per degC^k
};

std::string ThermalTermName(ParamId param_id, int power);  ///< "bias_x_t1"
/// Parses a thermal name; nullopt for anything else (including order-0 names).
std::optional<ThermalTerm> ThermalTermFromName(const std::string& name);

/// Every term the orders ask for, in canonical order: group (bias, scale, mis,
/// k2), then power, then the index in the block. This is also the layout of
/// the estimator's coefficient blocks: coeffs[(k - 1) * BlockSize(g) + i].
std::vector<ThermalTerm> ThermalTermsFor(const ThermalOrders& orders);

/// out[i] = base[i] + sum_{k=1..order} coeffs[(k-1) size + i] dT^k, for
/// double and ceres::Jet alike (the one place the polynomial is written).
template <typename T>
void ThermalPolynomial(const T* base, const T* coeffs, int size, int order, const T& dt, T* out) {
  for (int i = 0; i < size; ++i) {
    T value = base[i];
    T power = dt;
    for (int k = 1; k <= order; ++k) {
      value += coeffs[(k - 1) * size + i] * power;
      power *= dt;
    }
    out[i] = value;
  }
}

/// A temperature plateau of the data: positions whose mean temperatures are
/// within the plateau tolerance of their neighbours.
struct ThermalPlateau {
  double temp_c = 0.0;       ///< mean of its positions' mean temperatures
  int positions = 0;         ///< the positions in it
  double max_drift_c = 0.0;  ///< largest (max - min) temperature of a position during its dwell
};

/// The temperature part of a thermal calibration result.
struct ThermalCalibration {
  double t_ref_c = 0.0;            ///< the reference temperature T_ref, degC
  ThermalOrders orders;            ///< the orders fitted
  std::vector<ThermalTerm> terms;  ///< the coefficients, canonical order (ThermalTermsFor)
  /// Joint covariance over (the result's `estimated` parameters, then `terms`):
  /// the order-0 block equals the result's cov_estimated.
  Eigen::MatrixXd cov_estimated;
  Eigen::MatrixXd cov_predicted;         ///< the same from the information matrix
  std::vector<ThermalPlateau> plateaus;  ///< the data's plateaus, in temperature order

  bool Empty() const { return terms.empty(); }  ///< no coefficient (an isothermal result)
  /// The parameters at `temp_c`, p_0 taken from `base`.
  Calibration At(const Calibration& base, double temp_c) const;
  /// Index of (param_id, power) in `terms`, or -1.
  int IndexOf(ParamId param_id, int power) const;
};

/// The result file's `thermal:` section (empty text for an isothermal result)
/// (its reader, over the already-parsed result document, is private to the
/// library; ParseResultYaml reads it). `estimated` names the first rows of the
/// joint covariance.
std::string ThermalToYaml(const ThermalCalibration& t, const std::vector<ParamId>& estimated);

/// A truth for thermal simulation: docs/model.md names, thermal names and t_ref_c
/// (default 25) in one flat YAML map.
struct ThermalTruth {
  Calibration base;            ///< p_0
  ThermalCalibration thermal;  ///< T_ref and the coefficients p_tk (terms, t_ref_c)
};
/// Parses a thermal truth YAML `text`; errors name `source` and the key.
Expected<ThermalTruth> ParseThermalTruthYaml(const std::string& text, const std::string& source);
/// Reads the thermal truth file at `path` (ParseThermalTruthYaml); kIoError
/// when it cannot be read.
Expected<ThermalTruth> LoadThermalTruthFile(const std::string& path);

}  // namespace abical

#endif  // ABICAL_MODEL_H_
