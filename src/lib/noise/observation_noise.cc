#include "noise/observation_noise.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>

#include <Eigen/Cholesky>

#include "model/jacobian.h"
#include "noise/mean_covariance.h"

namespace abical {
namespace {

Eigen::Matrix3d AngleCovariance(const Calibration& at, double tilt_deg, double rotary_deg,
                                double angle_sigma_arcsec) {
  if (angle_sigma_arcsec <= 0.0) return Eigen::Matrix3d::Zero();
  const double sa = angle_sigma_arcsec * kArcsecToRad;
  const Eigen::Matrix<double, 3, 2> g = EvaluateModelJacobian(at, tilt_deg, rotary_deg).angles;
  return sa * sa * g * g.transpose();
}

// The per-sample variance per axis pooled over the positions with two
// samples or more, and its degrees of freedom.
struct Pooled {
  Eigen::Vector3d var = Eigen::Vector3d::Zero();
  double dof = 0.0;
};

Pooled PoolScatter(const Dataset& data) {
  Pooled out;
  for (const PositionData& p : data.positions) {
    if (p.count < 2) continue;
    out.var += p.stddev.cwiseProduct(p.stddev) * static_cast<double>(p.count - 1);
    out.dof += static_cast<double>(p.count - 1);
  }
  if (out.dof > 0.0) out.var /= out.dof;
  return out;
}

// The per-sample variance of axis i that weights position p: its own
// scatter s (already floored) inflated by (n-1)/(n-3) when n is large enough;
// else the pooled variance, inflated by dof/(dof-2) (the same rule with the
// pooled dof). A floor that decides is used as it is.
double SmallSampleRule(const PositionData& p, int i, double s, const Pooled& pooled, double floor) {
  const double n = static_cast<double>(p.count);
  if (p.count >= kMinSamplesForOwnScatter || pooled.dof <= 2.0) {
    const double unbias = p.count > 3 ? (n - 1.0) / (n - 3.0) : 1.0;
    return s * s * (s > p.stddev[i] ? 1.0 : unbias);
  }
  const double sp = std::sqrt(pooled.var[i]);
  if (floor > sp) return floor * floor;
  return pooled.var[i] * pooled.dof / (pooled.dof - 2.0);
}

std::string Ratio(double r) {
  char b[32];
  std::snprintf(b, sizeof(b), "%.2f", r);
  return b;
}

// Per axis, the mean over positions of mean_var / (s^2 / n), where batch
// means gave mean_var (0: unknown); a warning when it differs from 1 by more
// than noise.correlation_ratio either way, naming the positions that differ
// most. Applied (as c_i in noise.h) only when larger.
void CorrelationRatios(const Dataset& data, const NoiseOptions& noise, ObservationNoise* out) {
  const double limit = noise.correlation_ratio;
  for (int i = 0; i < 3; ++i) {
    std::vector<std::pair<double, size_t>> ratios;
    double sum = 0.0;
    for (size_t k = 0; k < data.positions.size(); ++k) {
      const PositionData& p = data.positions[k];
      const double iid = p.stddev[i] * p.stddev[i] / static_cast<double>(std::max(1L, p.count));
      if (!(p.mean_var[i] > 0.0) || !(iid > 0.0) || p.count < 2) continue;
      ratios.push_back({p.mean_var[i] / iid, k});
      sum += ratios.back().first;
    }
    if (ratios.empty()) continue;
    const double c = sum / static_cast<double>(ratios.size());
    out->correlation_ratio[i] = c;
    if (c <= limit && c >= 1.0 / limit) continue;
    const bool larger = c > limit;
    std::sort(ratios.begin(), ratios.end());
    if (larger) std::reverse(ratios.begin(), ratios.end());
    std::string names;
    for (size_t j = 0; j < std::min<size_t>(5, ratios.size()); ++j) {
      const PositionData& p = data.positions[ratios[j].second];
      names += (j ? ", '" : "'") + p.label + "' (" + Ratio(ratios[j].first) + ")";
    }
    out->warnings.push_back(
        data.source + ": axis " + "xyz"[i] +
        ": the variance of a position mean from batch "
        "means is " +
        Ratio(c) + " x s^2/n on average over " + std::to_string(ratios.size()) +
        " positions (most: " + names + "): " +
        (larger ? "the samples are correlated; the fit uses " + Ratio(c) + " x s^2/n"
                : "below s^2/n (drift or quantisation?); the fit keeps s^2/n") +
        " (noise.correlation_ratio " + Ratio(limit) + ")");
    if (larger) out->correlation_applied = true;
  }
}

// Averaged rows whose file gives the sigma of each mean: used as given (the
// floor still applies), with the angle-setting noise added.
Expected<ObservationNoise> GivenNoise(const Dataset& data, const Calibration& at,
                                      const NoiseOptions& noise) {
  ObservationNoise out;
  out.given = true;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const PositionData& p : data.positions) {
    if (!(p.given_mean_var.minCoeff() > 0.0)) {
      return InvalidInput(data.source + ":" + std::to_string(p.first_line) + ": position '" +
                          p.label + "' has no sigma of its mean (sx, sy, sz)");
    }
    const Eigen::Vector3d floor2 = Eigen::Vector3d::Constant(
        noise.sigma_floor * noise.sigma_floor / static_cast<double>(std::max(1L, p.count)));
    const Eigen::Vector3d var = p.given_mean_var.cwiseMax(floor2);
    Eigen::Matrix3d cov = var.asDiagonal();
    cov += AngleCovariance(at, p.tilt_deg, p.rotary_deg, noise.angle_sigma_arcsec);
    out.cov.push_back(cov);
    sum += var * static_cast<double>(std::max(1L, p.count));
  }
  if (!data.positions.empty())
    out.sample_sigma = (sum / static_cast<double>(data.positions.size())).cwiseSqrt();
  return out;
}

// The noise model's variance of a position mean at its dwell T = n x the
// sample interval (from the position's time span): the larger of it and the
// samples' own (s^2 / n with the batch-means ratio) per axis. The model sees
// what a position's scatter cannot (flicker and random walk move the whole
// mean); the samples may show more than the model (another unit, vibration):
// the data are never weighted above what they show.
Status ApplyNoiseModel(const Dataset& data, const PositionData& p, const NoiseModel& model,
                       Eigen::Vector3d* var, ObservationNoise* out) {
  const double span = p.time_last_s - p.time_first_s;
  if (!(std::isfinite(span) && span > 0.0 && p.count >= 2)) {
    return InvalidInput(data.source + ":" + std::to_string(p.first_line) + ": position '" +
                        p.label +
                        "' has no time span (time_s): noise.model needs each position's dwell");
  }
  const double dwell = SampleSpan(p.time_first_s, p.time_last_s, p.count).Length();
  for (int i = 0; i < 3; ++i) {
    const double v = model.MeanVariance(i, dwell);
    if (v > (*var)[i]) {
      (*var)[i] = v;
      ++out->model_wins[i];
    } else {
      ++out->data_wins[i];
    }
  }
  return Status::Ok();
}

// noise.model: the covariance of the position means' errors across
// positions (mean_covariance.h), per axis, from the positions' time spans;
// its diagonal raised to the samples' own variance where that is larger (the
// data are never weighted above what they show: the same rule as the
// weights). `data_var`: the samples' variance of each mean, `used_var`: what
// `cov` carries (both without the angle noise).
void CorrelatedModelCovariance(const Dataset& data, const NoiseModel& model,
                               const std::vector<Eigen::Vector3d>& data_var,
                               const std::vector<Eigen::Vector3d>& used_var,
                               ObservationNoise* out) {
  const int n = static_cast<int>(data.positions.size());
  std::vector<TimeSpan> spans;
  for (const PositionData& p : data.positions)
    spans.push_back(SampleSpan(p.time_first_s, p.time_last_s, p.count));
  out->mean_var.resize(n, 3);
  for (int k = 0; k < n; ++k) out->mean_var.row(k) = used_var[k].transpose();
  for (int i = 0; i < 3; ++i) {
    Eigen::MatrixXd s = MeanErrorCovariance(model.axis[i], spans);
    for (int k = 0; k < n; ++k) s(k, k) = std::max(s(k, k), data_var[k][i]);
    out->mean_cov[i] = s;
  }
}

void NoiseModelWarnings(const Dataset& data, const NoiseOptions& noise, ObservationNoise* out) {
  out->noise_model = true;
  if (out->from_residuals) {
    out->warnings.push_back(data.source + ": noise.model " + noise.model_path +
                            " not used: the positions are single rows (no dwell)");
    return;
  }
  for (int i = 0; i < 3; ++i) {
    if (out->data_wins[i] == 0) continue;
    out->warnings.push_back(data.source + ": axis " + "xyz"[i] + ": at " +
                            std::to_string(out->data_wins[i]) + " of " +
                            std::to_string(data.positions.size()) +
                            " positions the samples' own scatter exceeds the noise model (" +
                            noise.model_path + ") at the dwell: the scatter is used there");
  }
}

}  // namespace

