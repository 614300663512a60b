// The linear fit's rank message and its conditioning shortcut (per-axis Gram
// blocks: a clearly well-conditioned design needs no model Jacobian).
#include "estimation/linear_conditioning.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "estimation/diagnostics.h"
#include "model/jacobian.h"
#include "noise/observation_noise.h"

namespace abical {
namespace {

// The parameter that K_ij (j < 3) or V0_i (j == 3) maps to near identity:
// diagonal -> scale_i, off-diagonal -> mis_ij, column 3 -> bias_i.
ParamId NominalParamOf(int i, int j) {
  if (j == 3) return pid::kBiasX + i;
  if (i == j) return pid::kScaleX + i;
  static const ParamId kMis[3][3] = {{pid::kBiasX, pid::kMisXY, pid::kMisXZ},  // diagonal unused
                                     {pid::kMisYX, pid::kBiasX, pid::kMisYZ},
                                     {pid::kMisZX, pid::kMisZY, pid::kBiasX}};
  return kMis[i][j];
}

// True when the whitened Jacobian of the 12 parameters is clearly below the
// ill-conditioning threshold (so that ConditioningWarning would say nothing),
// computed without evaluating the model: with a diagonal observation
// covariance the column-normalised Gram matrix J^T J is block diagonal, axis
// i's block A_i^T (H^T W_i H) A_i with A_i = dx_i/dp_i, and its eigenvalues
// are those of the three 4 x 4 blocks. False (decide with the full analysis)
// when a covariance is not diagonal or the condition number is within 1e-3 of
// the threshold.
bool ClearlyWellConditioned(const std::array<Eigen::Matrix4d, 3>& info,
                            const std::array<Eigen::Matrix4d, 3>& dxdp_axis,
                            const std::vector<Eigen::Matrix3d>& cov) {
  for (const Eigen::Matrix3d& c : cov) {
    if (c(0, 1) != 0.0 || c(0, 2) != 0.0 || c(1, 2) != 0.0 || c(1, 0) != 0.0 || c(2, 0) != 0.0 ||
        c(2, 1) != 0.0) {
      return false;
    }
  }
  const double limit = 0.999 * kIllConditionedThreshold;
  std::array<Eigen::Matrix4d, 3> gram;
  double hi_bound = 0.0, inv_lo_bound = 0.0;
  for (int i = 0; i < 3; ++i) {
    Eigen::Matrix4d& g = gram[i];
    g = dxdp_axis[i].transpose() * info[i] * dxdp_axis[i];
    Eigen::Vector4d d;
    for (int c = 0; c < 4; ++c) d[c] = g(c, c) > 0.0 ? 1.0 / std::sqrt(g(c, c)) : 1.0;
    g = d.asDiagonal() * g * d.asDiagonal();
    // Without the eigenvalues first: for a symmetric matrix every induced
    // norm bounds the spectral radius, so lambda_max <= |g|_inf and
    // 1 / lambda_min <= |g^-1|_inf; the condition number of the whole (the
    // largest eigenvalue of any block over the smallest of any) is at most the
    // product of the largest of each. Clearly below the limit: no eigenvalues.
    const Eigen::Matrix4d inv = g.inverse();
    hi_bound = std::max(hi_bound, g.cwiseAbs().rowwise().sum().maxCoeff());
    inv_lo_bound = std::max(inv_lo_bound, inv.cwiseAbs().rowwise().sum().maxCoeff());
  }
  const double bound = hi_bound * inv_lo_bound;
  if (std::isfinite(bound) && bound > 0.0 && bound < limit * limit) return true;
  double lo = std::numeric_limits<double>::infinity(), hi = 0.0;
  for (int i = 0; i < 3; ++i) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> es(gram[i], Eigen::EigenvaluesOnly);
    if (es.info() != Eigen::Success) return false;
    lo = std::min(lo, es.eigenvalues()[0]);
    hi = std::max(hi, es.eigenvalues()[3]);
  }
  return lo > 0.0 && std::isfinite(hi) && lo * limit * limit > hi;
}

}  // namespace

std::string DescribeDeficiency(const Eigen::MatrixXd& h) {
  // The 4 columns of h are (f_x, f_y, f_z, 1): one null direction of h is a
  // combination that every axis' row of (K, V0) cannot separate.
  std::vector<int> ids = {0, 1, 2, 3};
  RankAnalysis ra = AnalyzeRank(h, ids);
  static const char* kCol[4] = {"f_x", "f_y", "f_z", "constant"};
  std::string msg;
  for (const NullDirection& d : ra.null_directions) {
    std::string cols, params;
    for (const auto& [c, w] : d.components) {
      if (std::abs(w) < 1e-3) continue;
      cols += (cols.empty() ? "" : ", ") + std::string(kCol[c]);
      for (int i = 0; i < 3; ++i) {
        params += (params.empty() ? "" : ", ") + std::string(ParamName(NominalParamOf(i, c)));
      }
    }
    msg += "\n  cannot separate " + params + ": across these positions " + cols +
           " are linearly dependent";
  }
  return msg;
}

std::string LinearConditioningWarning(const Dataset& data,
                                      const std::array<Eigen::Matrix4d, 3>& info,
                                      const std::array<Eigen::Matrix4d, 3>& dxdp_axis,
                                      const std::vector<Eigen::Matrix3d>& cov,
                                      const CalibrationResult& out) {
  if (ClearlyWellConditioned(info, dxdp_axis, cov)) return "";
  const int n = static_cast<int>(data.positions.size());
  // Conditioning of the whitened Jacobian over the 12 parameters.
  std::vector<Position> positions;
  std::vector<Eigen::Matrix3d> sqrt_info(n, Eigen::Matrix3d::Zero());
  for (int k = 0; k < n; ++k) {
    positions.push_back({data.positions[k].tilt_deg, data.positions[k].rotary_deg});
    SqrtInformation(cov[k], &sqrt_info[k]);
  }
  const Eigen::MatrixXd j =
      WhitenedModelJacobian(positions, sqrt_info, out.calibration).leftCols(kNumTriadLinear);
  return ConditioningWarning(AnalyzeRank(j, out.estimated), out);
}

}  // namespace abical
