#include "abical/design.h"

#include <cmath>

#include <Eigen/Dense>

#include "abical/model.h"

namespace abical {

double LinearInfoDet4(const std::vector<Position>& positions) {
  const Calibration ideal;
  Eigen::Matrix4d a = Eigen::Matrix4d::Zero();
  for (const Position& p : positions) {
    Eigen::Vector4d h;
    h.head<3>() = SpecificForceBody(ideal, p.tilt_deg, p.rotary_deg);
    h[3] = 1.0;
    a += h * h.transpose();
  }
  return a.determinant();
}

double LinearInfoDet12(const std::vector<Position>& positions) {
  return std::pow(LinearInfoDet4(positions), 3);
}

double LinearInfoDet4Bound(int n) { return std::pow(static_cast<double>(n), 4) / 27.0; }

double LinearDEfficiency(const std::vector<Position>& positions) {
  const double d = LinearInfoDet4(positions);
  if (!(d > 0.0)) return 0.0;
  // (d^3 / bound^3)^(1/12) = (d / bound)^(1/4)
  return std::pow(d / LinearInfoDet4Bound(static_cast<int>(positions.size())), 0.25);
}

std::vector<TiltSweepRow> SweepEightTilt(double from_deg, double to_deg, double step_deg) {
  std::vector<TiltSweepRow> rows;
  const int n = static_cast<int>(std::floor((to_deg - from_deg) / step_deg + 1e-9)) + 1;
  for (int i = 0; i < n; ++i) {
    const double t = from_deg + i * step_deg;
    const Scheme s = EightPositionScheme(t);
    rows.push_back({t, LinearInfoDet12(s.positions), LinearDEfficiency(s.positions)});
  }
  return rows;
}

double OptimalEightTiltDeg() {
  auto f = [](double t) { return LinearInfoDet4(EightPositionScheme(t).positions); };
  const double g = (std::sqrt(5.0) - 1.0) / 2.0;
  double a = 1.0, b = 89.0;
  double c = b - g * (b - a), d = a + g * (b - a);
  double fc = f(c), fd = f(d);
  while (b - a > 1e-10) {
    if (fc > fd) {
      b = d;
      d = c;
      fd = fc;
      c = b - g * (b - a);
      fc = f(c);
    } else {
      a = c;
      c = d;
      fc = fd;
      d = a + g * (b - a);
      fd = f(d);
    }
  }
  return 0.5 * (a + b);
}

}  // namespace abical