const char* ObservationNoise::SigmaSource() const {
  return from_residuals ? "residuals" : given ? "given" : noise_model ? "noise_model" : "scatter";
}

Expected<ObservationNoise> ComputeObservationNoise(const Dataset& data, const Calibration& at,
                                                   const NoiseOptions& noise) {
  ObservationNoise out;
  if (data.row_sigma_columns && data.row_sigma.empty()) {
    return InvalidInput(data.source +
                        ": columns sx, sy, sz were read but not declared the sigma of the mean "
                        "or of a sample (ApplyRowSigma; ingest.row_sigma)");
  }
  // Sigmas the file gives for each mean win over a noise model: they are the
  // lab's own statement about these very means.
  if (data.row_sigma == "mean") return GivenNoise(data, at, noise);
  out.from_residuals = data.SingleSamplePositions();
  if (!out.from_residuals) CorrelationRatios(data, noise, &out);
  Eigen::Vector3d inflate = Eigen::Vector3d::Ones();
  for (int i = 0; i < 3; ++i)
    if (out.correlation_ratio[i] > noise.correlation_ratio) inflate[i] = out.correlation_ratio[i];
  Eigen::Vector3d pooled_ss = Eigen::Vector3d::Zero();
  long pooled_dof = 0;
  const Pooled pooled = PoolScatter(data);
  std::vector<Eigen::Vector3d> data_var, used_var;  // noise.model: before and after it
  for (const PositionData& p : data.positions) {
    Eigen::Vector3d var;
    if (out.from_residuals) {
      const double s = noise.sigma_floor > 0.0 ? noise.sigma_floor : 1.0;
      var.setConstant(s * s);
    } else {
      for (int i = 0; i < 3; ++i) {
        const double s = std::max(p.stddev[i], noise.sigma_floor);
        if (p.count < 2 && noise.sigma_floor <= 0.0) {
          return InvalidInput(data.source + ":" + std::to_string(p.first_line) + ": position '" +
                              p.label +
                              "' has a single sample while others have many: its scatter is "
                              "unknown; set noise.sigma_floor or give every position its samples");
        }
        if (!(s > 0.0)) {
          return InvalidInput(data.source + ":" + std::to_string(p.first_line) + ": position '" +
                              p.label + "' has zero scatter on axis " + "xyz"[i] +
                              " (quantised output?): set noise.sigma_floor to the output's "
                              "resolution / sqrt(12)");
        }
        // s^2 is itself estimated from n samples: E[1/s^2] = (n-1)/((n-3) sigma^2),
        // so weights 1/s^2 would overstate the information by that factor
        // (measured by Monte Carlo: NEES +4.6% at n = 100). Inflate to undo it.
        // Below kMinSamplesForOwnScatter the own scatter is too uncertain (no
        // finite E[1/s^2] at n <= 3): the pooled scatter, with its own dof.
        const double n = static_cast<double>(p.count);
        var[i] = SmallSampleRule(p, i, s, pooled, noise.sigma_floor) / n * inflate[i];
      }
      if (p.count > 1) {
        pooled_ss += p.stddev.cwiseProduct(p.stddev) * static_cast<double>(p.count - 1);
        pooled_dof += p.count - 1;
      }
    }
    if (noise.model && !out.from_residuals) {
      data_var.push_back(var);
      if (Status s = ApplyNoiseModel(data, p, *noise.model, &var, &out); !s.ok()) return s;
      used_var.push_back(var);
    }
    Eigen::Matrix3d cov = var.asDiagonal();
    cov += AngleCovariance(at, p.tilt_deg, p.rotary_deg, noise.angle_sigma_arcsec);
    out.cov.push_back(cov);
  }
  if (noise.model && !out.from_residuals)
    CorrelatedModelCovariance(data, *noise.model, data_var, used_var, &out);
  if (noise.model) NoiseModelWarnings(data, noise, &out);
  if (pooled_dof > 0) out.sample_sigma = (pooled_ss / static_cast<double>(pooled_dof)).cwiseSqrt();
  return out;
}

