#include "abical/ingest.h"

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <limits>
#include <memory>

#include "abical/model.h"
#include "util/batch_means.h"
#include "util/io_util.h"

namespace abical {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Intervals listed in full in a refusal; more are summarised by count.
constexpr size_t kMaxListed = 40;

// The row layout of a ContinuousReadFn.
enum Col { kTime = 0, kVx, kVy, kVz, kTemp };
// Log variance ratios beyond this many of their standard deviations break a
// run (6: rare even for strongly correlated noise, whose ratios scatter more).
constexpr double kVarRatioZ = 6.0;
// Window-mean steps of a run before their RMS joins the jump's scale.
constexpr double kMinSteps = 4.0;
// Runs this much less than static.min_dwell_s are motion: not listed.
constexpr double kListedDwellFraction = 0.5;
// A shorter candidate touching a longer one whose mean is this close, in
// sample sigmas, is its settling (or a split of it): rejected.
constexpr double kSettlingSigmas = 5.0;
// ... and lasting at most this fraction of it (holds back to back are alike).
constexpr double kSettlingFraction = 0.25;
// Positive time steps seen before a long one can be called a gap.
constexpr long kMinStepsForGap = 20;
// Rejected candidates named in full on stderr; more are counted.
constexpr size_t kMaxRejectedListed = 8;

std::string Num(double v, int decimals = 2) {
  char b[32];
  std::snprintf(b, sizeof(b), "%.*f", decimals, v);
  return b;
}

// ContinuousCsvSpec's rows (vx, vy, vz, time_s, temp_c) in the
// ContinuousReadFn layout (time_s, vx, vy, vz, temp_c).
CsvRowFn InContinuousOrder(const CsvRowFn& fn) {
  return [fn](const CsvRow& r) {
    double v[5] = {r.values[3], r.values[0], r.values[1], r.values[2], r.values[4]};
    CsvRow out = r;
    out.values = v;
    return fn(out);
  };
}

// Welford summary of consecutive samples; Merge is Chan's pairwise update.
struct Summary {
  long n = 0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Vector3d m2 = Eigen::Vector3d::Zero();
  double t0 = 0.0, t1 = 0.0;
  long line0 = 0, line1 = 0;
  double temp_sum = 0.0;
  long temp_n = 0;
  double temp_min = kInf, temp_max = -kInf;
  // Sum of (index in this summary) x value, for a window's linear trend;
  // not kept by Merge.
  Eigen::Vector3d kx = Eigen::Vector3d::Zero();

  void Add(long line, double t, const Eigen::Vector3d& v, double temp) {
    if (n == 0) {
      t0 = t;
      line0 = line;
    }
    kx += static_cast<double>(n) * v;
    ++n;
    const Eigen::Vector3d d = v - mean;
    mean += d / static_cast<double>(n);
    m2 += d.cwiseProduct(v - mean);
    t1 = t;
    line1 = line;
    if (!std::isnan(temp)) {
      temp_sum += temp;
      ++temp_n;
      temp_min = std::min(temp_min, temp);
      temp_max = std::max(temp_max, temp);
    }
  }
  // `o` follows this summary in time.
  void Merge(const Summary& o) {
    if (o.n == 0) return;
    if (n == 0) {
      *this = o;
      return;
    }
    const double na = static_cast<double>(n), nb = static_cast<double>(o.n);
    const Eigen::Vector3d d = o.mean - mean;
    mean += d * (nb / (na + nb));
    m2 += o.m2 + d.cwiseProduct(d) * (na * nb / (na + nb));
    n += o.n;
    t1 = o.t1;
    line1 = o.line1;
    temp_sum += o.temp_sum;
    temp_n += o.temp_n;
    temp_min = std::min(temp_min, o.temp_min);
    temp_max = std::max(temp_max, o.temp_max);
  }
  Eigen::Vector3d Variance() const {
    if (n < 2) return Eigen::Vector3d::Zero();
    return m2 / static_cast<double>(n - 1);
  }
  // A window's linear trend against its detrended scatter, per axis: the F
  // ratio trend_ss / (residual_ss / (n - 2)); 0 with fewer than 3 samples.
  Eigen::Vector3d TrendF() const {
    Eigen::Vector3d f = Eigen::Vector3d::Zero();
    if (n < 3) return f;
    const double nn = static_cast<double>(n), kbar = 0.5 * (nn - 1.0);
    const double sxx = nn * (nn * nn - 1.0) / 12.0;
    for (int i = 0; i < 3; ++i) {
      const double sxy = kx[i] - nn * kbar * mean[i];
      const double trend = sxy * sxy / sxx;
      const double resid = std::max(m2[i] - trend, 0.0) / (nn - 2.0);
      const double q = 1e-12 * std::max(1.0, std::abs(mean[i]));
      f[i] = trend / std::max(resid, q * q);
    }
    return f;
  }
};

// A running quantile over log-spaced bins (16 per decade, 1e-30 to 1e30;
// bin 0 holds exact zeros and anything smaller): fixed memory, O(1) amortised
// per value, 15% resolution, which is plenty against a threshold factor of 10.
class QuantileHistogram {
 public:
  explicit QuantileHistogram(double p) : p_(p) {}

  void Add(double v) {
    // A log's time steps repeat: the last value's bin (and the quantile's
    // value below) are kept instead of a log10 and a pow per sample.
    if (!(v == last_v_)) last_v_ = v, last_bin_ = Bin(v);
    const int j = last_bin_;
    ++counts_[j];
    ++total_;
    if (j <= b_) ++cum_;
    const long r = static_cast<long>(p_ * static_cast<double>(total_ - 1));
    while (cum_ <= r) cum_ += counts_[++b_];
    while (b_ > 0 && cum_ - counts_[b_] > r) cum_ -= counts_[b_--];
  }
  double Value() const {
    if (total_ == 0) return kInf;
    if (b_ == 0) return 0.0;
    if (b_ != value_bin_)
      value_bin_ = b_, value_ = std::pow(10.0, kMinExp + (b_ - 0.5) / kPerDecade);
    return value_;
  }

