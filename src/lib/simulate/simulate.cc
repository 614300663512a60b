#include "abical/simulate.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "abical/status.h"
#include "util/io_util.h"
#include "util/stats.h"
#include "util/yaml_util.h"

namespace abical {

Status SimulationOptions::Validate() const {
  std::vector<std::string> bad;
  if (samples_per_position < 1 || samples_per_position > limits::kMaxSamplesPerPosition) {
    bad.push_back("--samples must be in 1.." + std::to_string(limits::kMaxSamplesPerPosition) +
                  ", not " + std::to_string(samples_per_position));
  }
  if (!(sigma >= 0.0 && std::isfinite(sigma))) {
    bad.push_back("--sigma must be a finite number >= 0, not " + FormatDouble(sigma));
  }
  if (!(angle_sigma_arcsec >= 0.0 && std::isfinite(angle_sigma_arcsec))) {
    bad.push_back("--angle-sigma-arcsec must be a finite number >= 0, not " +
                  FormatDouble(angle_sigma_arcsec));
  }
  if (!(sample_rate_hz > 0.0 && std::isfinite(sample_rate_hz))) {
    bad.push_back("--rate must be a finite number > 0, not " + FormatDouble(sample_rate_hz));
  }
  return bad.empty() ? Status::Ok() : InvalidInput(JoinLines(bad));
}

Expected<Calibration> ParseTruthYaml(const std::string& text, const std::string& source) {
  auto root = yaml::Load(text, source);
  if (!root.ok()) return root.status();
  if (!root->IsMap())
    return InvalidInput(source + ": a truth file is a map of parameter names to values");
  Calibration c;
  std::vector<std::string> errors;
  yaml::ForEachNumber(
      *root, source, "abical_truth",
      [&](const std::string& key, double v, const std::string& where) {
        if (auto id = ParamIdFromName(key)) {
          c.Set(*id, v);
        } else {
          errors.push_back(where + ": unknown parameter '" + key +
                           "' (the names of docs/model.md)");
        }
      },
      &errors);
  for (int i = 0; i < 3; ++i) {
    if (c.scale[i] == 0.0) errors.push_back(source + ": scale_" + "xyz"[i] + " must not be 0");
  }
  if (!errors.empty()) return InvalidInput(JoinLines(errors));
  return c;
}

Expected<Calibration> LoadTruthFile(const std::string& path) {
  auto text = ReadWholeFile(path);
  if (!text.ok()) return text.status();
  return ParseTruthYaml(*text, path);
}

std::string TruthToYaml(const Calibration& truth) {
  std::string s;
  for (ParamId id : AllParams()) {
    // The drift (bias_x_dt..) only when there is one: a truth without keeps its old text.
    if (BlockOf(id) == Block::kDrift && truth.Get(id) == 0.0) continue;
    s += std::string(ParamName(id)) + ": " + FormatDouble(truth.Get(id)) + "\n";
  }
  return s;
}

namespace {

// The drift's reference time of a simulated run: the mean of its samples'
// times (sample j of position k at (k n + j) / rate), which is also the mean
// of the positions' mean times that the fit's --drift bias takes.
double RunTimeReference(size_t positions, double samples_per_position, double rate_hz) {
  return 0.5 * (static_cast<double>(positions) * samples_per_position - 1.0) / rate_hz;
}

// Position p's noiseless output, its tilt and rotary each off by one draw of
// the angle-setting noise (sa, rad): two normals from `rng`, in that order.
Eigen::Vector3d DrawCleanOutput(const Calibration& truth, const Position& p, double sa,
                                NormalRng& rng) {
  const double dt = sa * rng.Normal();
  const double dr = sa * rng.Normal();
  return PredictOutput<double>(truth.bias.data(), truth.scale.data(), truth.mis.data(),
                               truth.k2.data(), truth.table.data(), p.tilt_deg * kDegToRad + dt,
                               p.rotary_deg * kDegToRad + dr);
}

// Position k's record without its statistics: label, commanded angles, its
// `count` samples per position and their time span as the CSV's time_s
// column has them.
PositionData SimulatedPosition(const Scheme& scheme, size_t k, long count,
                               const SimulationOptions& o) {
  PositionData p;
  p.label = std::to_string(k + 1);
  p.tilt_deg = scheme.positions[k].tilt_deg;
  p.rotary_deg = scheme.positions[k].rotary_deg;
  p.count = count;
  p.temp_mean_c = p.temp_min_c = p.temp_max_c = NAN;
  const double first = static_cast<double>(k) * static_cast<double>(count);
  p.time_first_s = first / o.sample_rate_hz;
  p.time_last_s = (first + static_cast<double>(count) - 1.0) / o.sample_rate_hz;
  return p;
}

// Calls on_sample(position index, sample index, v) in file order.
template <typename Fn>
void Generate(const Calibration& truth, const Scheme& scheme, const SimulationOptions& o,
              Fn&& on_sample) {
  NormalRng rng(o.seed);
  const double sa = o.angle_sigma_arcsec * kArcsecToRad;
  // A linear bias drift about t_ref, the mean of the positions' mean times
  // (what the fit's --drift bias takes as its reference).
  const bool drifts = truth.drift[0] != 0.0 || truth.drift[1] != 0.0 || truth.drift[2] != 0.0;
  const double t_ref =
      RunTimeReference(scheme.positions.size(), o.samples_per_position, o.sample_rate_hz);
  for (size_t k = 0; k < scheme.positions.size(); ++k) {
    const Eigen::Vector3d clean = DrawCleanOutput(truth, scheme.positions[k], sa, rng);
    for (int s = 0; s < o.samples_per_position; ++s) {
      Eigen::Vector3d v;
      for (int i = 0; i < 3; ++i) v[i] = clean[i] + o.sigma * rng.Normal();
      if (drifts) {
        // bias_i_dt (t - t_ref) at this sample's time_s (sample / rate).
        const double t = static_cast<double>(k * o.samples_per_position + s) / o.sample_rate_hz;
        for (int i = 0; i < 3; ++i) v[i] += truth.drift[i] * (t - t_ref);
      }
      on_sample(k, s, v);
    }
  }
}

}  // namespace

void SimulateCsvTo(const Calibration& truth, const Scheme& scheme, const SimulationOptions& o,
                   const std::function<void(std::string_view)>& sink) {
  // Rows go out in pieces of about 1 MiB: constant memory for any run.
  constexpr size_t kPiece = 1 << 20;
  std::string out = "position,tilt_deg,rotary_deg,time_s,vx,vy,vz\n";
  out.reserve(kPiece + 512);
  long sample = 0;
  size_t label_k = static_cast<size_t>(-1);
  std::string prefix;  // "k,tilt,rotary," of the current position
  Generate(truth, scheme, o, [&](size_t k, int, const Eigen::Vector3d& v) {
    if (k != label_k) {
      const Position& p = scheme.positions[k];
      prefix = std::to_string(k + 1) + "," + FormatDouble(p.tilt_deg) + "," +
               FormatDouble(p.rotary_deg) + ",";
      label_k = k;
    }
    out += prefix;
    out += FormatDouble(static_cast<double>(sample++) / o.sample_rate_hz);
    for (int i = 0; i < 3; ++i) {
      out += ',';
      out += FormatDouble(v[i]);
    }
    out += '\n';
    if (out.size() >= kPiece) {
      sink(out);
      out.clear();
    }
  });
  if (!out.empty()) sink(out);
}

std::string SimulateCsv(const Calibration& truth, const Scheme& scheme,
                        const SimulationOptions& o) {
  std::string text;
  SimulateCsvTo(truth, scheme, o, [&](std::string_view piece) { text.append(piece); });
  return text;
}

Dataset SimulateDataset(const Calibration& truth, const Scheme& scheme,
                        const SimulationOptions& o) {
  Dataset d;
  d.source = "simulated";
  std::vector<RunningStats> stats(scheme.positions.size());
  Generate(truth, scheme, o, [&](size_t k, int, const Eigen::Vector3d& v) { stats[k].Add(v); });
  for (size_t k = 0; k < scheme.positions.size(); ++k) {
    PositionData p = SimulatedPosition(scheme, k, stats[k].count, o);
    p.mean = stats[k].mean;
    p.stddev = stats[k].Stddev();
    d.positions.push_back(p);
    d.total_samples += p.count;
  }
  return d;
}

Dataset SimulateDatasetStatistics(const Calibration& truth, const Scheme& scheme,
                                  const SimulationOptions& o) {
  Dataset d;
  d.source = "simulated";
  NormalRng rng(o.seed);
  const double sa = o.angle_sigma_arcsec * kArcsecToRad;
  const long n = std::max(o.samples_per_position, 1);
  const double nd = static_cast<double>(n);
  const double sigma_mean = o.sigma / std::sqrt(nd);
  // The times and the drift as Generate has them: sample j of position k at
  // (k n + j) / rate, a drift bias_i_dt (t - t_ref) about the mean time.
  const double t_ref = RunTimeReference(scheme.positions.size(), nd, o.sample_rate_hz);
  // Sum over a position's samples of (t_j - t_mid)^2 = (n^3 - n) / 12 / rate^2.
  const double ramp_ss = (nd * nd * nd - nd) / 12.0 / (o.sample_rate_hz * o.sample_rate_hz);
  for (size_t k = 0; k < scheme.positions.size(); ++k) {
    const Eigen::Vector3d clean = DrawCleanOutput(truth, scheme.positions[k], sa, rng);
    PositionData p = SimulatedPosition(scheme, k, n, o);
    const double t_mid = 0.5 * (p.time_first_s + p.time_last_s);
    for (int i = 0; i < 3; ++i) {
      p.mean[i] = clean[i] + truth.drift[i] * (t_mid - t_ref) + sigma_mean * rng.Normal();
      if (n < 2) {
        p.stddev[i] = 0.0;
        continue;
      }
      // (n - 1) s^2 / sigma^2: chi-square(n - 1), noncentral with a drift
      // inside the dwell (lambda = drift^2 ramp_ss / sigma^2), drawn as
      // chi-square(n - 2) + (Z + sqrt(lambda))^2.
      const double ramp = truth.drift[i] * truth.drift[i] * ramp_ss;
      double q;
      if (ramp == 0.0) {
        q = o.sigma * o.sigma * Chi2Draw(rng, nd - 1.0);
      } else {
        const double central = n > 2 ? Chi2Draw(rng, nd - 2.0) : 0.0;
        const double z = rng.Normal() * o.sigma + std::sqrt(ramp);
        q = o.sigma * o.sigma * central + z * z;
      }
      p.stddev[i] = std::sqrt(q / (nd - 1.0));
    }
    d.positions.push_back(p);
    d.total_samples += p.count;
  }
  return d;
}

}  // namespace abical
