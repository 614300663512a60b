#include "abical/dataset.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <unordered_map>

#include "abical/csv.h"
#include "abical/limits.h"

namespace abical {
namespace {

// Rows of one position must agree on the commanded angles to this (deg);
// commanded angles are exact, so this only forgives text rounding.
constexpr double kAngleAgreementDeg = 1e-6;

enum Col { kTilt = 0, kRotary, kVx, kVy, kVz, kTime, kTemp };

// Largest |output| accepted, in any unit: far beyond any sensor (32-bit
// counts are 4e9), and small enough that sums of squares over billions of
// samples cannot overflow. 1e308 is finite, but its square is not.
constexpr double kMaxAbsOutput = 1e15;
// Largest |commanded angle| accepted, deg (~280 turns): beyond it the angle's
// text has lost the resolution a calibration needs.
constexpr double kMaxAbsAngleDeg = 1e5;

const char* const kColName[] = {"tilt_deg", "rotary_deg", "vx", "vy", "vz"};

// Refuses values that are finite but cannot be a reading or a table angle.
Status CheckRange(const std::string& source, const CsvRow& r) {
  for (int c = kTilt; c <= kVz; ++c) {
    const double limit = c <= kRotary ? kMaxAbsAngleDeg : kMaxAbsOutput;
    if (std::abs(r.values[c]) > limit) {
      char b[160];
      std::snprintf(b, sizeof(b), ": column '%s': %.17g is out of range (|value| <= %g)",
                    kColName[c], r.values[c], limit);
      return InvalidInput(source + ":" + std::to_string(r.line) + b);
    }
  }
  return Status::Ok();
}

CsvSpec DatasetSpec() {
  CsvSpec s;
  s.required = {"tilt_deg", "rotary_deg", "vx", "vy", "vz"};
  s.optional = {"time_s", "temp_c"};
  s.text_column = "position";
  s.text_required = true;
  return s;
}

// Batch means over the consecutive rows of one position, streaming in
// constant memory: batches start one row long; when kMaxBatches are full,
// neighbours are merged (the batch length doubles), so that a position of n
// rows ends with kMaxBatches / 2 .. kMaxBatches - 1 full batches of length
// ~n / kMaxBatches .. 2n / kMaxBatches (the partial last batch is left out). The variance of the
// position mean is then var(batch means) / batches: it holds for correlated
// samples as long as a batch is much longer than their correlation time.
class BatchMeans {
 public:
  void Add(const Eigen::Vector3d& v) {
    if (count_ == 0) offset_ = v;  // sums of v - v0: no cancellation at 1e6 counts
    ++count_;
    current_ += v - offset_;
    if (++in_current_ < length_) return;
    sums_.push_back(current_);
    current_.setZero();
    in_current_ = 0;
    if (static_cast<int>(sums_.size()) < kMaxBatches) return;
    for (int j = 0; j < kMaxBatches / 2; ++j) sums_[j] = sums_[2 * j] + sums_[2 * j + 1];
    sums_.resize(kMaxBatches / 2);
    length_ *= 2;
  }
  // 0 (unknown) with fewer than kMinBatches batches or batches shorter than
  // kMinLength rows: too few to say anything beyond s^2 / n.
  Eigen::Vector3d MeanVariance() const {
    const int m = static_cast<int>(sums_.size());
    if (m < kMinBatches || length_ < kMinLength) return Eigen::Vector3d::Zero();
    RunningStats s;
    for (const Eigen::Vector3d& b : sums_) s.Add(b / static_cast<double>(length_));
    const Eigen::Vector3d var_batch = s.m2 / static_cast<double>(m - 1);
    return var_batch / static_cast<double>(m);
  }

 private:
  // Few long batches rather than many short ones: batch means underestimate
  // by ~2 tau / b (tau the correlation time, b the batch length), and the
  // fit pools the ratio over positions (noise.cc), which averages the noise
  // of 16..31 batches away.
  static constexpr int kMaxBatches = 32;
  static constexpr int kMinBatches = 8;
  static constexpr long kMinLength = 4;
  long count_ = 0, length_ = 1, in_current_ = 0;
  Eigen::Vector3d offset_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d current_ = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> sums_;
};

class Accumulator {
 public:
  explicit Accumulator(const std::string& source) : source_(source) {}