 private:
  static constexpr int kPerDecade = 16, kMinExp = -30, kMaxExp = 30;
  static constexpr int kBins = 2 + (kMaxExp - kMinExp) * kPerDecade;
  static int Bin(double v) {
    if (!(v >= 1e-30)) return 0;
    const int j = 1 + static_cast<int>(std::floor((std::log10(v) - kMinExp) * kPerDecade));
    return std::min(j, kBins - 1);
  }
  double p_;
  std::array<long, kBins> counts_{};
  long total_ = 0;
  int b_ = 0;     // the quantile's bin
  long cum_ = 0;  // values in bins 0..b_
  double last_v_ = std::numeric_limits<double>::quiet_NaN();
  int last_bin_ = 0;
  mutable int value_bin_ = -1;  // Value()'s cache: the bin and its value
  mutable double value_ = 0.0;
};

// A still run: the used part (after any settling cut), the whole run, the
// within-window noise and the batch-means variance of the used mean.
struct Candidate {
  Summary run;                                          // every window of the still run
  Summary used;                                         // the averaged part
  Eigen::Vector3d noise_var = Eigen::Vector3d::Zero();  // pooled within-window variance
  Eigen::Vector3d mean_var = Eigen::Vector3d::Zero();
  std::string rejected;                          // why it is not used ("" when it is)
  Eigen::Vector3d m2 = Eigen::Vector3d::Zero();  // within-window sums of squares
  long dof = 0;
  std::vector<Summary> windows;  // until Finalise
};

// The streaming detector: fed one sample at a time (static_detect.h).
class Detector {
 public:
  Detector(const std::string& source, const StaticDetectOptions& o)
      : source_(source), o_(o), dt_hist_(0.5) {}

  Status Sample(const CsvRow& r) {
    double t = r.values[kTime];
    if (std::isnan(t)) {
      if (!(o_.rate_hz > 0.0)) {
        return InvalidInput(source_ + ":" + std::to_string(r.line) +
                            ": no time_s: a log without a time column needs its sample rate "
                            "(--rate HZ or sensor.rate_hz in the config)");
      }
      t = static_cast<double>(samples_) / o_.rate_hz;
    }
    if (samples_ > 0) {
      if (t < last_t_) {
        return InvalidInput(source_ + ":" + std::to_string(r.line) + ": time_s " + Num(t, 6) +
                            " goes back (previous row: " + Num(last_t_, 6) +
                            "): a continuous log's time must not decrease");
      }
      const double dt = t - last_t_;
      if (dt == 0.0) {
        ++repeated_;
      } else {
        if (steps_ >= kMinStepsForGap && dt > o_.max_gap_factor * dt_hist_.Value()) {
          ++gaps_;
          if (gaps_ <= static_cast<long>(kMaxListed)) {
            notes_.push_back("a gap of " + Num(dt, 3) + " s in time_s between lines " +
                             std::to_string(last_line_) + " and " + std::to_string(r.line) + " (" +
                             Num(last_t_, 3) + " to " + Num(t, 3) + " s; median step " +
                             Num(dt_hist_.Value(), 4) + " s): no still interval spans it");
          }
          if (Status s = EndWindow(); !s.ok()) return s;
          if (Status s = CloseSegment(); !s.ok()) return s;
          gap_since_last_ = true;
        }
        dt_hist_.Add(dt);
        ++steps_;
      }
    }
    if (window_.n >= o_.min_window_samples && t - window_.t0 >= o_.window_s) {
      if (Status s = EndWindow(); !s.ok()) return s;
    }
    window_.Add(r.line, t, Eigen::Vector3d(r.values[kVx], r.values[kVy], r.values[kVz]),
                r.values[kTemp]);
    last_t_ = t;
    last_line_ = r.line;
    if (samples_ == 0) first_t_ = t;
    ++samples_;
    return Status::Ok();
  }

  Status Finish() {
    if (Status s = EndWindow(); !s.ok()) return s;
    if (Status s = CloseSegment(); !s.ok()) return s;
    if (open_last_) Finalise(&all_.back());
    open_last_ = false;
    if (gaps_ > static_cast<long>(kMaxListed)) {
      notes_.push_back(std::to_string(gaps_ - static_cast<long>(kMaxListed)) +
                       " more gaps in time_s");
    }
    if (repeated_ > 0) {
      notes_.push_back(std::to_string(repeated_) +
                       " rows repeat the previous row's time_s "
                       "(a coarse clock): they were kept with their stamps");
    }
    RejectShortAgainstTypical();
    RejectLoud();
    RejectSettling();
    return Status::Ok();
  }

  // The log's reference still noise: the noise_quantile quantile, per axis,
  // of the candidates' within-window sigma.
  Eigen::Vector3d Reference() const {
    Eigen::Vector3d ref = Eigen::Vector3d::Zero();
    std::vector<double> v;
    for (int i = 0; i < 3; ++i) {
      v.clear();
      for (const Candidate& c : all_)
        if (c.rejected.empty()) v.push_back(std::sqrt(c.noise_var[i]));
      if (v.empty()) continue;
      const size_t k = static_cast<size_t>(o_.noise_quantile * static_cast<double>(v.size() - 1));
      std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
      ref[i] = v[k];
    }
    return ref;
  }
  Eigen::Vector3d Threshold() const { return (o_.max_noise_ratio * Reference()).cwiseAbs2(); }
  // Every still run kept (used and rejected), in time order.
  const std::vector<Candidate>& all() const { return all_; }
  // Rejects the k-th used candidate (in candidates() order) for `why`.
  void RejectCandidate(size_t k, const std::string& why) {
    for (Candidate& c : all_) {
      if (!c.rejected.empty()) continue;
      if (k-- == 0) {
        c.rejected = why;
        return;
      }
    }
  }
  std::vector<Candidate> candidates() const {
    std::vector<Candidate> out;
    for (const Candidate& c : all_)
      if (c.rejected.empty()) out.push_back(c);
    return out;
  }
  std::vector<std::string>& notes() { return notes_; }
  long samples() const { return samples_; }
  long gaps() const { return gaps_; }
  long repeated() const { return repeated_; }
  double duration_s() const { return last_t_ - first_t_; }

 private:
  // The variance below which two windows cannot be told apart: the last
  // digits of doubles (a noiseless log has variance 0 or rounding only).
  static double VarFloor(double mean) {
    const double q = 1e-12 * std::max(1.0, std::abs(mean));
    return q * q;
  }

  Eigen::Vector3d LocalVar() const {
    return seg_m2_ / static_cast<double>(std::max<long>(seg_dof_, 1));
  }

