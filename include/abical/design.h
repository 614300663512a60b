// Design analysis: the information matrix of a set of positions.
//
// For the paper's linear model with equal noise on every axis,
// M = I3 (x) sum_k h_k h_k^T with h_k = (f_k, 1), so |M| = |sum h h^T|^3.
// Over unit vectors f, |sum h h^T| <= N^4 / 27 (sum f = 0, sum f f^T = N/3 I),
// reached by the eight scheme at theta1 = atan(1/sqrt 2) and by the twelve.
#ifndef ABICAL_DESIGN_H_
#define ABICAL_DESIGN_H_

#include <vector>

#include "abical/scheme.h"

namespace abical {

// |sum_k h_k h_k^T| (4 x 4) for the ideal table.
double LinearInfoDet4(const std::vector<Position>& positions);
// |M| of the 12-parameter linear model, unit noise: LinearInfoDet4^3.
double LinearInfoDet12(const std::vector<Position>& positions);
// The bound N^4 / 27 on LinearInfoDet4 for N positions.
double LinearInfoDet4Bound(int num_positions);
// (|M| / |M|_best)^(1/12): 1 for a D-optimal design.
double LinearDEfficiency(const std::vector<Position>& positions);

struct TiltSweepRow {
  double tilt_deg;
  double det12;       // |M| of the eight scheme at this theta1
  double d_efficiency;
};
std::vector<TiltSweepRow> SweepEightTilt(double from_deg, double to_deg, double step_deg);
// The theta1 in [0, 90] maximising |M| of the eight scheme, by golden-section
// search to 1e-10 deg.
double OptimalEightTiltDeg();

}  // namespace abical

#endif  // ABICAL_DESIGN_H_
