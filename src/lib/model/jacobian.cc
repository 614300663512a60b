// Analytic derivatives of the forward model (model.h). They are checked
// against Ceres' automatic differentiation of the same templates at random
// points, every block included (tests/analytic_jacobian_test.cc).
#include "model/jacobian.h"

#include <cmath>
#include <cstring>

namespace abical {
namespace {

// The input axes u_i (rows) of the misalignment angles with sines s and
// cosines c (mis_xy, mis_xz, mis_yx, mis_yz, mis_zx, mis_zy: model.h's
// KMatrix / scale), and their derivatives by each axis' first and second
// angle, as rows.
void InputAxes(const double* s, const double* c, Eigen::Matrix3d* u, Eigen::Matrix3d* du1,
               Eigen::Matrix3d* du2) {
  enum { XY = 0, XZ, YX, YZ, ZX, ZY };
  *u << c[XY] * c[XZ], s[XY] * c[XZ], s[XZ],  //
      s[YX] * c[YZ], c[YX] * c[YZ], s[YZ],    //
      s[ZX] * c[ZY], s[ZY], c[ZX] * c[ZY];
  *du1 << -s[XY] * c[XZ], c[XY] * c[XZ], 0.0,  //
      c[YX] * c[YZ], -s[YX] * c[YZ], 0.0,      //
      c[ZX] * c[ZY], 0.0, -s[ZX] * c[ZY];
  *du2 << -c[XY] * s[XZ], -s[XY] * s[XZ], c[XZ],  //
      -s[YX] * s[YZ], -c[YX] * s[YZ], c[YZ],      //
      -s[ZX] * s[ZY], c[ZY], -c[ZX] * s[ZY];
}

}  // namespace

AngleTrig TrigOfAngles(const double* mis, const double* table) {
  AngleTrig t;
  for (int i = 0; i < 6; ++i) {
    t.s[i] = std::sin(mis[i]);
    t.c[i] = std::cos(mis[i]);
  }
  for (int i = 0; i < 3; ++i) {
    t.s[6 + i] = std::sin(table[i]);
    t.c[6 + i] = std::cos(table[i]);
  }
  return t;
}

const AngleTrig& AngleTrigMemo::Of(const double* mis, const double* table) {
  uint64_t key[9];
  std::memcpy(key, mis, 6 * sizeof(double));
  std::memcpy(key + 6, table, 3 * sizeof(double));
  if (valid_ && std::memcmp(key, key_, sizeof(key)) == 0) return trig_;
  std::memcpy(key_, key, sizeof(key));
  trig_ = TrigOfAngles(mis, table);
  valid_ = true;
  return trig_;
}

void EvaluateModelJacobian(const double* bias, const double* scale, const double* mis,
                           const double* k2, const double* table, double tilt_rad,
                           double rotary_rad, ModelJacobian* out) {
  EvaluateModelJacobian(bias, scale, k2, table, TrigOfAngles(mis, table), tilt_rad, rotary_rad,
                        std::sin(rotary_rad), std::cos(rotary_rad), out);
}

void EvaluateModelJacobian(const double* bias, const double* scale, const double* k2,
                           const double* table, const AngleTrig& trig, double tilt_rad,
                           double rotary_rad, double sin_rotary, double cos_rotary,
                           ModelJacobian* out) {
  // Turntable: f0 = Rz(g)^T e_y, f1 = Rx(a)^T f0, f2 = Ry(e)^T f1, f = Rz(p)^T f2,
  // with a = TrueTiltAngle (tilt + tilt_zero + the step-size and harmonic
  // errors), p = TrueRotaryAngle = rotary + dp, g = tilt_axis_level,
  // e = rotary_nonorth.
  const double sg = trig.s[7], cg = trig.c[7];
  const double sin_tilt = std::sin(tilt_rad), cos_tilt = std::cos(tilt_rad);
  const double a =
      tilt_rad + table[0] + table[3] * tilt_rad + table[5] * cos_tilt + table[6] * sin_tilt;
  const double sa = std::sin(a), ca = std::cos(a);
  const double se = trig.s[8], ce = trig.c[8];
  // sin and cos of p = rotary + dp from those of the commanded angle (exactly
  // them when dp = 0).
  const double dp = table[4] * rotary_rad + table[7] * cos_rotary + table[8] * sin_rotary;
  double sp = sin_rotary, cp = cos_rotary;
  if (dp != 0.0) {
    const double sd = std::sin(dp), cd = std::cos(dp);
    sp = sin_rotary * cd + cos_rotary * sd;
    cp = cos_rotary * cd - sin_rotary * sd;
  }

  const Eigen::Vector3d f0(sg, cg, 0.0);
  const Eigen::Vector3d f1(f0[0], ca * f0[1] + sa * f0[2], -sa * f0[1] + ca * f0[2]);
  const Eigen::Vector3d f2(ce * f1[0] - se * f1[2], f1[1], se * f1[0] + ce * f1[2]);
  const Eigen::Vector3d f(cp * f2[0] + sp * f2[1], -sp * f2[0] + cp * f2[1], f2[2]);

  auto ry = [&](const Eigen::Vector3d& x) {
    return Eigen::Vector3d(ce * x[0] - se * x[2], x[1], se * x[0] + ce * x[2]);
  };
  auto rz = [&](const Eigen::Vector3d& x) {
    return Eigen::Vector3d(cp * x[0] + sp * x[1], -sp * x[0] + cp * x[1], x[2]);
  };
  auto rx = [&](const Eigen::Vector3d& x) {
    return Eigen::Vector3d(x[0], ca * x[1] + sa * x[2], -sa * x[1] + ca * x[2]);
  };
  // df / d(a) = df / d(tilt_zero), d(tilt_axis_level), d(rotary_nonorth), then
  // the angle-dependent errors through a and p: d(a) / d(tilt_scale) = tilt,
  // d(tilt_h1c) = cos tilt, d(tilt_h1s) = sin tilt, and for p likewise.
  const Eigen::Vector3d df_da = rz(ry(Eigen::Vector3d(0.0, f1[2], -f1[1])));
  const Eigen::Vector3d df_dp(f[1], -f[0], 0.0);
  Eigen::Matrix<double, 3, kNumTable> df_dtable;
  df_dtable.col(0) = df_da;
  df_dtable.col(1) = rz(ry(rx(Eigen::Vector3d(cg, -sg, 0.0))));
  df_dtable.col(2) = rz(Eigen::Vector3d(-f2[2], 0.0, f2[0]));
  df_dtable.col(3) = tilt_rad * df_da;
  df_dtable.col(4) = rotary_rad * df_dp;
  df_dtable.col(5) = cos_tilt * df_da;
  df_dtable.col(6) = sin_tilt * df_da;
  df_dtable.col(7) = cos_rotary * df_dp;
  df_dtable.col(8) = sin_rotary * df_dp;
  // d(a) / d(tilt) and d(p) / d(rotary): 1 on an ideal table.
  const double da_dtilt = 1.0 + table[3] - table[5] * sin_tilt + table[6] * cos_tilt;
  const double dp_drot = 1.0 + table[4] - table[7] * sin_rotary + table[8] * cos_rotary;
  const Eigen::Vector3d df_dtilt = da_dtilt * df_da;
  const Eigen::Vector3d df_drotary = dp_drot * df_dp;

  // Input axes and their derivatives by their two angles.
  Eigen::Matrix3d u, du1, du2;
  InputAxes(trig.s, trig.c, &u, &du1, &du2);

  const Eigen::Vector3d p = u * f;
  const Eigen::Vector3d dp1 = du1 * f, dp2 = du2 * f;
  const Eigen::Matrix<double, 3, kNumTable> dp_dtable = u * df_dtable;
  const Eigen::Vector3d dp_dtilt = u * df_dtilt;
  const Eigen::Vector3d dp_drotary = u * df_drotary;

  out->params.setZero();
  out->angles.setZero();
  for (int i = 0; i < 3; ++i) {
    const double gain = scale[i] + 2.0 * k2[i] * p[i];  // dv_i / dp_i
    out->value[i] = bias[i] + scale[i] * p[i] + k2[i] * p[i] * p[i];
    out->params(i, Index(pid::kBiasX) + i) = 1.0;
    out->params(i, Index(pid::kScaleX) + i) = p[i];
    out->params(i, Index(pid::kMisXY) + 2 * i) = gain * dp1[i];
    out->params(i, Index(pid::kMisXY) + 2 * i + 1) = gain * dp2[i];
    out->params(i, Index(pid::kK2X) + i) = p[i] * p[i];
    for (int t = 0; t < kNumTable; ++t) {
      out->params(i, Index(pid::kTiltZero) + t) = gain * dp_dtable(i, t);
    }
    out->angles(i, 0) = gain * dp_dtilt[i];
    out->angles(i, 1) = gain * dp_drotary[i];
  }
}

ModelJacobian EvaluateModelJacobian(const Calibration& c, double tilt_deg, double rotary_deg) {
  ModelJacobian out;
  EvaluateModelJacobian(c.bias.data(), c.scale.data(), c.mis.data(), c.k2.data(), c.table.data(),
                        tilt_deg * kDegToRad, rotary_deg * kDegToRad, &out);
  return out;
}

void AddDriftJacobian(const double* drift, double dt_s, ModelJacobian* out) {
  for (int i = 0; i < 3; ++i) {
    out->value[i] += drift[i] * dt_s;
    out->params(i, Index(pid::kBiasXDt) + i) = dt_s;
  }
}

ModelJacobian EvaluateModelJacobian(const Calibration& c, const Position& p) {
  ModelJacobian out = EvaluateModelJacobian(c, p.tilt_deg, p.rotary_deg);
  AddDriftJacobian(c.drift.data(), p.dt_s, &out);
  return out;
}

Eigen::Matrix<double, 12, 12> LinearUnknownsJacobian(const Calibration& c) {
  // K_i = scale_i u_i: dK_i/dscale_i = u_i, dK_i/dmis = scale_i du_i/dmis.
  const double* m = c.mis.data();
  double s[6], co[6];
  for (int i = 0; i < 6; ++i) {
    s[i] = std::sin(m[i]);
    co[i] = std::cos(m[i]);
  }
  Eigen::Matrix3d u, du1, du2;
  InputAxes(s, co, &u, &du1, &du2);
  Eigen::Matrix<double, 12, 12> d = Eigen::Matrix<double, 12, 12>::Zero();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      d(4 * i + j, Index(pid::kScaleX) + i) = u(i, j);
      d(4 * i + j, Index(pid::kMisXY) + 2 * i) = c.scale[i] * du1(i, j);
      d(4 * i + j, Index(pid::kMisXY) + 2 * i + 1) = c.scale[i] * du2(i, j);
    }
    d(4 * i + 3, Index(pid::kBiasX) + i) = 1.0;
  }
  return d;
}

}  // namespace abical
