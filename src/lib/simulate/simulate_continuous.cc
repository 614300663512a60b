#include "abical/simulate.h"

#include <unistd.h>
#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "util/io_util.h"
#include "util/stats.h"

namespace abical {
namespace {

// Shortest ramp: a move of a few degrees still takes this long.
constexpr double kMinMoveS = 0.5;
// The overshoot is cut to exactly zero after this many decay times
// (e^-6 = 0.25%: a table's controller has settled to its encoder by then).
constexpr double kOvershootCutTau = 6.0;

struct Segment {
  bool moving = false;
  int position = 0;  // dwell: the position; move: the target
  double start_s = 0.0, end_s = 0.0;
  double from_tilt = 0.0, from_rotary = 0.0;  // deg, actual (with setting error)
  double to_tilt = 0.0, to_rotary = 0.0;
};

class TextOut {
 public:
  explicit TextOut(const std::function<void(std::string_view)>& sink) : sink_(sink) {
    buf_.reserve(kFlush + 256);
  }
  ~TextOut() { Flush(); }
  void Str(std::string_view s) { buf_.append(s); }
  void Fixed(double v, int decimals) {
    char b[64];
    auto r = std::to_chars(b, b + sizeof(b), v, std::chars_format::fixed, decimals);
    buf_.append(b, r.ptr);
  }
  void Int(long v) {
    char b[24];
    auto r = std::to_chars(b, b + sizeof(b), v);
    buf_.append(b, r.ptr);
  }
  void EndRow() {
    buf_ += '\n';
    if (buf_.size() >= kFlush) Flush();
  }
  void Flush() {
    if (!buf_.empty()) sink_(buf_);
    buf_.clear();
  }

 private:
  static constexpr size_t kFlush = 1 << 20;
  const std::function<void(std::string_view)>& sink_;
  std::string buf_;
};

}  // namespace

std::vector<SimulatedDwell> SimulateContinuous(const Calibration& truth, const Scheme& scheme,
                                               const ContinuousSimulationOptions& o,
                                               const std::function<void(std::string_view)>& sink) {
  NormalRng rng(o.seed);
  const double sa_deg = o.angle_sigma_arcsec / 3600.0;
  // The schedule: dwell, move, dwell, ...
  std::vector<Segment> plan;
  std::vector<SimulatedDwell> dwells;
  double t = 0.0, tilt = 0.0, rotary = 0.0;
  for (size_t k = 0; k < scheme.positions.size(); ++k) {
    const Position& p = scheme.positions[k];
    const double to_tilt = p.tilt_deg + sa_deg * rng.Normal();
    const double to_rotary = p.rotary_deg + sa_deg * rng.Normal();
    if (k > 0 && !o.back_to_back) {
      const double dist = std::max(std::abs(to_tilt - tilt), std::abs(to_rotary - rotary));
      // Cosine ramp: peak rate is pi/2 * distance / duration.
      const double dur = std::max(kMinMoveS, kPi / 2.0 * dist / o.rate_deg_s);
      plan.push_back({true, static_cast<int>(k), t, t + dur, tilt, rotary, to_tilt, to_rotary});
      t += dur;
    }
    const double dwell = o.dwell_s * (1.0 + o.dwell_jitter * (2.0 * rng.Uniform() - 1.0));
    plan.push_back({false, static_cast<int>(k), t, t + dwell, tilt, rotary, to_tilt, to_rotary});
    dwells.push_back({t, t + dwell});
    t += dwell;
    tilt = to_tilt;
    rotary = to_rotary;
  }
  const double end_s = t;
  // A linear bias drift about the mean of the dwells' mid-times (near the
  // fit's t_ref, the mean of the detected intervals' mid-times).
  const bool drifts = truth.drift[0] != 0.0 || truth.drift[1] != 0.0 || truth.drift[2] != 0.0;
  double t_ref = 0.0;
  for (const SimulatedDwell& d : dwells) t_ref += 0.5 * (d.start_s + d.end_s) / dwells.size();

  TextOut out(sink);
  out.Str(o.labelled ? "position,tilt_deg,rotary_deg," : "");
  out.Str(o.time_column ? "time_s,vx,vy,vz" : "vx,vy,vz");
  out.Str(o.temperature ? ",temp_c\n" : "\n");
  size_t seg = 0;
  int cached_position = -1;  // the noiseless output while at rest is computed once
  Eigen::Vector3d rest = Eigen::Vector3d::Zero();
  // The AR(1) noise state, started in its stationary distribution (no draw
  // for white noise: the streams of earlier versions stay the same).
  Eigen::Vector3d ar = Eigen::Vector3d::Zero();
  if (o.ar1 != 0.0) ar = Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal());
  const double overshoot_end = kOvershootCutTau * o.overshoot_tau_s;
  for (long i = 0;; ++i) {
    const double ts = static_cast<double>(i) / o.sample_rate_hz;
    if (ts >= end_s) break;
    while (plan[seg].end_s <= ts && seg + 1 < plan.size()) ++seg;
    const Segment& s = plan[seg];
    const double dt = ts - s.start_s;
    Eigen::Vector3d v;
    bool settled = false;
    if (s.moving) {
      const double w = 0.5 * (1.0 - std::cos(kPi * dt / (s.end_s - s.start_s)));
      v = PredictOutput(truth, s.from_tilt + w * (s.to_tilt - s.from_tilt),
                        s.from_rotary + w * (s.to_rotary - s.from_rotary));
      for (int a = 0; a < 3; ++a)
        v[a] += o.vibration *
                (std::sin(2.0 * kPi * o.vibration_hz * ts + 2.1 * a) + 0.3 * rng.Normal());
    } else if (s.position > 0 && o.overshoot_deg > 0 && dt < overshoot_end) {
      const double e = o.overshoot_deg * std::exp(-dt / o.overshoot_tau_s) *
                       std::cos(2.0 * kPi * o.overshoot_hz * dt);
      const double st = s.to_tilt > s.from_tilt ? 1.0 : s.to_tilt < s.from_tilt ? -1.0 : 0.0;
      const double sr = s.to_rotary > s.from_rotary   ? 1.0
                        : s.to_rotary < s.from_rotary ? -1.0
                                                      : 0.0;
      v = PredictOutput(truth, s.to_tilt + st * e, s.to_rotary + sr * e);
    } else {
      if (cached_position != s.position) {
        rest = PredictOutput(truth, s.to_tilt, s.to_rotary);
        cached_position = s.position;
      }
      v = rest;
      settled = true;
    }
    const double f = static_cast<size_t>(s.position) < o.sigma_factors.size()
                         ? o.sigma_factors[s.position]
                         : 1.0;
    if (drifts)
      for (int a = 0; a < 3; ++a) v[a] += truth.drift[a] * (ts - t_ref);
    for (int a = 0; a < 3; ++a) {
      // AR(1) with stationary variance 1 (white when ar1 = 0).
      ar[a] = o.ar1 * ar[a] + std::sqrt(1.0 - o.ar1 * o.ar1) * rng.Normal();
      v[a] += f * o.sigma * ar[a];
    }
    if (o.gap_at_s >= 0.0 && ts >= o.gap_at_s && ts < o.gap_at_s + o.gap_s) continue;
    if (o.labelled) {
      if (!settled) continue;
      const Position& p = scheme.positions[s.position];
      out.Int(s.position + 1);
      out.Str(",");
      out.Fixed(p.tilt_deg, 6);
      out.Str(",");
      out.Fixed(p.rotary_deg, 6);
      out.Str(",");
    }
    if (o.time_column) {
      out.Fixed(o.time_resolution_s > 0.0
                    ? std::floor(ts / o.time_resolution_s + 1e-9) * o.time_resolution_s
                    : ts,
                4);
    }
    for (int a = 0; a < 3; ++a) {
      if (o.time_column || a > 0) out.Str(",");
      out.Fixed(v[a], o.decimals);
    }
    if (o.temperature) {
      out.Str(",");
      out.Fixed(25.0 + 0.5 * ts / 3600.0, 3);
    }
    out.EndRow();
  }
  out.Flush();
  return dwells;
}

