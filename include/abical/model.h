// The measurement model of docs/model.md, written once.
//
// Turntable:  f_b = Rz(psi_t)^T Ry(rotary_nonorth)^T Rx(theta_t)^T
//                   Rz(tilt_axis_level)^T (0, 1, 0)^T            [g]
//             theta_t = theta + tilt_zero + tilt_scale theta
//                       + tilt_h1c cos(theta) + tilt_h1s sin(theta)
//             psi_t   = psi + rotary_scale psi
//                       + rotary_h1c cos(psi) + rotary_h1s sin(psi)
// Triad:      v_i = bias_i + scale_i (u_i . f_b) + k2_i (u_i . f_b)^2
//                   + bias_i_dt (t - t_ref)     (linear bias drift, optional)
// Input axes: u_x = ( cos(mis_xy) cos(mis_xz), sin(mis_xy) cos(mis_xz), sin(mis_xz) )
//             u_y = ( sin(mis_yx) cos(mis_yz), cos(mis_yx) cos(mis_yz), sin(mis_yz) )
//             u_z = ( sin(mis_zx) cos(mis_zy), sin(mis_zy), cos(mis_zx) cos(mis_zy) )
//
// The templates take double or ceres::Jet; the simulator, the fits, the
// Jacobians and the design analysis all call these and nothing else.
#ifndef ABICAL_MODEL_H_
#define ABICAL_MODEL_H_

#include <array>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace abical {

// Parameter blocks, by meaning.
enum class Block { kBias = 0, kScale, kMis, kK2, kTable, kDrift };
constexpr int kNumBlocks = 6;
// The blocks of the static model (no time): what the thermal and gravity-norm
// fits take; the drift block follows them.
constexpr int kNumStaticBlocks = 5;
constexpr int BlockSize(Block b) { return b == Block::kMis ? 6 : b == Block::kTable ? 9 : 3; }

// Every parameter of docs/model.md in its canonical order (the order of result
// files and covariance matrices).
constexpr int kNumParams = 27;
constexpr int kNumStaticParams = 24;  // all but the drift: bias .. rotary_h1s
constexpr int kNumTable = 9;          // the turntable errors: three constants, six angle-dependent
constexpr int kNumDrift = 3;          // bias_x_dt, bias_y_dt, bias_z_dt
constexpr int kNumTriadLinear = 12;   // bias, scale, mis: the paper's 12

// A parameter's identity. A type of its own, so that a column index of some
// matrix cannot be passed where a parameter is meant: the conversions are
// explicit (Index, ParamFromIndex).
enum class ParamId : int {
  kBiasX = 0,
  kBiasY,
  kBiasZ,
  kScaleX,
  kScaleY,
  kScaleZ,
  kMisXY,
  kMisXZ,
  kMisYX,
  kMisYZ,
  kMisZX,
  kMisZY,
  kK2X,
  kK2Y,
  kK2Z,
  kTiltZero,
  kTiltAxisLevel,
  kRotaryNonorth,
  kTiltScale,
  kRotaryScale,
  kTiltH1c,
  kTiltH1s,
  kRotaryH1c,
  kRotaryH1s,
  kBiasXDt,  // linear bias drift in time, output units per second, about t_ref
  kBiasYDt,
  kBiasZDt,
};
// Position of the parameter in the canonical order (0 .. kNumParams-1).
constexpr int Index(ParamId id) { return static_cast<int>(id); }
// The parameter at canonical position i; i must be in [0, kNumParams).
constexpr ParamId ParamFromIndex(int i) { return static_cast<ParamId>(i); }
// The parameter k places after `id` in canonical order (bias_x + 1 = bias_y);
// the result must be a parameter.
constexpr ParamId operator+(ParamId id, int k) { return ParamFromIndex(Index(id) + k); }
// Every parameter in canonical order: for (ParamId id : AllParams()) ...
const std::array<ParamId, kNumParams>& AllParams();
// The paper's 12 (bias, scale, mis) in canonical order.
const std::array<ParamId, kNumTriadLinear>& TriadLinearParams();

