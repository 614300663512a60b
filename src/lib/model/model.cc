#include "abical/model.h"

#include <algorithm>

#include <Eigen/Dense>

namespace abical {
namespace {

struct ParamInfo {
  const char* name;
  Block block;
  int index;
};

// The single table of names, in canonical order.
constexpr ParamInfo kParams[kNumParams] = {
    {"bias_x", Block::kBias, 0},
    {"bias_y", Block::kBias, 1},
    {"bias_z", Block::kBias, 2},
    {"scale_x", Block::kScale, 0},
    {"scale_y", Block::kScale, 1},
    {"scale_z", Block::kScale, 2},
    {"mis_xy", Block::kMis, 0},
    {"mis_xz", Block::kMis, 1},
    {"mis_yx", Block::kMis, 2},
    {"mis_yz", Block::kMis, 3},
    {"mis_zx", Block::kMis, 4},
    {"mis_zy", Block::kMis, 5},
    {"k2_x", Block::kK2, 0},
    {"k2_y", Block::kK2, 1},
    {"k2_z", Block::kK2, 2},
    {"tilt_zero", Block::kTable, 0},
    {"tilt_axis_level", Block::kTable, 1},
    {"rotary_nonorth", Block::kTable, 2},
    {"tilt_scale", Block::kTable, 3},
    {"rotary_scale", Block::kTable, 4},
    {"tilt_h1c", Block::kTable, 5},
    {"tilt_h1s", Block::kTable, 6},
    {"rotary_h1c", Block::kTable, 7},
    {"rotary_h1s", Block::kTable, 8},
    {"bias_x_dt", Block::kDrift, 0},
    {"bias_y_dt", Block::kDrift, 1},
    {"bias_z_dt", Block::kDrift, 2},
};

}  // namespace

const std::array<ParamId, kNumParams>& AllParams() {
  static const std::array<ParamId, kNumParams> all = [] {
    std::array<ParamId, kNumParams> a{};
    for (int i = 0; i < kNumParams; ++i) a[i] = ParamFromIndex(i);
    return a;
  }();
  return all;
}

const std::array<ParamId, kNumTriadLinear>& TriadLinearParams() {
  static const std::array<ParamId, kNumTriadLinear> twelve = [] {
    std::array<ParamId, kNumTriadLinear> a{};
    for (int i = 0; i < kNumTriadLinear; ++i) a[i] = ParamFromIndex(i);
    return a;
  }();
  return twelve;
}

const char* ParamName(ParamId id) { return kParams[Index(id)].name; }

std::optional<ParamId> ParamIdFromName(const std::string& name) {
  for (int i = 0; i < kNumParams; ++i) {
    if (name == kParams[i].name) return ParamFromIndex(i);
  }
  return std::nullopt;
}

Block BlockOf(ParamId id) { return kParams[Index(id)].block; }
int IndexInBlock(ParamId id) { return kParams[Index(id)].index; }

ParamId ParamOf(Block b, int index_in_block) {
  for (int i = 0; i < kNumParams; ++i) {
    if (kParams[i].block == b && kParams[i].index == index_in_block) return ParamFromIndex(i);
  }
  return ParamId::kBiasX;  // unreachable for a valid (block, index)
}

bool IsAngle(ParamId id) {
  const Block b = BlockOf(id);
  return b == Block::kMis || b == Block::kTable;
}

bool IsStepSize(ParamId id) { return id == pid::kTiltScale || id == pid::kRotaryScale; }

const std::array<ParamId, kNumTable>& TableParams() {
  static const std::array<ParamId, kNumTable> nine = [] {
    std::array<ParamId, kNumTable> a{};
    for (int i = 0; i < kNumTable; ++i) a[i] = ParamOf(Block::kTable, i);
    return a;
  }();
  return nine;
}

const std::array<ParamId, kNumDrift>& DriftParams() {
  static const std::array<ParamId, kNumDrift> three = {pid::kBiasXDt, pid::kBiasYDt, pid::kBiasZDt};
  return three;
}

double* Calibration::BlockData(Block b) {
  return const_cast<double*>(static_cast<const Calibration*>(this)->BlockData(b));
}

const double* Calibration::BlockData(Block b) const {
  switch (b) {
    case Block::kBias:
      return bias.data();
    case Block::kScale:
      return scale.data();
    case Block::kMis:
      return mis.data();
    case Block::kK2:
      return k2.data();
    case Block::kTable:
      return table.data();
    case Block::kDrift:
      return drift.data();
  }
  return nullptr;
}

std::array<double, kNumParams> Calibration::ToArray() const {
  std::array<double, kNumParams> a{};
  for (int i = 0; i < kNumParams; ++i) a[i] = Get(ParamFromIndex(i));
  return a;
}

Eigen::Vector3d SpecificForceBody(const Calibration& c, double tilt_deg, double rotary_deg) {
  return SpecificForceBody<double>(tilt_deg * kDegToRad, rotary_deg * kDegToRad, c.table.data());
}

Eigen::Vector3d PredictOutput(const Calibration& c, double tilt_deg, double rotary_deg) {
  return PredictOutput<double>(c.bias.data(), c.scale.data(), c.mis.data(), c.k2.data(),
                               c.table.data(), tilt_deg * kDegToRad, rotary_deg * kDegToRad);
}

Eigen::Vector3d PredictOutput(const Calibration& c, double tilt_deg, double rotary_deg,
                              double dt_s) {
  return PredictOutput(c, tilt_deg, rotary_deg) +
         dt_s * Eigen::Vector3d(c.drift[0], c.drift[1], c.drift[2]);
}

Eigen::Matrix3d KFromCalibration(const Calibration& c) {
  const Eigen::Matrix3d u = InputAxes(c.mis.data());
  return Eigen::Vector3d(c.scale[0], c.scale[1], c.scale[2]).asDiagonal() * u;
}

namespace {

// Per axis i: the component of K_i (or u_i) that the atan2 angle takes as its
// cosine (the axis' own body axis), and the one it takes as its sine.
constexpr int kOwnComponent[3] = {0, 1, 2};
constexpr int kAtan2SineComponent[3] = {1, 0, 0};
// Index in Calibration::mis of axis i's atan2 and asin angles.
constexpr int kAtan2Angle[3] = {0, 2, 4};  // xy, yx, zx
constexpr int kAsinAngle[3] = {1, 3, 5};   // xz, yz, zy

// +1 or -1: the sign of scale_i on the branch with the atan2 angle in
// (-pi/2, pi/2]: the own component positive, or (when it is exactly zero)
// the sine component positive (atan2(+, 0) = +pi/2 is in the range).
double BranchSign(const Eigen::Vector3d& row, int i) {
  const double own = row[kOwnComponent[i]];
  if (own != 0.0) return own > 0.0 ? 1.0 : -1.0;
  return row[kAtan2SineComponent[i]] < 0.0 ? -1.0 : 1.0;
}

}  // namespace

bool CalibrationFromK(const Eigen::Matrix3d& K, const Eigen::Vector3d& V0, Calibration* c) {
  for (int i = 0; i < 3; ++i) {
    const double s = K.row(i).norm();
    if (!(s > 0.0) || !std::isfinite(s)) return false;
    c->scale[i] = BranchSign(K.row(i).transpose(), i) * s;
    c->bias[i] = V0[i];
  }
  const Eigen::Vector3d ux = K.row(0).transpose() / c->scale[0];
  const Eigen::Vector3d uy = K.row(1).transpose() / c->scale[1];
  const Eigen::Vector3d uz = K.row(2).transpose() / c->scale[2];
  // mis_ij: axis i leans toward body axis j; asin for the second-named angle.
  c->mis[0] = std::atan2(ux[1], ux[0]);                 // xy
  c->mis[1] = std::asin(std::clamp(ux[2], -1.0, 1.0));  // xz
  c->mis[2] = std::atan2(uy[0], uy[1]);                 // yx
  c->mis[3] = std::asin(std::clamp(uy[2], -1.0, 1.0));  // yz
  c->mis[4] = std::atan2(uz[0], uz[2]);                 // zx
  c->mis[5] = std::asin(std::clamp(uz[1], -1.0, 1.0));  // zy
  return true;
}

bool OnCanonicalBranch(const Calibration& c) {
  for (int i = 0; i < 3; ++i) {
    const double a = c.mis[kAtan2Angle[i]], b = c.mis[kAsinAngle[i]];
    if (!(a > -kPi / 2 && a <= kPi / 2) || !(std::abs(b) <= kPi / 2)) return false;
  }
  return true;
}

Eigen::Matrix<double, kNumParams, 1> CanonicalizeAxisSigns(Calibration* c) {
  Eigen::Matrix<double, kNumParams, 1> d = Eigen::Matrix<double, kNumParams, 1>::Ones();
  if (OnCanonicalBranch(*c)) return d;
  Calibration out = *c;
  if (!CalibrationFromK(KFromCalibration(*c), Eigen::Vector3d(c->bias[0], c->bias[1], c->bias[2]),
                        &out)) {
    return d;  // a zero row: no direction to put on a branch
  }
  for (int i = 0; i < 3; ++i) {
    // s' u(a', b') = s u(a, b): s' = sigma s, tan a' = tan a, sin b' = sigma sin b
    // with cos b' >= 0, so db'/db = sigma sign(cos b).
    const double sigma = (out.scale[i] > 0.0) == (c->scale[i] > 0.0) ? 1.0 : -1.0;
    const double cos_b = std::cos(c->mis[kAsinAngle[i]]);
    d[Index(pid::kScaleX) + i] = sigma;
    d[Index(ParamOf(Block::kMis, kAsinAngle[i]))] = cos_b < 0.0 ? -sigma : sigma;
  }
  *c = out;
  return d;
}

Eigen::Vector3d CorrectReading(const Calibration& c, const Eigen::Vector3d& v) {
  Eigen::Vector3d p;
  for (int i = 0; i < 3; ++i) {
    const double r = v[i] - c.bias[i];
    const double a = c.k2[i], b = c.scale[i];
    if (a == 0.0) {
      p[i] = r / b;
    } else {
      // a p^2 + b p - r = 0; the root that tends to r/b as a -> 0, written
      // without cancellation.
      const double disc = b * b + 4.0 * a * r;
      const double sq = std::sqrt(std::max(disc, 0.0));
      p[i] = 2.0 * r / (b + std::copysign(sq, b));
    }
  }
  return InputAxes(c.mis.data()).inverse() * p;
}

}  // namespace abical