  // Whether window `w` continues the open still run (static_detect.h).
  // Variances: |ln(a / b)| within kVarRatioZ standard deviations of a log
  // variance ratio (2 / dof each), and never beyond threshold_factor. Mean:
  // the jump's standard error is the larger of the white-noise one and the
  // scatter of the run's own steps between window means about their mean
  // (correlated noise and a hand's wander are part of a hold; a steady ramp,
  // steps all alike, is not).
  bool Agrees(const Summary& w) const {
    const Eigen::Vector3d s2 = LocalVar(), v = w.Variance();
    const Summary& prev = seg_windows_.back();
    const double j = o_.jump_factor;
    const double log_limit =
        std::min(std::log(o_.threshold_factor),
                 kVarRatioZ * std::sqrt(2.0 / static_cast<double>(w.n - 1) +
                                        2.0 / static_cast<double>(std::max<long>(seg_dof_, 1))));
    for (int i = 0; i < 3; ++i) {
      const double fl = VarFloor(w.mean[i]);
      const double a = std::max(v[i], fl), b = std::max(s2[i], fl);
      if (std::abs(std::log(a / b)) > log_limit) return false;
      double se2 = b * (1.0 / static_cast<double>(w.n) + 1.0 / static_cast<double>(prev.n));
      if (seg_steps_ >= kMinSteps) {
        const double mean_step = seg_step_[i] / seg_steps_;
        se2 = std::max(se2,
                       (seg_step2_[i] - seg_steps_ * mean_step * mean_step) / (seg_steps_ - 1.0));
      }
      if (std::abs(w.mean[i] - prev.mean[i]) > j * std::sqrt(se2)) return false;
    }
    return true;
  }

  // A window whose linear trend stands out of its own scatter (F above
  // jump_factor^2 x threshold_factor: far beyond what correlated noise gives
  // in a window) is motion, whatever the noise.
  bool Moving(const Summary& w) const {
    const double limit = o_.jump_factor * o_.jump_factor * o_.threshold_factor;
    return (w.TrendF().array() > limit).any();
  }

  void Extend(const Summary& w) {
    seg_step_ += w.mean - seg_windows_.back().mean;
    seg_step2_ += (w.mean - seg_windows_.back().mean).cwiseAbs2();
    ++seg_steps_;
    seg_windows_.push_back(w);
    seg_all_.Merge(w);
    seg_m2_ += w.m2;
    seg_dof_ += w.n - 1;
  }

  Status Start(const Summary& w) {
    if (Status s = CloseSegment(); !s.ok()) return s;
    in_segment_ = true;
    seg_windows_.assign(1, w);
    seg_all_ = w;
    seg_m2_ = w.m2;
    seg_dof_ = w.n - 1;
    seg_step_.setZero();
    seg_step2_.setZero();
    seg_steps_ = 0;
    return Status::Ok();
  }

  // One window may fail inside a run (a spike, a false alarm of the tests):
  // it is held back, and dropped when the next window agrees with the run.
  // Two failing in a row end the run; the held one may start the next.
  Status EndWindow() {
    Summary w = window_;
    window_ = Summary();
    if (w.n == 0) return Status::Ok();
    // A short window (before a gap, at the end) is too noisy to judge.
    if (w.n < o_.min_window_samples) return CloseSegment();
    const bool still = !Moving(w);
    if (in_segment_ && still && Agrees(w)) {
      has_held_ = false;
      Extend(w);
      return Status::Ok();
    }
    if (in_segment_ && !has_held_) {
      held_ = w;
      has_held_ = true;
      return Status::Ok();
    }
    const bool had_held = has_held_;
    const Summary held = held_;
    if (Status s = CloseSegment(); !s.ok()) return s;
    if (had_held) {
      if (!Moving(held)) {
        if (Status s = Start(held); !s.ok()) return s;
        if (still && Agrees(w)) {
          Extend(w);
          return Status::Ok();
        }
      }
    }
    if (still) return Start(w);
    return CloseSegment();
  }

  Status CloseSegment() {
    has_held_ = false;
    if (!in_segment_) return Status::Ok();
    in_segment_ = false;
    const double duration = seg_all_.t1 - seg_all_.t0;
    // One window alone, or a run well short of the minimum dwell, is motion
    // (or the window across a jump): not a candidate.
    if (seg_windows_.size() < 2 || duration < kListedDwellFraction * o_.min_dwell_s)
      return Status::Ok();
    if (static_cast<int>(all_.size()) >= o_.max_intervals) {
      return InvalidInput(source_ + ": more than " + std::to_string(o_.max_intervals) +
                          " still runs: not a calibration log (or raise static.min_dwell_s)");
    }
    Candidate c;
    c.run = seg_all_;
    c.m2 = seg_m2_;
    c.dof = seg_dof_;
    c.noise_var = LocalVar();
    c.windows = std::move(seg_windows_);
    seg_windows_.clear();
    if (open_last_ && MergeIntoLast(c)) return Status::Ok();
    if (open_last_) Finalise(&all_.back());
    all_.push_back(std::move(c));
    open_last_ = true;
    gap_since_last_ = false;
    return Status::Ok();
  }

  // A run split by a window or two that failed (a hand's twitch, its noise
  // changing) is one hold: the new run continues the last when at most one
  // window lies between them, no gap, and they agree on the mean within
  // jump_factor standard errors (of the quieter one's noise): a new hold is
  // a jump in the mean, not a change of noise.
  bool MergeIntoLast(const Candidate& c) {
    Candidate& last = all_.back();
    const long between = c.run.line0 - last.run.line1 - 1;
    if (gap_since_last_ || between > std::max(c.windows.front().n, last.windows.back().n) + 1)
      return false;
    for (int i = 0; i < 3; ++i) {
      const double fl = VarFloor(c.run.mean[i]);
      const double a = std::max(c.noise_var[i], fl), b = std::max(last.noise_var[i], fl);
      const double se = std::sqrt(std::min(a, b) * (1.0 / static_cast<double>(c.run.n) +
                                                    1.0 / static_cast<double>(last.run.n)));
      if (std::abs(c.run.mean[i] - last.run.mean[i]) > o_.jump_factor * se) return false;
    }
    last.run.Merge(c.run);
    last.m2 += c.m2;
    last.dof += c.dof;
    last.noise_var = last.m2 / static_cast<double>(std::max<long>(last.dof, 1));
    last.windows.insert(last.windows.end(), c.windows.begin(), c.windows.end());
    return true;
  }