// Name <-> id <-> (block, index in block): the one table that knows.
const char* ParamName(ParamId id);
std::optional<ParamId> ParamIdFromName(const std::string& name);
Block BlockOf(ParamId id);
int IndexInBlock(ParamId id);
ParamId ParamOf(Block b, int index_in_block);
// Is the parameter an angle (radians in files, arcseconds for people)? The
// step-size errors (tilt_scale, rotary_scale, rad/rad) count as angles here
// (no output units) but are read by people in ppm: IsStepSize.
bool IsAngle(ParamId id);
bool IsStepSize(ParamId id);
// The nine turntable errors in canonical order.
const std::array<ParamId, kNumTable>& TableParams();
// The three drift parameters bias_x_dt, bias_y_dt, bias_z_dt.
const std::array<ParamId, kNumDrift>& DriftParams();
// Convenience ids (the enumerators under their historical short names).
namespace pid {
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
}  // namespace pid

// A full set of model parameters, stored by block. Default = ideal sensor on
// an ideal table: unit scale, everything else zero.
struct Calibration {
  std::array<double, 3> bias{0.0, 0.0, 0.0};   // output units
  std::array<double, 3> scale{1.0, 1.0, 1.0};  // output units per g
  std::array<double, 6> mis{};                 // rad: xy xz yx yz zx zy
  std::array<double, 3> k2{0.0, 0.0, 0.0};     // output units per g^2
  std::array<double, kNumTable> table{};       // rad: tilt_zero,
                                               // tilt_axis_level,
                                               // rotary_nonorth, tilt_scale,
                                               // rotary_scale (rad/rad),
                                               // tilt_h1c, tilt_h1s,
                                               // rotary_h1c, rotary_h1s
  std::array<double, 3> drift{0.0, 0.0, 0.0};  // output units per second: bias_i_dt
  double* BlockData(Block b);
  const double* BlockData(Block b) const;
  double Get(ParamId id) const { return BlockData(BlockOf(id))[IndexInBlock(id)]; }
  void Set(ParamId id, double v) { BlockData(BlockOf(id))[IndexInBlock(id)] = v; }
  std::array<double, kNumParams> ToArray() const;
};

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;
constexpr double kRadToArcsec = 180.0 / kPi * 3600.0;
constexpr double kArcsecToRad = 1.0 / kRadToArcsec;

template <typename T>
using Vec3 = Eigen::Matrix<T, 3, 1>;
template <typename T>
using Mat3 = Eigen::Matrix<T, 3, 3>;

// The angles the table reaches (docs/model.md, "Angle-dependent errors") for
// the commanded ones, in rad, with the nine turntable errors `table`.
template <typename T>
T TrueTiltAngle(const T& tilt_rad, const T* table) {
  using std::cos;
  using std::sin;
  return tilt_rad + table[0] + table[3] * tilt_rad + table[5] * cos(tilt_rad) +
         table[6] * sin(tilt_rad);
}
template <typename T>
T TrueRotaryAngle(const T& rotary_rad, const T* table) {
  using std::cos;
  using std::sin;
  return rotary_rad + table[4] * rotary_rad + table[7] * cos(rotary_rad) +
         table[8] * sin(rotary_rad);
}

// Specific force in the body frame, in g, for the angles the table reaches
// (tilt a, rotary p) and its axis errors g = tilt_axis_level, e = rotary_nonorth.
template <typename T>
Vec3<T> SpecificForceAtTrueAngles(const T& a, const T& p, const T& g, const T& e) {
  using std::cos;
  using std::sin;
  // Rz(g)^T (0,1,0) = (sin g, cos g, 0)
  Vec3<T> f(sin(g), cos(g), T(0.0));
  // Rx(a)^T f: (x, c y + s z, -s y + c z)
  const T ca = cos(a), sa = sin(a);
  f = Vec3<T>(f[0], ca * f[1] + sa * f[2], -sa * f[1] + ca * f[2]);
  // Ry(e)^T f: (c x - s z, y, s x + c z)
  const T ce = cos(e), se = sin(e);
  f = Vec3<T>(ce * f[0] - se * f[2], f[1], se * f[0] + ce * f[2]);
  // Rz(p)^T f: (c x + s y, -s x + c y, z)
  const T cp = cos(p), sp = sin(p);
  return Vec3<T>(cp * f[0] + sp * f[1], -sp * f[0] + cp * f[1], f[2]);
}

