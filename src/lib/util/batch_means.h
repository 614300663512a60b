// The variance of a mean of correlated samples, by batch means, streaming
// in constant memory. The one estimator of every reader: the positions CSV
// (sample by sample), the pre-segmented log (likewise) and the still
// detector (window by window).
#ifndef ABICAL_UTIL_BATCH_MEANS_H_
#define ABICAL_UTIL_BATCH_MEANS_H_

#include <algorithm>
#include <vector>

#include <Eigen/Core>

namespace abical {

// Consecutive samples (or blocks of them: n samples with mean m) are grouped,
// in order, into batches. A batch closes when it holds `length` samples;
// `length` starts at one and at least doubles whenever kMaxBatches batches
// are closed (neighbours are merged, and `length` becomes the shortest merged
// batch when that is longer), so a run of n samples ends with kMaxBatches / 2 ..
// kMaxBatches batches of about n / kMaxBatches .. 2n / kMaxBatches samples.
// Blocks are never split: a batch is at least one block. The variance of the
// mean of all samples is then
//   sum_b n_b (mean_b - mean)^2 / ((B - 1) N),
// with B batches of n_b samples (N in all; the last, open batch counts, with
// its weight, when it is at least half as long as the others). It holds for correlated
// samples as long as a batch is much longer than their correlation time.
//
// Few long batches rather than many short ones: batch means underestimate by
// ~2 tau / b (tau the correlation time, b the batch length), and the fits
// pool the ratio over positions (noise.cc), which averages the noise of
// 16..32 batches away but not their bias.
class BatchMeans {
 public:
  static constexpr int kMaxBatches = 32;
  static constexpr int kMinBatches = 8;  // fewer: unknown
  static constexpr long kMinLength = 4;  // samples per batch; shorter: unknown

  void Add(const Eigen::Vector3d& v) { AddBlock(1, v); }

  void AddBlock(long n, const Eigen::Vector3d& mean) {
    if (n <= 0) return;
    if (total_ == 0) offset_ = mean;  // sums of v - v0: no cancellation at 1e6 counts
    total_ += n;
    open_.n += n;
    open_.sum += static_cast<double>(n) * (mean - offset_);
    if (open_.n < length_) return;
    closed_.push_back(open_);
    open_ = Batch();
    if (static_cast<int>(closed_.size()) < kMaxBatches) return;
    for (int j = 0; j < kMaxBatches / 2; ++j) {
      closed_[j].n = closed_[2 * j].n + closed_[2 * j + 1].n;
      closed_[j].sum = closed_[2 * j].sum + closed_[2 * j + 1].sum;
    }
    closed_.resize(kMaxBatches / 2);
    // Blocks of many samples: the merged batches may be longer than twice
    // the old length; new batches are made as long as the shortest of them.
    long shortest = closed_[0].n;
    for (const Batch& b : closed_) shortest = std::min(shortest, b.n);
    length_ = std::max(2 * length_, shortest);
  }

  long samples() const { return total_; }
  // Batches that enter the estimate (the open one with its weight).
  int batches() const { return static_cast<int>(closed_.size()) + (OpenCounts() ? 1 : 0); }

  // Per axis; 0 (unknown) with fewer than kMinBatches batches or a typical
  // batch shorter than kMinLength samples: too few to say anything beyond
  // s^2 / n.
  Eigen::Vector3d MeanVariance() const {
    const int m = batches();
    if (m < kMinBatches || Used() < kMinLength * m) return Eigen::Vector3d::Zero();
    const long used = Used();
    const Eigen::Vector3d grand = Sum() / static_cast<double>(used);
    Eigen::Vector3d ss = Eigen::Vector3d::Zero();
    auto add = [&](const Batch& b) {
      if (b.n == 0) return;
      const Eigen::Vector3d d = b.sum / static_cast<double>(b.n) - grand;
      ss += static_cast<double>(b.n) * d.cwiseAbs2();
    };
    for (const Batch& b : closed_) add(b);
    if (OpenCounts()) add(open_);
    // The variance of the mean of the `used` samples (that of all total_ is
    // at most 1 / kMaxBatches smaller; batch means are biased low already).
    return ss / (static_cast<double>(m - 1) * static_cast<double>(used));
  }

 private:
  struct Batch {
    long n = 0;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();  // of v - offset_
  };
  // The open batch enters when it holds half a batch or more: a short one
  // would see less of the correlation than the others (batch means of b
  // samples underestimate by ~2 tau / b).
  bool OpenCounts() const { return open_.n > 0 && 2 * open_.n >= length_; }
  long Used() const {
    long n = OpenCounts() ? open_.n : 0;
    for (const Batch& b : closed_) n += b.n;
    return n;
  }
  Eigen::Vector3d Sum() const {
    Eigen::Vector3d s = OpenCounts() ? open_.sum : Eigen::Vector3d::Zero();
    for (const Batch& b : closed_) s += b.sum;
    return s;
  }
  long total_ = 0, length_ = 1;
  Eigen::Vector3d offset_ = Eigen::Vector3d::Zero();
  Batch open_;
  std::vector<Batch> closed_;
};

}  // namespace abical

#endif  // ABICAL_UTIL_BATCH_MEANS_H_