  // The minimum dwell, the settling cut, the batch means; the windows are
  // then dropped.
  void Finalise(Candidate* c) {
    const double duration = c->run.t1 - c->run.t0;
    if (duration < o_.min_dwell_s) {
      c->rejected = "shorter than static.min_dwell_s (" + Num(duration, 2) + " s < " +
                    Num(o_.min_dwell_s, 2) + " s)";
    } else {
      BatchMeans batches;
      for (const Summary& w : c->windows) {
        if (w.t0 < c->run.t0 + o_.settle_s || w.t1 > c->run.t1 - o_.settle_s) continue;
        c->used.Merge(w);
        batches.AddBlock(w.n, w.mean);
      }
      if (c->used.n == 0) {
        c->rejected = "nothing left after the settling cut (static.settle_s " +
                      Num(o_.settle_s, 2) + " s at each end)";
      } else {
        c->mean_var = batches.MeanVariance();
      }
    }
    c->windows.clear();
    c->windows.shrink_to_fit();
  }

  // Pauses of a moving hand are far shorter than the log's holds: candidates
  // shorter than min_dwell_fraction of the typical hold (the duration-
  // weighted median: half the still time is in runs at least this long).
  void RejectShortAgainstTypical() {
    std::vector<std::pair<double, double>> d;  // duration, weight
    double total = 0.0;
    for (const Candidate& c : all_) {
      if (!c.rejected.empty()) continue;
      d.push_back({c.run.t1 - c.run.t0, c.run.t1 - c.run.t0});
      total += d.back().first;
    }
    if (d.empty() || !(total > 0.0)) return;
    std::sort(d.begin(), d.end());
    double acc = 0.0, typical = d.back().first;
    for (const auto& [dur, w] : d) {
      acc += w;
      if (acc >= 0.5 * total) {
        typical = dur;
        break;
      }
    }
    const double limit = o_.min_dwell_fraction * typical;
    for (Candidate& c : all_) {
      if (c.rejected.empty() && c.run.t1 - c.run.t0 < limit) {
        c.rejected = "shorter than static.min_dwell_fraction of the log's typical hold (" +
                     Num(c.run.t1 - c.run.t0, 2) + " s < " + Num(o_.min_dwell_fraction, 2) + " x " +
                     Num(typical, 2) + " s)";
      }
    }
  }

  // Candidates far noisier than the log's reference still noise are not holds.
  void RejectLoud() {
    const Eigen::Vector3d ref = Reference();
    for (Candidate& c : all_) {
      if (!c.rejected.empty()) continue;
      double worst = 0.0;
      for (int i = 0; i < 3; ++i)
        if (ref[i] > 0.0) worst = std::max(worst, std::sqrt(c.noise_var[i]) / ref[i]);
      if (worst > o_.max_noise_ratio) {
        c.rejected = "noise " + Num(worst, 1) +
                     " times the log's reference still noise "
                     "(limit static.max_noise_ratio " +
                     Num(o_.max_noise_ratio, 1) + ")";
      }
    }
  }

  // A candidate touching a longer one (no sample between) at the same
  // orientation, within kSettlingSigmas of its sample noise, is the longer
  // one's settling or a split of it.
  void RejectSettling() {
    for (size_t k = 0; k + 1 < all_.size(); ++k) {
      Candidate& a = all_[k];
      Candidate& b = all_[k + 1];
      if (!a.rejected.empty() || !b.rejected.empty() || a.run.line1 + 1 != b.run.line0) continue;
      const Eigen::Vector3d sd = a.noise_var.cwiseMax(b.noise_var).cwiseSqrt();
      if (((a.used.mean - b.used.mean).cwiseAbs().array() > kSettlingSigmas * sd.array()).any())
        continue;
      const double da = a.run.t1 - a.run.t0, db = b.run.t1 - b.run.t0;
      if (std::min(da, db) > kSettlingFraction * std::max(da, db)) continue;
      const bool a_shorter = da < db;
      Candidate& shorter = a_shorter ? a : b;
      const Candidate& longer = a_shorter ? b : a;
      shorter.rejected = "settling of the interval at " + Num(longer.run.t0) + "-" +
                         Num(longer.run.t1) + " s (touching it, mean within " +
                         Num(kSettlingSigmas, 0) + " sample sigma)";
    }
  }

  const std::string& source_;
  const StaticDetectOptions o_;
  QuantileHistogram dt_hist_;  // median positive time step
  Summary window_;
  long samples_ = 0, steps_ = 0, gaps_ = 0, repeated_ = 0;
  double first_t_ = 0.0, last_t_ = 0.0;
  long last_line_ = 0;
  bool in_segment_ = false;
  bool has_held_ = false;
  bool open_last_ = false;       // all_.back() may still take the next run
  bool gap_since_last_ = false;  // a time gap since all_.back() ended
  Summary held_;                 // a window that failed inside the open run
  std::vector<Summary> seg_windows_;
  Summary seg_all_;
  Eigen::Vector3d seg_m2_ = Eigen::Vector3d::Zero();
  long seg_dof_ = 0;
  Eigen::Vector3d seg_step_ = Eigen::Vector3d::Zero();   // sum of window-mean steps
  Eigen::Vector3d seg_step2_ = Eigen::Vector3d::Zero();  // sum of their squares
  double seg_steps_ = 0.0;
  std::vector<Candidate> all_;
  std::vector<std::string> notes_;
};

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const double na = a.norm(), nb = b.norm();
  if (na == 0.0 || nb == 0.0) return 180.0;
  return std::acos(std::clamp(a.dot(b) / (na * nb), -1.0, 1.0)) / kDegToRad;
}

std::string PositionName(const Scheme& scheme, int k) {
  const Position& p = scheme.positions[k];
  return std::to_string(k + 1) + " (tilt " + Num(p.tilt_deg) + ", rotary " + Num(p.rotary_deg) +
         ")";
}

std::string ListCandidates(const std::vector<Candidate>& cs) {
  std::string s;
  for (size_t j = 0; j < cs.size() && j < kMaxListed; ++j) {
    s += (j ? ", " : "") + std::string("#") + std::to_string(j + 1) + " " + Num(cs[j].run.t0) +
         "-" + Num(cs[j].run.t1) + " s";
  }
  if (cs.size() > kMaxListed) s += ", ... (" + std::to_string(cs.size() - kMaxListed) + " more)";
  return s.empty() ? "none" : s;
}