// Specific force in the body frame, in g, for the commanded angles and the
// nine turntable errors `table` (canonical order: tilt_zero, tilt_axis_level,
// rotary_nonorth, tilt_scale, rotary_scale, tilt_h1c, tilt_h1s, rotary_h1c,
// rotary_h1s).
template <typename T>
Vec3<T> SpecificForceBody(const T& tilt_rad, const T& rotary_rad, const T* table) {
  return SpecificForceAtTrueAngles(TrueTiltAngle(tilt_rad, table),
                                   TrueRotaryAngle(rotary_rad, table), table[1], table[2]);
}

// Rows are the unit input axes u_x, u_y, u_z in the body frame.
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
  u << cos(xy) * cos(xz), sin(xy) * cos(xz), sin(xz),  //
      sin(yx) * cos(yz), cos(yx) * cos(yz), sin(yz),   //
      sin(zx) * cos(zy), sin(zy), cos(zx) * cos(zy);
  return u;
}

// v = bias + scale .* p + k2 .* p.^2 with p = U f_b.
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

// K = diag(scale) U, the matrix of the paper's linear model.
template <typename T>
Mat3<T> KMatrix(const T* scale, const T* mis) {
  Mat3<T> k = InputAxes(mis);
  for (int i = 0; i < 3; ++i) k.row(i) *= scale[i];
  return k;
}

// The whole forward model for one commanded position.
template <typename T>
Vec3<T> PredictOutput(const T* bias, const T* scale, const T* mis, const T* k2, const T* table,
                      const T& tilt_rad, const T& rotary_rad) {
  return TriadOutput(bias, scale, mis, k2, SpecificForceBody(tilt_rad, rotary_rad, table));
}

// Double-precision conveniences over a Calibration. Without a time the drift
// block does not enter (t = t_ref).
Eigen::Vector3d SpecificForceBody(const Calibration& c, double tilt_deg, double rotary_deg);
Eigen::Vector3d PredictOutput(const Calibration& c, double tilt_deg, double rotary_deg);
// With the drift: + bias_i_dt * dt_s, dt_s = t - t_ref in seconds.
Eigen::Vector3d PredictOutput(const Calibration& c, double tilt_deg, double rotary_deg,
                              double dt_s);

// The linear model of the paper: v = K f_b + V0, K = diag(scale) U.
Eigen::Matrix3d KFromCalibration(const Calibration& c);
// Exact inverse: scale_i = +-|K_i|, u_i = K_i / scale_i, angles by
// asin/atan2. Sets bias, scale and mis only. Fails (returns false) when a row
// of K is zero.
//
// Sign branch: (scale_i, u_i) and (-scale_i, -u_i) give the same row K_i, i.e.
// (s, atan2 angle a, asin angle b) ~ (-s, a + pi, -b). The branch returned is
// the one with the atan2 angle in (-pi/2, pi/2] (the input axis' own body
// component of u_i positive): a reversed axis comes back as a negative scale
// with small misalignments, never as +|s| with a misalignment near 180 deg.
bool CalibrationFromK(const Eigen::Matrix3d& K, const Eigen::Vector3d& V0, Calibration* c);

// True when every axis of `c` is on CalibrationFromK's branch: the atan2
// angles (mis_xy, mis_yx, mis_zx) in (-pi/2, pi/2] and the asin angles
// (mis_xz, mis_yz, mis_zy) in [-pi/2, pi/2].
bool OnCanonicalBranch(const Calibration& c);

// Moves `c` onto that branch without changing K, bias, k2 or the table
// (k2 is unchanged: p_i and scale_i flip together, k2_i p_i^2 does not), and
// returns the diagonal of d(new parameters)/d(old) over kNumParams, so that a
// covariance follows as D C D: per axis, scale_i and the asin angle change
// sign when the axis flips (the asin angle also when it was beyond +-pi/2),
// the atan2 angle only moves by a multiple of pi. All ones (and `c`
// untouched) when `c` is already canonical.
Eigen::Matrix<double, kNumParams, 1> CanonicalizeAxisSigns(Calibration* c);

// Readings back to specific force in the body frame [g]: first order
// a = K^-1 (v - V0), and exactly per axis when k2 != 0 (the root of the
// quadratic nearest the linear one).
Eigen::Vector3d CorrectReading(const Calibration& c, const Eigen::Vector3d& v);

}  // namespace abical

#endif  // ABICAL_MODEL_H_