std::vector<Eigen::Matrix3d> PlannedObservationNoise(const std::vector<Position>& positions,
                                                     const Calibration& at, double sigma,
                                                     int samples, double angle_sigma_arcsec) {
  std::vector<Eigen::Matrix3d> out;
  const double var = sigma * sigma / std::max(1, samples);
  for (const Position& p : positions) {
    Eigen::Matrix3d cov = Eigen::Matrix3d::Identity() * var;
    cov += AngleCovariance(at, p.tilt_deg, p.rotary_deg, angle_sigma_arcsec);
    out.push_back(cov);
  }
  return out;
}

Eigen::MatrixXd StackedCovariance(const std::vector<Eigen::Matrix3d>& cov,
                                  const ObservationNoise& noise) {
  const int n = static_cast<int>(cov.size());
  Eigen::MatrixXd s = Eigen::MatrixXd::Zero(3 * n, 3 * n);
  for (int k = 0; k < n; ++k) s.block<3, 3>(3 * k, 3 * k) = cov[k];
  if (!noise.Correlated() || noise.mean_cov[0].rows() != n) return s;
  for (int i = 0; i < 3; ++i) {
    for (int p = 0; p < n; ++p) {
      for (int q = 0; q < n; ++q) s(3 * p + i, 3 * q + i) += noise.mean_cov[i](p, q);
      s(3 * p + i, 3 * p + i) -= noise.mean_var(p, i);
    }
  }
  return s;
}