// Orientations closer than this are one orientation held twice.
constexpr double kDistinctDeg = 10.0;
// The gravity-norm fit's 9 parameters need as many orientations
// (kGravityMinIntervals in gravity_fit.h).

// Distinct directions among interval means, seen from the centre of their
// bounding box (raw outputs have large offsets): greedy, kDistinctDeg apart.
int CountDistinctOrientations(const std::vector<Eigen::Vector3d>& means) {
  if (means.empty()) return 0;
  Eigen::Vector3d lo = means[0], hi = means[0];
  for (const auto& m : means) {
    lo = lo.cwiseMin(m);
    hi = hi.cwiseMax(m);
  }
  const Eigen::Vector3d centre = 0.5 * (lo + hi);
  std::vector<Eigen::Vector3d> seen;
  for (const auto& m : means) {
    const Eigen::Vector3d d = (m - centre).normalized();
    bool near = false;
    for (const auto& q : seen)
      if (std::acos(std::clamp(d.dot(q), -1.0, 1.0)) < kDistinctDeg * kDegToRad) near = true;
    if (!near) seen.push_back(d);
  }
  return static_cast<int>(seen.size());
}

// "3 candidates rejected" / "no candidate rejected".
std::string RejectedCount(const Detector& det) {
  size_t k = 0;
  for (const Candidate& c : det.all()) k += !c.rejected.empty();
  return k == 0 ? "no candidate rejected"
                : std::to_string(k) + " candidate" + (k == 1 ? "" : "s") + " rejected";
}

// In-order alignment of intervals to positions by output direction (an
// edit distance: a skipped position is missing, a skipped interval extra).
// Returns for each interval its position or -1.
std::vector<int> AlignByDirection(const std::vector<Eigen::Vector3d>& dirs,
                                  const std::vector<Eigen::Vector3d>& ideal, double max_deg) {
  const size_t m = dirs.size(), n = ideal.size();
  const double skip = max_deg;
  std::vector<std::vector<double>> cost(m + 1, std::vector<double>(n + 1, 0.0));
  for (size_t j = 0; j <= m; ++j) cost[j][0] = skip * j;
  for (size_t k = 0; k <= n; ++k) cost[0][k] = skip * k;
  for (size_t j = 1; j <= m; ++j)
    for (size_t k = 1; k <= n; ++k) {
      const double a = AngleDeg(dirs[j - 1], ideal[k - 1]);
      const double match = a <= max_deg ? cost[j - 1][k - 1] + a : kInf;
      cost[j][k] = std::min({match, cost[j - 1][k] + skip, cost[j][k - 1] + skip});
    }
  std::vector<int> assign(m, -1);
  size_t j = m, k = n;
  while (j > 0 && k > 0) {
    const double a = AngleDeg(dirs[j - 1], ideal[k - 1]);
    if (a <= max_deg && cost[j][k] == cost[j - 1][k - 1] + a) {
      assign[--j] = static_cast<int>(--k);
    } else if (cost[j][k] == cost[j - 1][k] + skip) {
      --j;
    } else {
      --k;
    }
  }
  return assign;
}

// More still intervals than positions, and every position found in order
// among them: the others (a rest before the first position, a pause between
// two) match no position and are rejected with that reason, so that a log
// with a pre-roll still calibrates. With a position missing nothing is
// dropped: the caller's message names what is missing. Returns the number
// rejected.
size_t RejectUnmatched(const std::vector<Eigen::Vector3d>& ideal, double max_deg, Detector& det) {
  const std::vector<Candidate> cs = det.candidates();
  if (cs.size() <= ideal.size()) return 0;
  // The alignment is an (m + 1) x (n + 1) table: Match's bound.
  if (static_cast<double>(cs.size() + 1) * static_cast<double>(ideal.size() + 1) > 4e7) return 0;
  std::vector<Eigen::Vector3d> dirs;
  for (const Candidate& c : cs) dirs.push_back(c.used.mean);
  const std::vector<int> assign = AlignByDirection(dirs, ideal, max_deg);
  std::vector<bool> seen(ideal.size(), false);
  for (int a : assign)
    if (a >= 0) seen[a] = true;
  if (std::find(seen.begin(), seen.end(), false) != seen.end()) return 0;
  size_t rejected = 0;
  for (size_t j = cs.size(); j-- > 0;) {
    if (assign[j] >= 0) continue;
    double nearest = kInf;
    for (const Eigen::Vector3d& d : ideal) nearest = std::min(nearest, AngleDeg(dirs[j], d));
    det.RejectCandidate(
        j, "matches no position of the scheme in order (nearest " + Num(nearest, 1) + " deg)");
    ++rejected;
  }
  return rejected;
}

// Why m still intervals cannot be matched to the n positions of `scheme`
// (m != n): the positions missing and the intervals matching none, by the
// alignment of their directions.
std::string CountMismatch(const std::vector<Eigen::Vector3d>& dirs,
                          const std::vector<Eigen::Vector3d>& ideal, const Scheme& scheme,
                          double max_deg) {
  const size_t m = dirs.size(), n = ideal.size();
  const std::vector<int> assign = AlignByDirection(dirs, ideal, max_deg);
  std::vector<bool> seen(n, false);
  std::string extra;
  for (size_t j = 0; j < m; ++j) {
    if (assign[j] >= 0) {
      seen[assign[j]] = true;
    } else {
      extra += (extra.empty() ? "" : ", ") + std::string("#") + std::to_string(j + 1);
    }
  }
  std::string missing;
  for (size_t k = 0; k < n; ++k)
    if (!seen[k]) missing += (missing.empty() ? "" : ", ") + PositionName(scheme, k);
  std::string msg;
  if (!missing.empty()) msg += "missing position" + std::string(m + 1 < n ? "s " : " ") + missing;
  if (!extra.empty())
    msg += (missing.empty() ? "" : "; ") + std::string("intervals ") + extra +
           " match no position in order";
  msg += " (judged by the output directions)";
  return msg;
}

