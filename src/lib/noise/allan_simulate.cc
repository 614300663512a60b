// Simulated static noise of a noise model (allan.h): the truth of the Allan
// tests and of the dwell Monte Carlo.
#include <cmath>
#include <complex>

#include <unsupported/Eigen/FFT>

#include "abical/noise.h"
#include "util/stats.h"

namespace abical {
namespace {

// Kasdin (1995): 1/f^alpha noise as white innovations filtered by
// h_k = h_{k-1} (k - 1 + alpha/2) / k; alpha = 1, linear convolution by FFT.
std::vector<double> Flicker(long n, double sigma, NormalRng* rng) {
  size_t size = 1;
  while (size < static_cast<size_t>(2 * n)) size <<= 1;
  std::vector<double> h(size, 0.0), w(size, 0.0);
  h[0] = 1.0;
  for (long k = 1; k < n; ++k) h[k] = h[k - 1] * (double(k) - 0.5) / double(k);
  for (long k = 0; k < n; ++k) w[k] = sigma * rng->Normal();
  Eigen::FFT<double> fft;
  std::vector<std::complex<double>> hf, wf;
  fft.fwd(hf, h);
  fft.fwd(wf, w);
  for (size_t k = 0; k < hf.size(); ++k) hf[k] *= wf[k];
  std::vector<double> out;
  fft.inv(out, hf);
  out.resize(n);
  return out;
}

}  // namespace

std::vector<double> SimulateNoise(const AxisNoise& model, double tau0_s, long n, uint64_t seed) {
  NormalRng rng(seed);
  std::vector<double> y(n, 0.0);
  if (n <= 0) return y;
  auto value = [](const NoiseTerm& t) { return t.present ? t.value : 0.0; };
  const double white = value(model.white) / std::sqrt(tau0_s);
  const double walk = value(model.random_walk) * std::sqrt(tau0_s);
  const double quant = value(model.quantization);
  double level = 0.0, phase = quant * rng.Normal();
  for (long k = 0; k < n; ++k) {
    level += walk * rng.Normal();
    const double next_phase = quant * rng.Normal();
    y[k] = white * rng.Normal() + level + (next_phase - phase) / tau0_s;
    phase = next_phase;
  }
  if (value(model.bias_instability) > 0) {
    const std::vector<double> f = Flicker(n, value(model.bias_instability), &rng);
    for (long k = 0; k < n; ++k) y[k] += f[k];
  }
  return y;
}

}  // namespace abical
