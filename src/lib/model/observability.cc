#include "model/observability.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <Eigen/SVD>

#include "abical/model.h"

namespace abical {

RankAnalysis AnalyzeRank(const Eigen::MatrixXd& jacobian, const std::vector<int>& param_ids,
                         double relative_tolerance) {
  RankAnalysis out;
  const int p = static_cast<int>(jacobian.cols());
  out.num_params = p;
  if (p == 0) return out;
  Eigen::MatrixXd j = jacobian;
  for (int c = 0; c < p; ++c) {
    const double n = j.col(c).norm();
    if (n > 0.0) j.col(c) /= n;
  }
  auto direction = [&](const Eigen::VectorXd& v) {
    NullDirection d;
    for (int c = 0; c < p; ++c) {
      if (std::abs(v[c]) > 1e-6) d.components.push_back({param_ids[c], v[c]});
    }
    std::sort(d.components.begin(), d.components.end(),
              [](const auto& a, const auto& b) { return std::abs(a.second) > std::abs(b.second); });
    return d;
  };
  // Fast path for a clearly well-conditioned j: the eigenvalues of the p x p
  // Gram matrix are the squared singular values, good to ~1e-16 cond^2
  // relative (1e-6 at the limit), at a small fraction of the Jacobi SVD's
  // cost. Anything near singular goes to the SVD below.
  // The fast path may only say "full rank" where the caller's tolerance
  // would too (a caller asking for 1e-3 means a condition limit of 1e3).
  constexpr double kGramConditionLimit = 1e5;
  const double limit = std::min(kGramConditionLimit, 1.0 / relative_tolerance);
  // Eigenvalues only: the eigenvectors (the weakest direction) cost as much
  // again and are read only for an ill-conditioned design (its warning), so
  // they are computed only above kWeakestConditionFloor.
  if (j.rows() >= p) {
    const Eigen::MatrixXd gram = j.transpose() * j;
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(gram, Eigen::EigenvaluesOnly);
    const Eigen::VectorXd lambda = es.eigenvalues();  // ascending
    if (es.info() == Eigen::Success && lambda[0] * limit * limit > lambda[p - 1]) {
      out.rank = p;
      out.singular_values = lambda.reverse().cwiseSqrt();
      out.condition_number = std::sqrt(lambda[p - 1] / lambda[0]);
      if (out.condition_number > kWeakestConditionFloor) {
        Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> ev(gram);
        if (ev.info() == Eigen::Success) out.weakest = direction(ev.eigenvectors().col(0));
      }
      return out;
    }
  }
  // A tall matrix padded to at least p rows so the SVD returns p singular
  // values even when there are fewer observations than parameters.
  if (j.rows() < p) {
    Eigen::MatrixXd padded = Eigen::MatrixXd::Zero(p, p);
    padded.topRows(j.rows()) = j;
    j = padded;
  } else if (j.rows() > p) {
    // The SVD of a tall j runs on its p x p factor R (j = Q R): the same
    // singular values and right vectors, at a fraction of the cost.
    Eigen::HouseholderQR<Eigen::MatrixXd> qr(j);
    j = qr.matrixQR().topRows(p).triangularView<Eigen::Upper>();
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(j, Eigen::ComputeFullV);
  out.singular_values = svd.singularValues();
  const double smax = out.singular_values[0];
  int rank = 0;
  for (int i = 0; i < p; ++i) {
    if (out.singular_values[i] > relative_tolerance * smax) ++rank;
  }
  out.rank = rank;
  out.condition_number =
      rank == p ? smax / out.singular_values[p - 1] : std::numeric_limits<double>::infinity();
  for (int i = rank; i < p; ++i) out.null_directions.push_back(direction(svd.matrixV().col(i)));
  out.weakest = direction(svd.matrixV().col(p - 1));
  return out;
}

RankAnalysis AnalyzeRank(const Eigen::MatrixXd& jacobian, const std::vector<ParamId>& param_ids,
                         double relative_tolerance) {
  std::vector<int> labels;
  labels.reserve(param_ids.size());
  for (ParamId id : param_ids) labels.push_back(Index(id));
  return AnalyzeRank(jacobian, labels, relative_tolerance);
}

std::string DescribeDirection(const NullDirection& d) {
  std::string s;
  for (const auto& [id, w] : d.components) {
    char buf[64];
    std::snprintf(buf, sizeof(buf), "%s%s %+.2f", s.empty() ? "" : ", ",
                  ParamName(ParamFromIndex(id)), w);
    s += buf;
  }
  return s;
}

}  // namespace abical