// The intervals that point beyond `max_deg` from their position (m == n),
// each with the position it is nearest to ("" when every one is in order).
std::string OrderProblems(const std::vector<Candidate>& cs,
                          const std::vector<Eigen::Vector3d>& dirs,
                          const std::vector<Eigen::Vector3d>& ideal, const Scheme& scheme,
                          double max_deg) {
  const size_t n = ideal.size();
  std::string wrong;
  size_t num_wrong = 0;
  for (size_t k = 0; k < n; ++k) {
    const double a = AngleDeg(dirs[k], ideal[k]);
    if (a <= max_deg) continue;
    // The nearest position is a scan of all n: named for the first few only.
    if (++num_wrong > kMaxListed) continue;
    size_t best = 0;
    for (size_t q = 1; q < n; ++q)
      if (AngleDeg(dirs[k], ideal[q]) < AngleDeg(dirs[k], ideal[best])) best = q;
    wrong += (wrong.empty() ? "" : "; ") + std::string("interval #") + std::to_string(k + 1) +
             " (" + Num(cs[k].run.t0) + "-" + Num(cs[k].run.t1) + " s) points " + Num(a, 1) +
             " deg from position " + PositionName(scheme, k) + ", nearest is position " +
             PositionName(scheme, static_cast<int>(best)) + " (" +
             Num(AngleDeg(dirs[k], ideal[best]), 1) + " deg)";
  }
  if (num_wrong > kMaxListed) {
    wrong += "; ... (" + std::to_string(num_wrong - kMaxListed) + " more)";
  }
  return wrong;
}

Expected<StaticDetection> Match(const std::string& source, const Scheme& scheme,
                                const StaticDetectOptions& o, Detector& det,
                                std::vector<std::string> notes) {
  std::vector<Eigen::Vector3d> dirs, ideal;
  const Calibration nominal;
  for (const Position& p : scheme.positions)
    ideal.push_back(SpecificForceBody(nominal, p.tilt_deg, p.rotary_deg));
  if (const size_t r = RejectUnmatched(ideal, o.max_direction_error_deg, det); r > 0) {
    notes.push_back(std::to_string(r) + " still interval" + (r == 1 ? "" : "s") +
                    " matching no position of the scheme rejected (listed with the rejected)");
  }
  const std::vector<Candidate> cs = det.candidates();
  const size_t m = cs.size(), n = scheme.positions.size();
  for (const Candidate& c : cs) dirs.push_back(c.used.mean);
  const std::string found = source + ": found " + std::to_string(m) + " static interval" +
                            (m == 1 ? "" : "s") + " (" + ListCandidates(cs) + ") for the " +
                            std::to_string(n) + " positions of scheme '" + scheme.name + "'";
  const std::string hint = " (static: still for at least " + Num(o.min_dwell_s, 2) +
                           " s, static.min_dwell_s; " + RejectedCount(det) + ")";
  // The alignment below is an (m + 1) x (n + 1) table: beyond this many
  // cells (~320 MB) the counts alone are reported.
  constexpr double kMaxAlignCells = 4e7;
  if (m != n && static_cast<double>(m + 1) * static_cast<double>(n + 1) > kMaxAlignCells) {
    return InvalidInput(found + hint +
                        ": the counts differ (too many to align position by "
                        "position: " +
                        std::to_string(m) + " x " + std::to_string(n) + " > " +
                        Num(kMaxAlignCells, 0) + ")");
  }
  if (m != n) {
    return InvalidInput(found + hint + ": " +
                        CountMismatch(dirs, ideal, scheme, o.max_direction_error_deg));
  }
  const std::string wrong = OrderProblems(cs, dirs, ideal, scheme, o.max_direction_error_deg);
  if (!wrong.empty()) {
    return InvalidInput(found + ", but not in the scheme's order: " + wrong + " (limit " +
                        Num(o.max_direction_error_deg, 1) + " deg)");
  }

  StaticDetection out;
  out.data.source = source;
  out.data.notes = std::move(notes);
  out.threshold_var = det.Threshold();
  Eigen::Vector3d m2 = Eigen::Vector3d::Zero();
  long dof = 0;
  for (size_t k = 0; k < n; ++k) {
    const Summary& u = cs[k].used;
    StaticInterval iv;
    iv.position = static_cast<int>(k);
    iv.detected_start_s = cs[k].run.t0;
    iv.detected_end_s = cs[k].run.t1;
    iv.used_start_s = u.t0;
    iv.used_end_s = u.t1;
    iv.first_line = u.line0;
    iv.last_line = u.line1;
    iv.count = u.n;
    iv.mean = u.mean;
    iv.stddev = u.Variance().cwiseSqrt();
    iv.mean_var = cs[k].mean_var;
    iv.direction_error_deg = AngleDeg(dirs[k], ideal[k]);
    out.intervals.push_back(iv);
    PositionData p;
    p.label = std::to_string(k + 1);
    p.tilt_deg = scheme.positions[k].tilt_deg;
    p.rotary_deg = scheme.positions[k].rotary_deg;
    p.count = u.n;
    p.mean = u.mean;
    p.stddev = iv.stddev;
    p.mean_var = iv.mean_var;
    if (u.temp_n > 0) {
      p.temp_mean_c = u.temp_sum / static_cast<double>(u.temp_n);
      p.temp_min_c = u.temp_min;
      p.temp_max_c = u.temp_max;
    } else {
      p.temp_mean_c = p.temp_min_c = p.temp_max_c = NAN;
    }
    p.time_first_s = u.t0;
    p.time_last_s = u.t1;
    p.first_line = u.line0;
    p.last_line = u.line1;
    out.data.positions.push_back(p);
    out.data.total_samples += u.n;
    m2 += u.m2;
    dof += u.n - 1;
  }
  if (dof > 0) out.noise_sigma = (m2 / static_cast<double>(dof)).cwiseSqrt();
  out.gaps = det.gaps();
  out.repeated_stamps = det.repeated();
  for (const Candidate& c : det.all()) {
    if (c.rejected.empty()) continue;
    StaticInterval iv;
    iv.detected_start_s = iv.used_start_s = c.run.t0;
    iv.detected_end_s = iv.used_end_s = c.run.t1;
    iv.first_line = c.run.line0;
    iv.last_line = c.run.line1;
    iv.count = c.run.n;
    iv.mean = c.run.mean;
    iv.stddev = c.run.Variance().cwiseSqrt();
    iv.rejected = c.rejected;
    out.intervals.push_back(iv);
  }
  for (auto& note : det.notes()) out.data.notes.push_back(source + ": " + note);
  out.data.notes.push_back(
      source + ": continuous log: " + std::to_string(n) + " still intervals in " +
      Num(det.duration_s(), 1) + " s (" + std::to_string(det.samples()) + " samples), " +
      std::to_string(out.data.total_samples) + " averaged; " + RejectedCount(det));
  return out;
}