  Status Row(const CsvRow& r) {
    if (Status s = CheckRange(source_, r); !s.ok()) return s;
    // Raw logs hold long runs of one label: compare with the last label
    // before the map lookup, which would build a std::string per row.
    size_t k;
    if (last_ < pos_.size() && r.text == pos_[last_].data.label) {
      k = last_;
    } else if (auto it = index_.find(std::string(r.text)); it != index_.end()) {
      k = it->second;
    } else {
      k = pos_.size();
      if (k >= static_cast<size_t>(limits::kMaxDatasetPositions)) {
        return InvalidInput(source_ + ":" + std::to_string(r.line) + ": position '" +
                            std::string(r.text) + "' is position " + std::to_string(k + 1) +
                            "; the limit is " + std::to_string(limits::kMaxDatasetPositions) +
                            " positions (a fit holds about 3.5 KB a position)");
      }
      index_.emplace(std::string(r.text), k);
      pos_.emplace_back();
      PositionData& p = pos_.back().data;
      p.label = std::string(r.text);
      p.tilt_deg = r.values[kTilt];
      p.rotary_deg = r.values[kRotary];
      p.first_line = r.line;
      p.time_first_s = r.values[kTime];
      p.temp_min_c = std::numeric_limits<double>::infinity();
      p.temp_max_c = -std::numeric_limits<double>::infinity();
    }
    last_ = k;
    Slot& s = pos_[k];
    PositionData& p = s.data;
    if (std::abs(p.tilt_deg - r.values[kTilt]) > kAngleAgreementDeg ||
        std::abs(p.rotary_deg - r.values[kRotary]) > kAngleAgreementDeg) {
      return InvalidInput(
          source_ + ":" + std::to_string(r.line) + ": position '" + p.label + "' has tilt_deg " +
          FormatNum(r.values[kTilt]) + ", rotary_deg " + FormatNum(r.values[kRotary]) +
          " but line " + std::to_string(p.first_line) + " gave it " + FormatNum(p.tilt_deg) + ", " +
          FormatNum(p.rotary_deg) + ": the rows of one position must agree on its angles");
    }
    const Eigen::Vector3d v(r.values[kVx], r.values[kVy], r.values[kVz]);
    s.stats.Add(v);
    s.batches.Add(v);
    const double temp = r.values[kTemp];
    if (!std::isnan(temp)) {
      s.temp_sum += temp;
      ++s.temp_n;
      p.temp_min_c = std::min(p.temp_min_c, temp);
      p.temp_max_c = std::max(p.temp_max_c, temp);
    }
    p.last_line = r.line;
    p.time_last_s = r.values[kTime];
    ++total_;
    return Status::Ok();
  }

  Dataset Finish(std::vector<std::string> notes) {
    Dataset d;
    d.source = source_;
    d.total_samples = total_;
    d.notes = std::move(notes);
    for (Slot& s : pos_) {
      PositionData p = s.data;
      p.count = s.stats.count;
      p.mean = s.stats.mean;
      p.stddev = s.stats.Stddev();
      p.mean_var = s.batches.MeanVariance();
      if (s.temp_n > 0) {
        p.temp_mean_c = s.temp_sum / static_cast<double>(s.temp_n);
      } else {
        p.temp_mean_c = p.temp_min_c = p.temp_max_c = NAN;
      }
      d.positions.push_back(std::move(p));
    }
    return d;
  }

 private:
  static std::string FormatNum(double v) {
    char b[32];
    std::snprintf(b, sizeof(b), "%.10g", v);
    return b;
  }
  struct Slot {
    PositionData data;
    RunningStats stats;
    BatchMeans batches;
    double temp_sum = 0.0;
    long temp_n = 0;
  };
  const std::string& source_;
  std::unordered_map<std::string, size_t> index_;
  std::vector<Slot> pos_;
  size_t last_ = static_cast<size_t>(-1);  // slot of the previous row
  long total_ = 0;
};

}  // namespace

bool Dataset::SingleSamplePositions() const {
  for (const auto& p : positions)
    if (p.count > 1) return false;
  return true;
}

Expected<Dataset> ReadDatasetCsv(const std::string& path) {
  Accumulator acc(path);
  CsvHeaderInfo header;
  Status s = ReadCsvFile(
      path, DatasetSpec(), [&](const CsvRow& r) { return acc.Row(r); }, &header);
  if (!s.ok()) return s;
  return acc.Finish(header.notes);
}

Expected<Dataset> ParseDatasetCsv(const std::string& text, const std::string& source) {
  Accumulator acc(source);
  CsvHeaderInfo header;
  Status s = ParseCsvText(
      text, source, DatasetSpec(), [&](const CsvRow& r) { return acc.Row(r); }, &header);
  if (!s.ok()) return s;
  return acc.Finish(header.notes);
}

}  // namespace abical