double ContinuousLogRows(const Scheme& scheme, const ContinuousSimulationOptions& o) {
  // The schedule of SimulateContinuous with the longest dwells and the
  // setting errors taken as 1 deg (far beyond any angle_sigma_arcsec).
  double t = 0.0;
  for (size_t k = 0; k < scheme.positions.size(); ++k) {
    const Position& p = scheme.positions[k];
    if (k > 0) {
      const Position& q = scheme.positions[k - 1];
      const double dist =
          std::max(std::abs(p.tilt_deg - q.tilt_deg), std::abs(p.rotary_deg - q.rotary_deg)) + 2.0;
      t += std::max(kMinMoveS, kPi / 2.0 * dist / o.rate_deg_s);
    }
    t += o.dwell_s * (1.0 + std::abs(o.dwell_jitter));
  }
  return t * o.sample_rate_hz + 1.0;
}

std::string SimulateContinuousCsv(const Calibration& truth, const Scheme& scheme,
                                  const ContinuousSimulationOptions& options,
                                  std::vector<SimulatedDwell>* dwells) {
  std::string text;
  auto d = SimulateContinuous(truth, scheme, options,
                              [&](std::string_view piece) { text.append(piece); });
  if (dwells) *dwells = std::move(d);
  return text;
}

Status WriteContinuousCsv(const std::string& path, const Calibration& truth, const Scheme& scheme,
                          const ContinuousSimulationOptions& options,
                          std::vector<SimulatedDwell>* dwells) {
  std::vector<SimulatedDwell> d;
  Status s = WriteFileAtomicStreamed(path, [&](const std::function<void(std::string_view)>& sink) {
    d = SimulateContinuous(truth, scheme, options, sink);
  });
  if (s.ok() && dwells) *dwells = std::move(d);
  return s;
}

}  // namespace abical