Status ValidateOptions(const StaticDetectOptions& o, const Scheme& scheme) {
  if (Status s = o.Validate(); !s.ok()) return InvalidInput("static detection: " + s.message());
  if (scheme.positions.empty())
    return InvalidInput("static detection: the scheme has no positions");
  return Status::Ok();
}

template <typename ReadFn>
Expected<StaticDetection> Detect(const std::string& source, const Scheme& scheme,
                                 const StaticDetectOptions& o, ReadFn&& read) {
  if (Status s = ValidateOptions(o, scheme); !s.ok()) return s;
  Detector det(source, o);
  CsvHeaderInfo header;
  Status s = read([&](const CsvRow& r) { return det.Sample(r); }, &header);
  if (!s.ok()) return s;
  if (s = det.Finish(); !s.ok()) return s;
  return Match(source, scheme, o, det, header.notes);
}

}  // namespace

Status StaticDetectOptions::Validate() const {
  std::vector<std::string> e;
  auto positive = [&e](const char* key, double v) {
    if (!(v > 0.0)) e.push_back(std::string("static.") + key + " must be > 0, not " + Num(v, 3));
  };
  positive("window_s", window_s);
  positive("threshold_factor", threshold_factor);
  positive("jump_factor", jump_factor);
  positive("min_dwell_s", min_dwell_s);
  if (!(min_dwell_fraction >= 0.0 && min_dwell_fraction < 1.0))
    e.push_back("static.min_dwell_fraction must be in [0, 1), not " + Num(min_dwell_fraction, 3));
  positive("max_direction_error_deg", max_direction_error_deg);
  if (min_window_samples < 2)
    e.push_back("static.min_window_samples must be >= 2, not " +
                std::to_string(min_window_samples));
  if (!(noise_quantile > 0.0 && noise_quantile < 1.0))
    e.push_back("static.noise_quantile must be in (0, 1), not " + Num(noise_quantile, 3));
  if (!(settle_s >= 0.0)) e.push_back("static.settle_s must be >= 0, not " + Num(settle_s, 3));
  if (!(max_noise_ratio > 1.0))
    e.push_back("static.max_noise_ratio must be > 1, not " + Num(max_noise_ratio, 3));
  if (!(max_gap_factor > 1.0))
    e.push_back("static.max_gap_factor must be > 1, not " + Num(max_gap_factor, 3));
  if (!(rate_hz >= 0.0) || !std::isfinite(rate_hz))
    e.push_back("sensor.rate_hz must be a finite rate > 0 in Hz (0: none), not " + Num(rate_hz, 3));
  if (min_dwell_s > 0.0 && settle_s >= 0.0 && !(min_dwell_s > 2 * settle_s))
    e.push_back("static.min_dwell_s (" + Num(min_dwell_s, 2) +
                " s) must exceed twice static.settle_s (" + Num(settle_s, 2) + " s)");
  if (min_orientations < 1)
    e.push_back("min_orientations must be >= 1, not " + std::to_string(min_orientations));
  if (!e.empty()) return InvalidInput(JoinLines(e));
  return Status::Ok();
}

Expected<StaticDetection> DetectStaticCsv(const std::string& path, const Scheme& scheme,
                                          const StaticDetectOptions& options,
                                          const CsvColumns& columns) {
  return Detect(path, scheme, options, ContinuousCsvReader(path, columns));
}

Expected<StaticDetection> DetectStaticText(const std::string& text, const std::string& source,
                                           const Scheme& scheme,
                                           const StaticDetectOptions& options) {
  return Detect(source, scheme, options, [&](const CsvRowFn& fn, CsvHeaderInfo* h) {
    return ParseCsvText(text, source, ContinuousCsvSpec(), InContinuousOrder(fn), h);
  });
}

Expected<StaticDetection> DetectStaticIntervals(const std::string& source,
                                                const StaticDetectOptions& options,
                                                const ContinuousReadFn& read, Scheme* scheme) {
  Scheme one;  // the options' checks need a non-empty scheme; the real one comes from the log
  one.positions.push_back({0.0, 0.0});
  if (Status s = ValidateOptions(options, one); !s.ok()) return s;
  Detector det(source, options);
  CsvHeaderInfo header;
  Status s = read([&](const CsvRow& r) { return det.Sample(r); }, &header);
  if (!s.ok()) return s;
  if (s = det.Finish(); !s.ok()) return s;
  // A tumble has no commanded angles: each interval is the position its
  // output points to, f = Rz(rotary)^T Rx(tilt)^T (0, 1, 0) =
  // (sin r cos t, cos r cos t, -sin t), so Match pairs them one to one.
  Scheme own;
  own.name = "tumble";
  const std::vector<Candidate> cs = det.candidates();
  for (const Candidate& c : cs) {
    const Eigen::Vector3d d = c.used.mean.normalized();
    own.positions.push_back({-std::asin(std::clamp(d.z(), -1.0, 1.0)) / kDegToRad,
                             std::atan2(d.x(), d.y()) / kDegToRad});
  }
  const std::string settings = "static.min_dwell_s " + Num(options.min_dwell_s, 2) +
                               " s (--min-dwell), static.threshold_factor " +
                               Num(options.threshold_factor, 1) + ", static.jump_factor " +
                               Num(options.jump_factor, 1);
  if (own.positions.empty()) {
    return InvalidInput(source + ": no still interval found (" + RejectedCount(det) + "; " +
                        settings + ")");
  }
  std::vector<Eigen::Vector3d> means;
  for (const Candidate& c : cs) means.push_back(c.used.mean);
  const int distinct = CountDistinctOrientations(means);
  if (distinct < options.min_orientations) {
    return InvalidInput(
        source + ": " + std::to_string(cs.size()) + " still interval" +
        (cs.size() == 1 ? "" : "s") + " at " + std::to_string(distinct) + " distinct orientation" +
        (distinct == 1 ? "" : "s") + " (" + Num(kDistinctDeg, 0) +
        " deg apart), but the gravity-norm fit needs at least " +
        std::to_string(options.min_orientations) + " (12 or more, every axis up and down): " +
        "hold the unit still in more orientations; if the log has shorter holds, lower "
        "static.min_dwell_s (--min-dwell); if holds were split or dropped, raise "
        "static.jump_factor or static.threshold_factor (now " +
        settings + "; " + RejectedCount(det) + ")");
  }
  auto out = Match(source, own, options, det, header.notes);
  if (out.ok() && scheme) *scheme = own;
  return out;
}

