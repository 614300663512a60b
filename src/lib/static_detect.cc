#include "abical/static_detect.h"

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <limits>
#include <memory>

#include "abical/csv.h"
#include "abical/io_util.h"
#include "abical/model.h"

namespace abical {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Intervals listed in full in a refusal; more are summarised by count.
constexpr size_t kMaxListed = 40;

enum Col { kTime = 0, kVx, kVy, kVz, kTemp };

CsvSpec ContinuousSpec() {
  CsvSpec s;
  s.required = {"time_s", "vx", "vy", "vz"};
  s.optional = {"temp_c"};
  return s;
}

std::string Num(double v, int decimals = 2) {
  char b[32];
  std::snprintf(b, sizeof(b), "%.*f", decimals, v);
  return b;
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

  void Add(long line, double t, const Eigen::Vector3d& v, double temp) {
    if (n == 0) {
      t0 = t;
      line0 = line;
    }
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
};

// A running quantile over log-spaced bins (16 per decade, 1e-30 to 1e30;
// bin 0 holds exact zeros and anything smaller): fixed memory, O(1) amortised
// per value, 15% resolution, which is plenty against a threshold factor of 10.
class QuantileHistogram {
 public:
  explicit QuantileHistogram(double p) : p_(p) {}

  void Add(double v) {
    const int j = Bin(v);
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
    return std::pow(10.0, kMinExp + (b_ - 0.5) / kPerDecade);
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
};

struct Candidate {
  double detected_start_s = 0.0, detected_end_s = 0.0;
  Summary used;
  Eigen::Vector3d max_var = Eigen::Vector3d::Zero();  // largest window variance inside
};

// The streaming detector: fed one sample at a time.
class Detector {
 public:
  Detector(const std::string& source, const StaticDetectOptions& o)
      : source_(source), o_(o), hist_{QuantileHistogram(o.noise_quantile),
                                      QuantileHistogram(o.noise_quantile),
                                      QuantileHistogram(o.noise_quantile)} {}

  Status Sample(const CsvRow& r) {
    const double t = r.values[kTime];
    if (samples_ > 0 && !(t > last_t_)) {
      return InvalidInput(source_ + ":" + std::to_string(r.line) + ": time_s " + Num(t, 6) +
                          " does not increase (previous row: " + Num(last_t_, 6) +
                          "): a continuous log must be in time order");
    }
    if (window_.n >= o_.min_window_samples && t - window_.t0 >= o_.window_s) {
      Status s = EndWindow();
      if (!s.ok()) return s;
      window_ = Summary();
    }
    window_.Add(r.line, t, Eigen::Vector3d(r.values[kVx], r.values[kVy], r.values[kVz]),
                r.values[kTemp]);
    last_t_ = t;
    if (samples_ == 0) first_t_ = t;
    ++samples_;
    return Status::Ok();
  }

  Status Finish() {
    if (window_.n > 0) {
      Status s = EndWindow();
      if (!s.ok()) return s;
    }
    if (in_segment_) {
      Status s = CloseSegment();
      if (!s.ok()) return s;
    }
    // Early decisions used the noise level known then; keep only the
    // intervals that are quiet against the final one (a log that starts in
    // motion must not yield its first move as an interval).
    std::vector<Candidate> kept;
    for (const Candidate& c : candidates_) {
      if ((c.max_var.array() <= Threshold().array()).all()) {
        kept.push_back(c);
      } else {
        notes_.push_back("a quiet run at " + Num(c.detected_start_s) + "-" +
                         Num(c.detected_end_s) +
                         " s was dropped: it is not quiet against the final noise level");
      }
    }
    candidates_ = std::move(kept);
    return Status::Ok();
  }

  Eigen::Vector3d Threshold() const {
    Eigen::Vector3d thr;
    for (int i = 0; i < 3; ++i) thr[i] = o_.threshold_factor * hist_[i].Value();
    return thr;
  }
  const std::vector<Candidate>& candidates() const { return candidates_; }
  std::vector<std::string>& notes() { return notes_; }
  long samples() const { return samples_; }
  double duration_s() const { return last_t_ - first_t_; }

 private:
  Status EndWindow() {
    const Eigen::Vector3d var = window_.Variance();
    if (window_.n >= o_.min_window_samples)
      for (int i = 0; i < 3; ++i) hist_[i].Add(var[i]);
    const Eigen::Vector3d thr = Threshold();
    bool quiet = (var.array() <= thr.array()).all();
    if (in_segment_) {
      // A run judged quiet while the noise level was still unknown (a log
      // that starts in motion) is dropped once the level shows it loud.
      const bool stale = !(seg_max_var_.array() <= thr.array()).all();
      bool jump = false;
      for (int i = 0; i < 3 && quiet; ++i) {
        const double se = std::sqrt(hist_[i].Value() * (1.0 / static_cast<double>(window_.n) +
                                                        1.0 / static_cast<double>(prev_n_)));
        if (std::abs(window_.mean[i] - prev_mean_[i]) > o_.jump_factor * se) jump = true;
      }
      if (stale) {
        in_segment_ = false;
        pending_.clear();
      } else if (!quiet || jump) {
        Status s = CloseSegment();
        if (!s.ok()) return s;
      }
    }
    if (!quiet) return Status::Ok();
    if (!in_segment_) {
      in_segment_ = true;
      seg_start_ = window_.t0;
      seg_max_var_ = var;
      used_ = Summary();
      pending_.clear();
    }
    seg_max_var_ = seg_max_var_.cwiseMax(var);
    seg_end_ = window_.t1;
    pending_.push_back(window_);
    // A window is averaged once it lies `settle_s` before the run's current
    // end (so before any end the run can still have) and after its start.
    while (!pending_.empty() && seg_end_ - pending_.front().t1 >= o_.settle_s) {
      if (pending_.front().t0 >= seg_start_ + o_.settle_s) used_.Merge(pending_.front());
      pending_.pop_front();
    }
    prev_mean_ = window_.mean;
    prev_n_ = window_.n;
    return Status::Ok();
  }

  Status CloseSegment() {
    in_segment_ = false;
    pending_.clear();
    if (seg_end_ - seg_start_ < o_.min_dwell_s || used_.n == 0) return Status::Ok();
    if (static_cast<int>(candidates_.size()) >= o_.max_intervals) {
      return InvalidInput(source_ + ": more than " + std::to_string(o_.max_intervals) +
                          " static intervals: not a calibration log (or raise the minimum "
                          "dwell time)");
    }
    Candidate c;
    c.detected_start_s = seg_start_;
    c.detected_end_s = seg_end_;
    c.used = used_;
    c.max_var = seg_max_var_;
    candidates_.push_back(c);
    return Status::Ok();
  }

  const std::string& source_;
  const StaticDetectOptions o_;
  std::array<QuantileHistogram, 3> hist_;
  Summary window_;
  long samples_ = 0;
  double first_t_ = 0.0, last_t_ = 0.0;
  bool in_segment_ = false;
  double seg_start_ = 0.0, seg_end_ = 0.0;
  Eigen::Vector3d seg_max_var_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d prev_mean_ = Eigen::Vector3d::Zero();
  long prev_n_ = 1;
  std::deque<Summary> pending_;  // quiet windows within settle_s of the run's end
  Summary used_;
  std::vector<Candidate> candidates_;
  std::vector<std::string> notes_;
};

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const double na = a.norm(), nb = b.norm();
  if (na == 0.0 || nb == 0.0) return 180.0;
  return std::acos(std::clamp(a.dot(b) / (na * nb), -1.0, 1.0)) / kDegToRad;
}

std::string PositionName(const Scheme& scheme, int k) {
  const Position& p = scheme.positions[k];
  return std::to_string(k + 1) + " (tilt " + Num(p.tilt_deg) + ", rotary " +
         Num(p.rotary_deg) + ")";
}

std::string ListCandidates(const std::vector<Candidate>& cs) {
  std::string s;
  for (size_t j = 0; j < cs.size() && j < kMaxListed; ++j) {
    s += (j ? ", " : "") + std::string("#") + std::to_string(j + 1) + " " +
         Num(cs[j].detected_start_s) + "-" + Num(cs[j].detected_end_s) + " s";
  }
  if (cs.size() > kMaxListed) s += ", ... (" + std::to_string(cs.size() - kMaxListed) + " more)";
  return s.empty() ? "none" : s;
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

Expected<StaticDetection> Match(const std::string& source, const Scheme& scheme,
                                const StaticDetectOptions& o, Detector& det,
                                std::vector<std::string> notes) {
  const std::vector<Candidate>& cs = det.candidates();
  const size_t m = cs.size(), n = scheme.positions.size();
  std::vector<Eigen::Vector3d> dirs, ideal;
  for (const Candidate& c : cs) dirs.push_back(c.used.mean);
  const Calibration nominal;
  for (const Position& p : scheme.positions)
    ideal.push_back(SpecificForceBody(nominal, p.tilt_deg, p.rotary_deg));
  const std::string found = source + ": found " + std::to_string(m) + " static interval" +
                            (m == 1 ? "" : "s") + " (" + ListCandidates(cs) + ") for the " +
                            std::to_string(n) + " positions of scheme '" + scheme.name + "'";
  const std::string hint = " (static: quiet for at least " + Num(o.min_dwell_s, 1) +
                           " s, window variance <= " + Num(o.threshold_factor, 0) +
                           " x the noise level)";
  // The alignment below is an (m + 1) x (n + 1) table: beyond this many
  // cells (~320 MB) the counts alone are reported.
  constexpr double kMaxAlignCells = 4e7;
  if (m != n && static_cast<double>(m + 1) * static_cast<double>(n + 1) > kMaxAlignCells) {
    return InvalidInput(found + hint + ": the counts differ (too many to align position by "
                                       "position: " + std::to_string(m) + " x " +
                        std::to_string(n) + " > " + Num(kMaxAlignCells, 0) + ")");
  }
  if (m != n) {
    const std::vector<int> assign = AlignByDirection(dirs, ideal, o.max_direction_error_deg);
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
    std::string msg = found + hint + ": ";
    if (!missing.empty()) msg += "missing position" + std::string(m + 1 < n ? "s " : " ") + missing;
    if (!extra.empty()) msg += (missing.empty() ? "" : "; ") + std::string("intervals ") + extra +
                               " match no position in order";
    msg += " (judged by the output directions)";
    return InvalidInput(msg);
  }
  std::string wrong;
  size_t num_wrong = 0;
  for (size_t k = 0; k < n; ++k) {
    const double a = AngleDeg(dirs[k], ideal[k]);
    if (a <= o.max_direction_error_deg) continue;
    // The nearest position is a scan of all n: named for the first few only.
    if (++num_wrong > kMaxListed) continue;
    size_t best = 0;
    for (size_t q = 1; q < n; ++q)
      if (AngleDeg(dirs[k], ideal[q]) < AngleDeg(dirs[k], ideal[best])) best = q;
    wrong += (wrong.empty() ? "" : "; ") + std::string("interval #") + std::to_string(k + 1) +
             " (" + Num(cs[k].detected_start_s) + "-" + Num(cs[k].detected_end_s) +
             " s) points " + Num(a, 1) + " deg from position " + PositionName(scheme, k) +
             ", nearest is position " + PositionName(scheme, static_cast<int>(best)) + " (" +
             Num(AngleDeg(dirs[k], ideal[best]), 1) + " deg)";
  }
  if (num_wrong > kMaxListed) {
    wrong += "; ... (" + std::to_string(num_wrong - kMaxListed) + " more)";
  }
  if (!wrong.empty()) {
    return InvalidInput(found + ", but not in the scheme's order: " + wrong +
                        " (limit " + Num(o.max_direction_error_deg, 1) + " deg)");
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
    iv.detected_start_s = cs[k].detected_start_s;
    iv.detected_end_s = cs[k].detected_end_s;
    iv.used_start_s = u.t0;
    iv.used_end_s = u.t1;
    iv.first_line = u.line0;
    iv.last_line = u.line1;
    iv.count = u.n;
    iv.mean = u.mean;
    iv.stddev = u.Variance().cwiseSqrt();
    iv.direction_error_deg = AngleDeg(dirs[k], ideal[k]);
    out.intervals.push_back(iv);
    PositionData p;
    p.label = std::to_string(k + 1);
    p.tilt_deg = scheme.positions[k].tilt_deg;
    p.rotary_deg = scheme.positions[k].rotary_deg;
    p.count = u.n;
    p.mean = u.mean;
    p.stddev = iv.stddev;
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
  for (auto& note : det.notes()) out.data.notes.push_back(source + ": " + note);
  out.data.notes.push_back(source + ": continuous log: " + std::to_string(n) +
                           " static intervals in " + Num(det.duration_s(), 1) + " s (" +
                           std::to_string(det.samples()) + " samples), " +
                           std::to_string(out.data.total_samples) + " averaged");
  return out;
}

Status ValidateOptions(const StaticDetectOptions& o, const Scheme& scheme) {
  if (Status s = o.Validate(); !s.ok()) return InvalidInput("static detection: " + s.message());
  if (scheme.positions.empty()) return InvalidInput("static detection: the scheme has no positions");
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
  positive("max_direction_error_deg", max_direction_error_deg);
  if (min_window_samples < 2)
    e.push_back("static.min_window_samples must be >= 2, not " + std::to_string(min_window_samples));
  if (!(noise_quantile > 0.0 && noise_quantile < 1.0))
    e.push_back("static.noise_quantile must be in (0, 1), not " + Num(noise_quantile, 3));
  if (!(settle_s >= 0.0)) e.push_back("static.settle_s must be >= 0, not " + Num(settle_s, 3));
  if (min_dwell_s > 0.0 && settle_s >= 0.0 && !(min_dwell_s > 2 * settle_s))
    e.push_back("static.min_dwell_s (" + Num(min_dwell_s, 2) +
                " s) must exceed twice static.settle_s (" + Num(settle_s, 2) + " s)");
  if (!e.empty()) return InvalidInput(JoinLines(e));
  return Status::Ok();
}

Expected<StaticDetection> DetectStaticCsv(const std::string& path, const Scheme& scheme,
                                          const StaticDetectOptions& options) {
  const CsvSpec spec = ContinuousSpec();
  return Detect(path, scheme, options, [&](const CsvRowFn& fn, CsvHeaderInfo* h) {
    return ReadCsvFile(path, spec, fn, h);
  });
}

Expected<StaticDetection> DetectStaticText(const std::string& text, const std::string& source,
                                           const Scheme& scheme,
                                           const StaticDetectOptions& options) {
  const CsvSpec spec = ContinuousSpec();
  return Detect(source, scheme, options, [&](const CsvRowFn& fn, CsvHeaderInfo* h) {
    return ParseCsvText(text, source, spec, fn, h);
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
  for (const Candidate& c : det.candidates()) {
    const Eigen::Vector3d d = c.used.mean.normalized();
    own.positions.push_back({-std::asin(std::clamp(d.z(), -1.0, 1.0)) / kDegToRad,
                             std::atan2(d.x(), d.y()) / kDegToRad});
  }
  if (own.positions.empty()) {
    return InvalidInput(source + ": no static interval found (static: quiet for at least " +
                        Num(options.min_dwell_s, 1) + " s)");
  }
  auto out = Match(source, own, options, det, header.notes);
  if (out.ok() && scheme) *scheme = own;
  return out;
}

ContinuousReadFn ContinuousCsvReader(const std::string& path) {
  return [path](const CsvRowFn& fn, CsvHeaderInfo* h) {
    return ReadCsvFile(path, ContinuousSpec(), fn, h);
  };
}

Expected<bool> CsvHasPositionColumn(const std::string& path) {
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
  size_t start = 0;
  while (start <= line.size()) {
    size_t comma = line.find(',', start);
    if (comma == std::string::npos) comma = line.size();
    std::string field = line.substr(start, comma - start);
    const size_t b = field.find_first_not_of(" \t\r\"");
    const size_t e = field.find_last_not_of(" \t\r\"");
    if (b != std::string::npos && field.substr(b, e - b + 1) == "position") return true;
    start = comma + 1;
  }
  return false;
}

std::string DescribeInterval(const StaticInterval& iv, const Scheme& scheme) {
  return "position " +
         (iv.position >= 0 && iv.position < static_cast<int>(scheme.positions.size())
              ? PositionName(scheme, iv.position)
              : std::string("?")) +
         ": static " + Num(iv.detected_start_s) + "-" + Num(iv.detected_end_s) + " s, used " +
         Num(iv.used_start_s) + "-" + Num(iv.used_end_s) + " s (lines " +
         std::to_string(iv.first_line) + "-" + std::to_string(iv.last_line) + ", " +
         std::to_string(iv.count) + " samples), " + Num(iv.direction_error_deg, 2) +
         " deg from the ideal gravity direction";
}

std::string StaticIntervalsToYaml(const std::vector<StaticInterval>& intervals,
                                  const Scheme& scheme) {
  if (intervals.empty()) return "";
  std::string s = "static_intervals:   # continuous log: the interval averaged for each position\n";
  for (const StaticInterval& iv : intervals) {
    const Position& p = scheme.positions.at(iv.position);
    s += "  - {position: \"" + std::to_string(iv.position + 1) +
         "\", tilt_deg: " + FormatDouble(p.tilt_deg) + ", rotary_deg: " +
         FormatDouble(p.rotary_deg) + ", detected_s: [" + FormatDouble(iv.detected_start_s) +
         ", " + FormatDouble(iv.detected_end_s) + "], used_s: [" +
         FormatDouble(iv.used_start_s) + ", " + FormatDouble(iv.used_end_s) + "], lines: [" +
         std::to_string(iv.first_line) + ", " + std::to_string(iv.last_line) +
         "], samples: " + std::to_string(iv.count) + "}\n";
  }
  return s;
}

}  // namespace abical
