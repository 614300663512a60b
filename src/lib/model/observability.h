// Which parameters a set of positions can separate: the rank of the
// column-normalised, noise-whitened Jacobian by SVD.
#ifndef ABICAL_MODEL_OBSERVABILITY_H_
#define ABICAL_MODEL_OBSERVABILITY_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "abical/model.h"

namespace abical {

// Singular values below this fraction of the largest are taken as zero. The
// Jacobian's columns are first scaled to unit norm, so the threshold does not
// depend on units; exact confounding gives ~1e-15, while the weakest genuinely
// observable direction of any sensible design is far above 1e-9.
constexpr double kRankRelativeTolerance = 1e-9;

// A design whose normalised, whitened Jacobian has a condition number above
// this is nearly singular: its weakest parameter combination is determined
// 1e4 times worse than its best, so noise and small model errors become large
// parameter errors. The fits still report (with sigma) but warn. It measures
// confounding, not weak sensitivity (columns are normalised): the eight and
// twelve schemes have 1, and so does an eight scheme at 1 deg tilt (its
// z sigmas are merely large); two tilt levels 0.01 deg apart have 1.7e4.
constexpr double kIllConditionedThreshold = 1e4;

// RankAnalysis::weakest is computed only above this condition number (100x
// below kIllConditionedThreshold, where the fits' warning names it).
constexpr double kWeakestConditionFloor = 100.0;

struct NullDirection {
  // (column label, component) of a unit vector in the normalised parameter
  // space, largest first; only components above 1e-6 kept.
  std::vector<std::pair<int, double>> components;
};

struct RankAnalysis {
  int rank = 0;
  int num_params = 0;
  double condition_number = 0.0;  // of the normalised Jacobian (inf if singular)
  Eigen::VectorXd singular_values;
  std::vector<NullDirection> null_directions;
  // The right singular vector of the smallest singular value (the weakest
  // combination), in the form of a NullDirection; empty when num_params == 0
  // and when condition_number <= kWeakestConditionFloor (a well-conditioned
  // design has no weak combination worth naming; computing it was half the
  // rank check's cost).
  NullDirection weakest;
  bool FullRank() const { return rank == num_params; }
};

// `jacobian` columns carry the labels `column_labels` (what a NullDirection's
// components name: canonical indices, Index(ParamId), in the overload below).
RankAnalysis AnalyzeRank(const Eigen::MatrixXd& jacobian, const std::vector<int>& column_labels,
                         double relative_tolerance = kRankRelativeTolerance);
// Columns are the parameters `param_ids`; components are labelled Index(id).
RankAnalysis AnalyzeRank(const Eigen::MatrixXd& jacobian, const std::vector<ParamId>& param_ids,
                         double relative_tolerance = kRankRelativeTolerance);

// "tilt_zero +0.58, scale_x -0.33, ..." for people (labels are Index(ParamId)).
std::string DescribeDirection(const NullDirection& d);

}  // namespace abical

#endif  // ABICAL_MODEL_OBSERVABILITY_H_