CsvSpec ContinuousCsvSpec() {
  CsvSpec s;
  s.required = {"vx", "vy", "vz"};
  s.optional = {"time_s", "temp_c"};
  s.aliases = {{"ax", "acc_x"}, {"ay", "acc_y"}, {"az", "acc_z"}};
  return s;
}

ContinuousReadFn ContinuousCsvReader(const std::string& path, const CsvColumns& columns) {
  return [path, columns](const CsvRowFn& fn, CsvHeaderInfo* h) {
    CsvSpec spec = ContinuousCsvSpec();
    spec.columns = columns;
    return ReadCsvFile(path, spec, InContinuousOrder(fn), h);
  };
}

Expected<bool> CsvHasPositionColumn(const std::string& path, const CsvColumns& columns) {
  auto opened = OpenInputFile(path);
  if (!opened.ok()) return opened.status();
  FilePtr f = std::move(*opened);
  std::string line;
  bool first = true;
  for (int c = 0; (c = std::fgetc(f.get())) != EOF;) {
    if (c != '\n') {
      if (line.size() > (1u << 20)) break;
      line += static_cast<char>(c);
      continue;
    }
    if (first && line.compare(0, 3, "\xEF\xBB\xBF") == 0) line.erase(0, 3);
    first = false;
    const size_t b = line.find_first_not_of(" \t\r");
    if (b == std::string::npos || line[b] == '#') {
      line.clear();
      continue;
    }
    break;
  }
  if (!line.empty() && line.back() == '\r') line.pop_back();
  std::string name = "position";
  for (const CsvColumnMap& m : columns.map)
    if (m.target == "position") name = NormalizeCsvHeaderName(m.source);
  for (const std::string& field : CsvHeaderNames(line))
    if (field == name) return true;
  return false;
}

std::string DescribeInterval(const StaticInterval& iv, const Scheme& scheme) {
  const std::string lines =
      "lines " + std::to_string(iv.first_line) + "-" + std::to_string(iv.last_line);
  if (!iv.rejected.empty()) {
    return "rejected " + Num(iv.detected_start_s) + "-" + Num(iv.detected_end_s) + " s (" + lines +
           ", " + std::to_string(iv.count) + " samples): " + iv.rejected;
  }
  return "position " +
         (iv.position >= 0 && iv.position < static_cast<int>(scheme.positions.size())
              ? PositionName(scheme, iv.position)
              : std::string("?")) +
         ": static " + Num(iv.detected_start_s) + "-" + Num(iv.detected_end_s) + " s, used " +
         Num(iv.used_start_s) + "-" + Num(iv.used_end_s) + " s (" + lines + ", " +
         std::to_string(iv.count) + " samples), " + Num(iv.direction_error_deg, 2) +
         " deg from the ideal gravity direction";
}

std::string SummariseRejected(const std::vector<StaticInterval>& intervals) {
  std::vector<std::pair<std::string, int>> reasons;  // reason's first words, count
  std::string listed;
  size_t n = 0;
  for (const StaticInterval& iv : intervals) {
    if (iv.rejected.empty()) continue;
    const size_t cut = std::min(iv.rejected.find(" ("), iv.rejected.find_first_of("0123456789"));
    std::string kind = iv.rejected.substr(0, cut);
    while (!kind.empty() && kind.back() == ' ') kind.pop_back();
    auto it = std::find_if(reasons.begin(), reasons.end(),
                           [&](const auto& r) { return r.first == kind; });
    if (it == reasons.end()) {
      reasons.push_back({kind, 1});
    } else {
      ++it->second;
    }
    if (++n <= kMaxRejectedListed) {
      listed += "\n  lines " + std::to_string(iv.first_line) + "-" + std::to_string(iv.last_line) +
                " (" + Num(iv.detected_start_s) + "-" + Num(iv.detected_end_s) +
                " s): " + iv.rejected;
    }
  }
  if (n == 0) return "";
  std::string s = std::to_string(n) + " still run" + (n == 1 ? "" : "s") + " rejected (";
  for (size_t k = 0; k < reasons.size(); ++k)
    s += (k ? "; " : "") + std::to_string(reasons[k].second) + " " + reasons[k].first;
  s += ")" + listed;
  if (n > kMaxRejectedListed)
    s += "\n  ... " + std::to_string(n - kMaxRejectedListed) + " more in the result file";
  return s;
}

std::string StaticIntervalsToYaml(const std::vector<StaticInterval>& intervals,
                                  const Scheme& scheme) {
  std::string s, r;
  for (const StaticInterval& iv : intervals) {
    if (!iv.rejected.empty()) {
      r += "  - {detected_s: [" + FormatDouble(iv.detected_start_s) + ", " +
           FormatDouble(iv.detected_end_s) + "], lines: [" + std::to_string(iv.first_line) + ", " +
           std::to_string(iv.last_line) + "], samples: " + std::to_string(iv.count) +
           ", reason: \"" + iv.rejected + "\"}\n";
      continue;
    }
    const Position& p = scheme.positions.at(iv.position);
    s += "  - {position: \"" + std::to_string(iv.position + 1) +
         "\", tilt_deg: " + FormatDouble(p.tilt_deg) +
         ", rotary_deg: " + FormatDouble(p.rotary_deg) + ", detected_s: [" +
         FormatDouble(iv.detected_start_s) + ", " + FormatDouble(iv.detected_end_s) +
         "], used_s: [" + FormatDouble(iv.used_start_s) + ", " + FormatDouble(iv.used_end_s) +
         "], lines: [" + std::to_string(iv.first_line) + ", " + std::to_string(iv.last_line) +
         "], samples: " + std::to_string(iv.count) + ", mean_var: [" +
         FormatDouble(iv.mean_var[0]) + ", " + FormatDouble(iv.mean_var[1]) + ", " +
         FormatDouble(iv.mean_var[2]) + "]}\n";
  }
  std::string out;
  if (!s.empty())
    out += "static_intervals:   # continuous log: the interval averaged for each position\n" + s;
  if (!r.empty()) out += "rejected_intervals:   # still runs not used, with the reason\n" + r;
  return out;
}

}  // namespace abical
