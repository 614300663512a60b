// The covariance of the position means' errors under a noise model (allan.h),
// one axis, across positions, from each position's time interval
// (docs/noise.md, "The covariance of the position means").
//
// A position held over [a, b] reads the mean of the noise y over it,
//   m = (x(b) - x(a)) / (b - a),  x the integral of y,
// so the covariance of two means is the double integral of the noise's
// (generalised) covariance K_y over the two intervals, in closed form
//   C(I, J) = [G(b_I - a_J) - G(a_I - a_J) - G(b_I - b_J) + G(a_I - b_J)] / (L_I L_J)
// with G even, G(0) = 0 and G'' = K_y:
//   white N:            K_y = N^2 delta(t),        G = N^2 |t| / 2
//   flicker B:          K_y = -(B^2 / pi) ln|t|,   G = -(B^2 / pi) t^2 ln|t| / 2
//   random walk K:      K_y = -K^2 |t| / 2,        G = -K^2 |t|^3 / 12
// (the constants make AVAR(tau) = (4 G(tau) - G(2 tau)) / tau^2 the model's
// N^2/tau, (2 ln 2/pi) B^2 and K^2 tau/3); quantisation Q (differenced white
// phase) only within a position: 2 Q^2 / L^2.
//
// Flicker and random walk have no finite variance of their own: only
// contrasts (weights of zero sum) are defined. Their errors are referenced
// to the noise's mean over the run R = [first a, last b] (the bias the fit
// returns is the bias averaged over the calibration run):
//   e_p = m_p - m_R,  cov(e_p, e_q) = C(p,q) - C(p,R) - C(R,q) + C(R,R).
// White noise and quantisation are stationary and keep their own variance
// (their run mean is not bias).
#ifndef ABICAL_NOISE_MEAN_COVARIANCE_H_
#define ABICAL_NOISE_MEAN_COVARIANCE_H_

#include <vector>

#include <Eigen/Core>

#include "abical/noise.h"

namespace abical {

// [first_s, last_s]: the time a position mean averages over (last > first).
struct TimeSpan {
  double first_s = 0.0, last_s = 0.0;
  double Length() const { return last_s - first_s; }
};

// The generalised covariance of the means over I and J of the flicker and
// random-walk terms of `noise` (C(I, J) above, those terms only): meaningful
// only in contrasts.
double ColouredMeanCovariance(const AxisNoise& noise, TimeSpan i, TimeSpan j);

// The covariance (output units^2) of the errors of the means over `spans` of
// one axis: white and quantisation on the diagonal, flicker and random walk
// referenced to the mean over the run [min first_s, max last_s].
Eigen::MatrixXd MeanErrorCovariance(const AxisNoise& noise, const std::vector<TimeSpan>& spans);

// The interval of a position from its samples' first and last times and
// count: the samples are tau0 = span / (n - 1) apart and each stands for
// tau0, so [first - tau0/2, last + tau0/2] (dwell n tau0). n >= 2.
TimeSpan SampleSpan(double time_first_s, double time_last_s, long count);

}  // namespace abical

#endif  // ABICAL_NOISE_MEAN_COVARIANCE_H_
