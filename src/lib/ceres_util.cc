#include "ceres_util.h"

#include <algorithm>

namespace abical::ceres_util {

std::unique_ptr<ceres::LossFunction> MakeLoss(const std::string& loss, double scale) {
  if (loss == "huber") return std::make_unique<ceres::HuberLoss>(scale);
  if (loss == "cauchy") return std::make_unique<ceres::CauchyLoss>(scale);
  return nullptr;
}

ceres::Solver::Options TightOptions(ceres::LinearSolverType linear_solver, int max_iterations) {
  ceres::Solver::Options so;
  so.linear_solver_type = linear_solver;
  so.max_num_iterations = max_iterations;
  so.function_tolerance = 1e-16;
  so.gradient_tolerance = 1e-16;
  so.parameter_tolerance = 1e-15;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  return so;
}

void HoldAllBut(ceres::Problem* problem, Block block, double* data,
                const std::vector<int>& free) {
  std::vector<int> held_idx;
  for (int i = 0; i < BlockSize(block); ++i) {
    if (std::find(free.begin(), free.end(), ParamId(block, i)) == free.end()) held_idx.push_back(i);
  }
  if (static_cast<int>(held_idx.size()) == BlockSize(block)) {
    problem->SetParameterBlockConstant(data);
  } else if (!held_idx.empty()) {
    problem->SetManifold(data, new ceres::SubsetManifold(BlockSize(block), held_idx));
  }
}

Status CovarianceOfFree(ceres::Problem* problem, const std::vector<int>& free,
                        Calibration* cal, Eigen::MatrixXd* out) {
  ceres::Covariance::Options co;
  // Dense SVD: at most 18 columns, and it reports rank deficiency honestly.
  co.algorithm_type = ceres::DENSE_SVD;
  co.num_threads = 1;
  ceres::Covariance covariance(co);
  std::vector<const double*> blocks;
  for (int b = 0; b < kNumBlocks; ++b) {
    const double* ptr = cal->BlockData(static_cast<Block>(b));
    if (problem->HasParameterBlock(ptr) && !problem->IsParameterBlockConstant(ptr)) {
      blocks.push_back(ptr);
    }
  }
  std::vector<std::pair<const double*, const double*>> pairs;
  for (size_t i = 0; i < blocks.size(); ++i)
    for (size_t j = i; j < blocks.size(); ++j) pairs.push_back({blocks[i], blocks[j]});
  if (!covariance.Compute(pairs, problem)) {
    return Unobservable(
        "Ceres could not compute the covariance: the Jacobian is rank-deficient at the solution");
  }
  const int p = static_cast<int>(free.size());
  out->resize(p, p);
  // One GetCovarianceBlock per pair of blocks, not per pair of parameters.
  double m[kNumBlocks][kNumBlocks][6 * 6];
  bool have[kNumBlocks][kNumBlocks] = {};
  for (int a = 0; a < p; ++a) {
    for (int b = 0; b < p; ++b) {
      const Block ba = BlockOf(free[a]), bb = BlockOf(free[b]);
      const int ia = static_cast<int>(ba), ib = static_cast<int>(bb);
      if (!have[ia][ib]) {
        covariance.GetCovarianceBlock(cal->BlockData(ba), cal->BlockData(bb), m[ia][ib]);
        have[ia][ib] = true;
      }
      (*out)(a, b) = m[ia][ib][IndexInBlock(free[a]) * BlockSize(bb) + IndexInBlock(free[b])];
    }
  }
  *out = 0.5 * (*out + out->transpose());
  return Status::Ok();
}

SolverInfo SolverInfoFrom(const ceres::Solver::Summary& s) {
  SolverInfo info;
  info.used = true;
  info.termination = ceres::TerminationTypeToString(s.termination_type);
  info.message = s.message;
  info.iterations = static_cast<int>(s.iterations.size()) - 1;
  info.initial_cost = s.initial_cost;
  info.final_cost = s.final_cost;
  return info;
}

Status NotConverged(const std::string& source, const std::string& what,
                    const ceres::Solver::Summary& s) {
  return Status(StatusCode::kNotConverged,
                source + ": the " + what + " did not converge (" +
                    ceres::TerminationTypeToString(s.termination_type) + "): " + s.message);
}

}  // namespace abical::ceres_util