Eigen::MatrixXd WhitenStacked(const std::vector<Eigen::Matrix3d>& w, const Eigen::MatrixXd& sigma) {
  const int n = static_cast<int>(w.size());
  Eigen::MatrixXd out(3 * n, 3 * n);
  for (int p = 0; p < n; ++p)
    for (int q = 0; q < n; ++q)
      out.block<3, 3>(3 * p, 3 * q) = w[p] * sigma.block<3, 3>(3 * p, 3 * q) * w[q].transpose();
  return out;
}

bool SqrtInformation(const Eigen::Matrix3d& cov, Eigen::Matrix3d* w) {
  Eigen::LLT<Eigen::Matrix3d> llt(cov);
  if (llt.info() != Eigen::Success) return false;
  *w = llt.matrixL().solve(Eigen::Matrix3d::Identity());
  w->triangularView<Eigen::StrictlyUpper>().setZero();
  return true;
}

Eigen::MatrixXd WhitenedModelJacobian(const std::vector<Position>& positions,
                                      const std::vector<Eigen::Matrix3d>& sqrt_info,
                                      const Calibration& at) {
  Eigen::MatrixXd j(3 * positions.size(), kNumParams);
  for (size_t k = 0; k < positions.size(); ++k) {
    const ModelJacobian mj = EvaluateModelJacobian(at, positions[k]);
    j.middleRows<3>(3 * k) = sqrt_info[k] * mj.params;
  }
  return j;
}

}  // namespace abical
