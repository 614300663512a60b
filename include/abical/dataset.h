// Calibration data: per-position statistics of a CSV, computed in one pass.
//
// CSV columns (any order, header row first): position, tilt_deg, rotary_deg,
// vx, vy, vz (or ax, ay, az); optional time_s, temp_c; other columns are
// ignored with a note. Many rows per position (a raw log) or one row per
// position (averaged). Averaged rows may carry their own sigma per axis in
// columns sx, sy, sz, and the samples each row averages in a column n; what
// the sigma is (of the row's mean, or of one sample) is declared, never
// guessed: ApplyRowSigma.
#ifndef ABICAL_DATASET_H_
#define ABICAL_DATASET_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "abical/csv.h"
#include "abical/status.h"

namespace abical {

// Numerically stable running mean and scatter (Welford), per axis.
struct RunningStats {
  long count = 0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Vector3d m2 = Eigen::Vector3d::Zero();  // sum of squared deviations

  void Add(const Eigen::Vector3d& v) {
    ++count;
    const Eigen::Vector3d d = v - mean;
    mean += d / static_cast<double>(count);
    m2 += d.cwiseProduct(v - mean);
  }
  // Sample standard deviation (n - 1); zero for a single sample.
  Eigen::Vector3d Stddev() const {
    if (count < 2) return Eigen::Vector3d::Zero();
    return (m2 / static_cast<double>(count - 1)).cwiseSqrt();
  }
};

struct PositionData {
  std::string label;                                 // the CSV's position field
  double tilt_deg = 0.0;                             // commanded
  double rotary_deg = 0.0;                           // commanded
  long count = 0;                                    // samples
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();    // output units
  Eigen::Vector3d stddev = Eigen::Vector3d::Zero();  // per-sample scatter
  Eigen::Vector3d mean_var =
      Eigen::Vector3d::Zero();  // variance of `mean` from the samples' correlation (0: unknown)
  double temp_mean_c = 0.0;     // NaN when the CSV has no temp_c
  double temp_min_c = 0.0, temp_max_c = 0.0;
  double time_first_s = 0.0, time_last_s = 0.0;  // NaN without time_s
  long first_line = 0, last_line = 0;
  // An averaged row's sigma per axis and sample count as the file gives them
  // (columns sx, sy, sz and n); 0 when absent.
  Eigen::Vector3d row_sigma = Eigen::Vector3d::Zero();
  long row_samples = 0;
  // The variance of `mean` per axis as given (row sigma declared of the
  // mean); 0: not given, the noise model comes from the samples.
  Eigen::Vector3d given_mean_var = Eigen::Vector3d::Zero();
};

struct Dataset {
  std::string source;
  std::vector<PositionData> positions;  // in order of first appearance
  long total_samples = 0;
  std::vector<std::string> notes;  // things the user should know (ignored columns...)
  // The header named sx, sy, sz (all three) and n; how ApplyRowSigma read
  // them: "" (not yet), "mean" or "sample".
  bool row_sigma_columns = false, row_sigma_columns_complete = false;
  bool row_samples_column = false;
  std::string row_sigma;
  // One row per position everywhere and no sigma given: uncertainty must
  // come from residuals.
  bool SingleSamplePositions() const;
};

Expected<Dataset> ReadDatasetCsv(const std::string& path, const CsvColumns& columns = {});
Expected<Dataset> ParseDatasetCsv(const std::string& text, const std::string& source);

// Reads the sx, sy, sz (and n) columns as `kind` says: "mean" (the sigma of
// each row's mean: the variance of the mean is given, n is only recorded)
// or "sample" (the sigma of one of the row's n samples: it weighs the row as
// the scatter of n samples would, n >= 2). Refuses an undeclared or unknown
// kind when the columns are present, a kind without the columns, "sample"
// without n, and a sigma <= 0, naming the file and line.
Status ApplyRowSigma(const std::string& kind, Dataset* data);

}  // namespace abical

#endif  // ABICAL_DATASET_H_
