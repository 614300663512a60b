#include "problem.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include <Eigen/Dense>

#include "util/stats.h"

namespace abical::estimation {
namespace {

// One Ceres context per thread, shared by every problem that thread builds.
// Ceres 2.1 starts the worker threads of a context's pool on first use and
// keeps them: Covariance's SPARSE_QR asks for one (EnsureMinimumThreads(1),
// even with num_threads = 1), which with a context per problem meant a thread
// started and joined at every covariance. Per thread, so no two solves share
// one at the same time; it lives as long as the thread, longer than any
// problem.
ceres::Context* ThreadContext() {
  thread_local const std::unique_ptr<ceres::Context> context(ceres::Context::Create());
  return context.get();
}

ceres::Problem::Options ProblemOptions() {
  ceres::Problem::Options po;
  po.context = ThreadContext();
  return po;
}

// Ceres' DENSE_SVD refuses a Jacobian whose sigma_min / sigma_max is below
// sqrt(min_reciprocal_condition_number) (1e-14); SPARSE_QR only refuses an
// exactly rank-deficient R. The same rule on the covariance's eigenvalues
// (1 / sigma^2): lambda_min / lambda_max below 1e-14 is refused.
constexpr double kMinReciprocalCondition = 1e-14;

bool NearlySingular(const Eigen::MatrixXd& cov) {
  if (cov.rows() == 0) return false;
  // First a bound that needs no eigenvalues: for a symmetric positive
  // definite C, lambda_max <= |C|_inf and 1 / lambda_min <= |C^-1|_inf, so
  // lambda_min / lambda_max >= 1 / (|C|_inf |C^-1|_inf). Clear of the limit
  // (every fit that is not nearly singular) it decides; otherwise the
  // eigenvalues do.
  const int p = static_cast<int>(cov.rows());
  Eigen::LLT<Eigen::MatrixXd> llt(cov);
  if (llt.info() == Eigen::Success) {
    const Eigen::MatrixXd inv = llt.solve(Eigen::MatrixXd::Identity(p, p));
    const double bound =
        cov.cwiseAbs().rowwise().sum().maxCoeff() * inv.cwiseAbs().rowwise().sum().maxCoeff();
    if (std::isfinite(bound) && bound * kMinReciprocalCondition < 1.0) return false;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(cov, Eigen::EigenvaluesOnly);
  if (es.info() != Eigen::Success) return true;
  const double lo = es.eigenvalues()[0], hi = es.eigenvalues()[cov.rows() - 1];
  return !(lo > kMinReciprocalCondition * hi) || !std::isfinite(hi);
}

// Levenberg-Marquardt to tight tolerances, silent, on ONE thread. A relative
// step of 1e-12 ends the solve: the convergence is quadratic there, so the
// solution is good to far below that (the fits reproduce the linear solution
// to ~1e-12 where the models coincide), while the tolerances of 1e-15 / 1e-16
// used before spent three rejected steps of seven at the rounding floor
// (estimates moved by < 1.4e-8 sigma; docs/performance.md, 2026-12-17).
ceres::Solver::Options Options(int max_iterations) {
  ceres::Solver::Options so;
  // The normal equations (Cholesky of J'J): at most ~25 columns, and the
  // fits' columns are normalised (the full fit runs in units of its scale),
  // so squaring the condition number costs nothing measurable here, while it
  // halves the solve's instructions against DENSE_QR (callgrind,
  // BM_FullFitWithCovariance/16). Rank problems are caught before the solve
  // by the observability check and after it by the covariance.
  so.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  so.max_num_iterations = max_iterations;
  so.function_tolerance = 1e-14;
  so.gradient_tolerance = 1e-16;
  so.parameter_tolerance = 1e-12;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  return so;
}

// Eigenvalues of a residual covariance below this fraction of its largest
// are directions the fit has absorbed completely (leverage 1): they carry no
// residual and are left out of the Mahalanobis norm.
constexpr double kResidualNullFraction = 1e-12;

// D is the residual's dimension when known at compile time (3: a turntable
// position), else Eigen::Dynamic. `jk` is any expression of the d whitened
// Jacobian rows (a block of the whole Jacobian: no copy); `t` is scratch for
// jk * irls, reused over calls. The products are coefficient-wise (lazy): at
// 3 x 15 Eigen's blocked GEMM costs more in packing than in arithmetic.
template <int D, typename R, typename S, typename W, typename J>
Studentised StudentiseFixed(const R& r_in, const S& sigma_in, const W& w_in, const J& jk,
                            double weight, const Eigen::MatrixXd& irls, Eigen::MatrixXd* t) {
  using Vec = Eigen::Matrix<double, D, 1>;
  using Mat = Eigen::Matrix<double, D, D>;
  const Vec r = r_in;
  const Mat sigma = sigma_in, w = w_in;
  const int d = static_cast<int>(r.size());
  t->resize(d, irls.cols());
  t->noalias() = jk.lazyProduct(irls);
  const Mat hkk = weight * t->lazyProduct(jk.transpose());
  const Mat l = w.template triangularView<Eigen::Lower>().solve(Mat::Identity(d, d));
  Mat rc = sigma - l * hkk * l.transpose();
  rc = 0.5 * (rc + rc.transpose());
  Studentised out;
  out.normalized.resize(d);
  for (int i = 0; i < d; ++i) {
    out.normalized[i] =
        rc(i, i) > kResidualNullFraction * sigma(i, i) ? r[i] / std::sqrt(rc(i, i)) : 0.0;
  }
  Eigen::SelfAdjointEigenSolver<Mat> es(rc);
  const double top = es.eigenvalues().maxCoeff();
  double m2 = 0.0;
  for (int i = 0; i < d; ++i) {
    const double lambda = es.eigenvalues()[i];
    if (lambda > kResidualNullFraction * top) {
      const double c = es.eigenvectors().col(i).dot(r);
      m2 += c * c / lambda;
    }
  }
  out.norm = std::sqrt(m2);
  return out;
}

}  // namespace

std::vector<double*> Layout::Pointers() const {
  std::vector<double*> p;
  for (const ParameterBlock& b : blocks) p.push_back(b.data);
  return p;
}

void AddCalibrationBlocks(Calibration* cal, int num_blocks, const std::vector<ParamId>& free,
                          Layout* layout) {
  const int first = static_cast<int>(layout->blocks.size());
  for (int b = 0; b < num_blocks; ++b) {
    const Block block = static_cast<Block>(b);
    ParameterBlock pb;
    pb.data = cal->BlockData(block);
    pb.size = BlockSize(block);
    for (int i = 0; i < pb.size; ++i) {
      if (std::find(free.begin(), free.end(), ParamOf(block, i)) == free.end())
        pb.held.push_back(i);
    }
    layout->blocks.push_back(pb);
  }
  for (ParamId id : free)
    layout->free.push_back({first + static_cast<int>(BlockOf(id)), IndexInBlock(id)});
}

bool IsRobust(const std::string& loss) { return loss != "none"; }

std::unique_ptr<ceres::LossFunction> MakeLoss(const std::string& loss, double scale) {
  if (loss == "huber") return std::make_unique<ceres::HuberLoss>(scale);
  if (loss == "cauchy") return std::make_unique<ceres::CauchyLoss>(scale);
  return nullptr;
}

Problem::Problem(std::string source, std::string what, Layout layout, int num_observations,
                 CostFactory cost, SolveOptions options)
    : source_(std::move(source)),
      what_(std::move(what)),
      layout_(std::move(layout)),
      num_observations_(num_observations),
      cost_(std::move(cost)),
      options_(std::move(options)) {}

Problem::~Problem() = default;

Status Problem::SolveFromStart() {
  if (options_.loss == "cauchy") {
    if (Status s = SolveWith("huber"); !s.ok()) return s;
  }
  return SolveWith(options_.loss);
}

Status Problem::Refine() { return SolveWith(options_.loss); }

void Problem::Build(const std::string& loss) {
  last_ = std::make_unique<ceres::Problem>(ProblemOptions());
  const std::vector<double*> ptrs = layout_.Pointers();
  for (int k = 0; k < num_observations_; ++k) {
    last_->AddResidualBlock(cost_(k), MakeLoss(loss, options_.loss_scale).release(), ptrs);
  }
  for (const ParameterBlock& b : layout_.blocks) {
    if (b.Constant()) {
      last_->SetParameterBlockConstant(b.data);
    } else if (!b.held.empty()) {
      last_->SetManifold(b.data, new ceres::SubsetManifold(b.size, b.held));
    }
  }
}

void Problem::Rebuild() { Build(options_.loss); }

Status Problem::SolveWith(const std::string& loss) {
  Build(loss);
  ceres::Solver::Summary summary;
  ceres::Solve(Options(options_.max_iterations), last_.get(), &summary);
  const int iterations = static_cast<int>(summary.iterations.size()) - 1;
  if (!solved_) {
    info_.used = true;
    info_.initial_cost = summary.initial_cost;
    info_.iterations = 0;
    solved_ = true;
  }
  info_.iterations += iterations;
  info_.termination = ceres::TerminationTypeToString(summary.termination_type);
  info_.message = summary.message;
  info_.final_cost = summary.final_cost;
  if (!summary.IsSolutionUsable() || summary.termination_type != ceres::CONVERGENCE) {
    return NotConverged(source_, what_, summary);
  }
  return Status::Ok();
}

Expected<Eigen::MatrixXd> Problem::Covariance() const {
  ceres::Covariance::Options co;
  // Eigen's sparse QR of the Jacobian: 2x fewer instructions than the dense
  // SVD for these 40-50 x 12-25 Jacobians (docs/performance.md), with the
  // SVD's near-singularity rule applied below. Its one pool thread is the
  // thread context's (ThreadContext), started once per thread.
  co.algorithm_type = ceres::SPARSE_QR;
  co.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
  co.num_threads = 1;
  ceres::Covariance covariance(co);
  std::vector<const double*> varying;
  for (const ParameterBlock& b : layout_.blocks)
    if (!b.Constant()) varying.push_back(b.data);
  std::vector<std::pair<const double*, const double*>> pairs;
  for (size_t i = 0; i < varying.size(); ++i)
    for (size_t j = i; j < varying.size(); ++j) pairs.push_back({varying[i], varying[j]});
  auto refuse = [&]() -> Expected<Eigen::MatrixXd> {
    // "the thermal covariance" for the "thermal fit".
    const std::string noun = what_.size() > 4 && what_.compare(what_.size() - 4, 4, " fit") == 0
                                 ? what_.substr(0, what_.size() - 4)
                                 : what_;
    return Unobservable(source_ + ": Ceres could not compute the " + noun +
                        " covariance: the Jacobian is rank-deficient at the solution");
  };
  if (!last_ || !covariance.Compute(pairs, last_.get())) return refuse();
  // Each pair of blocks is read from Ceres once (GetCovarianceBlock copies
  // and transposes a whole block: reading it per element was ~p^2 calls).
  const std::vector<Column>& cols = layout_.free;
  const int p = static_cast<int>(cols.size());
  const int nb = static_cast<int>(layout_.blocks.size());
  std::vector<std::vector<double>> cache(static_cast<size_t>(nb) * nb);
  auto block_pair = [&](int i, int j) -> const std::vector<double>& {
    std::vector<double>& m = cache[static_cast<size_t>(i) * nb + j];
    if (m.empty()) {
      const ParameterBlock& bi = layout_.blocks[i];
      const ParameterBlock& bj = layout_.blocks[j];
      m.resize(static_cast<size_t>(bi.size) * bj.size);
      covariance.GetCovarianceBlock(bi.data, bj.data, m.data());
    }
    return m;
  };
  Eigen::MatrixXd out(p, p);
  for (int a = 0; a < p; ++a) {
    for (int b = a; b < p; ++b) {
      const std::vector<double>& m = block_pair(cols[a].block, cols[b].block);
      const int bsize = layout_.blocks[cols[b].block].size;
      out(a, b) = m[cols[a].index * bsize + cols[b].index];
      out(b, a) = out(a, b);
    }
  }
  if (NearlySingular(out)) return refuse();
  return out;
}

SolverInfo Problem::Info() const { return info_; }

bool InverseSpd(const Eigen::MatrixXd& m, Eigen::MatrixXd* inv) {
  Eigen::LLT<Eigen::MatrixXd> llt(m);
  if (llt.info() != Eigen::Success) return false;
  *inv = llt.solve(Eigen::MatrixXd::Identity(m.rows(), m.cols()));
  *inv = 0.5 * (*inv + inv->transpose());
  return true;
}

Expected<Information> InformationAt(const Eigen::MatrixXd& jw, int rows_per_observation,
                                    const Eigen::VectorXd& whitened_sq, const SolveOptions& loss,
                                    const std::string& source) {
  Information out;
  const int n = static_cast<int>(whitened_sq.size());
  out.weight = Eigen::VectorXd::Ones(n);
  const std::unique_ptr<ceres::LossFunction> rho = MakeLoss(loss.loss, loss.loss_scale);
  if (rho) {
    for (int k = 0; k < n; ++k) {
      double e[3];
      rho->Evaluate(whitened_sq[k], e);
      out.weight[k] = e[1];
    }
  }
  const Eigen::MatrixXd info = jw.transpose() * jw;
  bool ok = InverseSpd(info, &out.predicted);
  if (rho) {
    const Eigen::VectorXd rows =
        out.weight.replicate(1, rows_per_observation).transpose().reshaped();
    ok = ok && InverseSpd(jw.transpose() * rows.asDiagonal() * jw, &out.irls);
  } else {
    out.irls = out.predicted;  // the same matrix without a loss: one inverse
  }
  if (!ok) {
    return Unobservable(source +
                        ": the information matrix is singular at the solution: the "
                        "parameters cannot all be estimated there");
  }
  return out;
}

Studentised Studentise(const Eigen::VectorXd& r, const Eigen::MatrixXd& sigma,
                       const Eigen::MatrixXd& sqrt_info, const Eigen::MatrixXd& jw_rows,
                       double weight, const Eigen::MatrixXd& irls) {
  Eigen::MatrixXd t;
  switch (r.size()) {
    case 1:
      return StudentiseFixed<1>(r, sigma, sqrt_info, jw_rows, weight, irls, &t);
    case 3:
      return StudentiseFixed<3>(r, sigma, sqrt_info, jw_rows, weight, irls, &t);
    default:
      return StudentiseFixed<Eigen::Dynamic>(r, sigma, sqrt_info, jw_rows, weight, irls, &t);
  }
}

double StudentisePositions(const std::vector<PositionData>& positions,
                           const std::vector<Eigen::Vector3d>& resid,
                           const std::vector<Eigen::Matrix3d>& cov,
                           const std::vector<Eigen::Matrix3d>& w, const Eigen::MatrixXd& jw,
                           const Information& info, double outlier_threshold,
                           std::vector<PositionResidual>* out, Eigen::Vector3d* sum_sq) {
  double chi2 = 0.0;
  sum_sq->setZero();
  Eigen::MatrixXd t;  // scratch of StudentiseFixed
  out->reserve(out->size() + positions.size());
  for (size_t k = 0; k < positions.size(); ++k) {
    const PositionData& d = positions[k];
    const Eigen::Vector3d& r = resid[k];
    chi2 += (w[k] * r).squaredNorm();
    *sum_sq += r.cwiseProduct(r);
    const Studentised st =
        StudentiseFixed<3>(r, cov[k], w[k], jw.middleRows<3>(3 * k), info.weight[k], info.irls, &t);
    PositionResidual pr;
    pr.label = d.label;
    pr.tilt_deg = d.tilt_deg;
    pr.rotary_deg = d.rotary_deg;
    pr.count = d.count;
    pr.residual = r;
    pr.normalized = st.normalized;
    pr.norm = st.norm;
    pr.outlier = pr.norm > outlier_threshold;
    out->push_back(pr);
  }
  return chi2;
}

void SetFitStatistics(int observations, long samples, int dof, const Eigen::Vector3d& sum_sq,
                      double chi2, const char* sigma_source, const Eigen::Vector3d& noise_sigma,
                      FitInfo* fit) {
  fit->positions = observations;
  fit->samples = samples;
  fit->dof = dof;
  fit->rms = (sum_sq / observations).cwiseSqrt();
  fit->noise_sigma = noise_sigma;
  fit->chi2 = chi2;
  fit->p_value = dof > 0 ? Chi2SurvivalFunction(chi2, dof) : 1.0;
  fit->sigma_source = sigma_source;
  // An estimator that did not say it carried the noise model's correlation
  // across positions treated the position means as independent.
  if (fit->sigma_source == "noise_model" && fit->noise_correlation.empty())
    fit->noise_correlation = "diagonal";
}

Expected<Eigen::MatrixXd> SandwichCovariance(const Eigen::MatrixXd& jw, int rows_per_observation,
                                             const Eigen::VectorXd& whitened_sq,
                                             const SolveOptions& loss, const std::string& source) {
  const std::unique_ptr<ceres::LossFunction> rho = MakeLoss(loss.loss, loss.loss_scale);
  const int d = rows_per_observation;
  const int n = static_cast<int>(whitened_sq.size());
  const int p = static_cast<int>(jw.cols());
  Eigen::MatrixXd info = Eigen::MatrixXd::Zero(p, p);
  double sum_a = 0.0, sum_b = 0.0, sum_w = 0.0;
  for (int k = 0; k < n; ++k) {
    const double s = whitened_sq[k];
    double e[3] = {s, 1.0, 0.0};
    if (rho) rho->Evaluate(s, e);
    info += e[1] * jw.middleRows(d * k, d).transpose() * jw.middleRows(d * k, d);
    sum_w += e[1];
    sum_a += e[1] + 2.0 * e[2] * s / d;
    sum_b += e[1] * e[1] * s / d;
  }
  const int rows = d * n;
  double c = sum_b * sum_w / (sum_a * sum_a);
  if (rows > p) c *= static_cast<double>(rows) / static_cast<double>(rows - p);
  Eigen::MatrixXd info_inv;
  if (!(sum_a > 0.0) || !(c > 0.0) || !InverseSpd(info, &info_inv)) {
    return Unobservable(source +
                        ": the robust fit's expected Hessian is not positive definite "
                        "at the solution: its sandwich covariance is undefined");
  }
  return Eigen::MatrixXd(c * info_inv);
}

Expected<Eigen::MatrixXd> CorrelatedSandwich(const Eigen::MatrixXd& jw,
                                             const Eigen::MatrixXd& whitened_cov,
                                             const std::string& source) {
  Eigen::MatrixXd h_inv;
  if (jw.rows() != whitened_cov.rows() || !InverseSpd(jw.transpose() * jw, &h_inv)) {
    return Unobservable(source +
                        ": the information matrix is singular at the solution: the "
                        "covariance with the correlated noise is undefined");
  }
  const Eigen::MatrixXd a = jw * h_inv;  // rows x p
  Eigen::MatrixXd c = a.transpose() * whitened_cov * a;
  c = 0.5 * (c + c.transpose());
  if (Eigen::LLT<Eigen::MatrixXd>(c).info() != Eigen::Success) {
    return Unobservable(source +
                        ": the covariance with the correlated noise is not positive definite");
  }
  return c;
}

namespace {

// The REML pieces at v (see RemlVariance): score numerator r'PDPr - tr(PD),
// tr(PDPD) and chi2 = r' Sigma^-1 r.
struct RemlTerms {
  double score = 0.0, info = 0.0, chi2 = 0.0;
  bool ok = false;
};

// The per-observation pieces are stacked over the N = sum d_k rows once
// (S J, D S J, S D S J and S r), so that each of the p x p sums is one
// product of N x p matrices instead of n small products (each of which went
// through Eigen's blocked GEMM, with its packing and temporaries: ~0.7 M
// instructions a call on 16 positions before).
RemlTerms RemlAt(const VarianceModel& m, double v) {
  RemlTerms t;
  const int n = static_cast<int>(m.base.size());
  const int p = static_cast<int>(m.jacobian.cols());
  const int rows = static_cast<int>(m.jacobian.rows());
  const Eigen::MatrixXd& j = m.jacobian;
  std::vector<Eigen::MatrixXd> sinv(n);
  Eigen::MatrixXd sj(rows, p), dsj(rows, p), sdsj(rows, p);
  Eigen::VectorXd sr(rows), r(rows);
  double tr_sd = 0.0, tr_sdsd = 0.0;
  int row = 0;
  for (int k = 0; k < n; ++k) {
    const int d = static_cast<int>(m.base[k].rows());
    const Eigen::MatrixXd sigma = m.base[k] + v * m.shape[k];
    if (!InverseSpd(sigma, &sinv[k])) return t;
    const Eigen::MatrixXd& sk = sinv[k];
    const Eigen::MatrixXd sd = sk.lazyProduct(m.shape[k]);
    tr_sd += sd.trace();
    tr_sdsd += sd.lazyProduct(sd).trace();
    sj.middleRows(row, d).noalias() = sk.lazyProduct(j.middleRows(row, d));
    dsj.middleRows(row, d).noalias() = m.shape[k].lazyProduct(sj.middleRows(row, d));
    sdsj.middleRows(row, d).noalias() = sk.lazyProduct(dsj.middleRows(row, d));
    r.segment(row, d) = m.residual[k];
    sr.segment(row, d).noalias() = sk.lazyProduct(m.residual[k]);
    row += d;
  }
  const Eigen::MatrixXd info = j.transpose() * sj;  // J'S J
  t.chi2 = r.dot(sr);
  Eigen::MatrixXd info_inv;
  if (!InverseSpd(0.5 * (info + info.transpose()), &info_inv)) return t;
  const Eigen::VectorXd beta = info_inv * (sj.transpose() * r);  // (J'SJ)^-1 J'S r
  const Eigen::VectorXd pr = sr - sj * beta;                     // P r = S (r - J beta)
  double q = 0.0;
  row = 0;
  for (int k = 0; k < n; ++k) {
    const int d = static_cast<int>(m.base[k].rows());
    q += pr.segment(row, d).dot(m.shape[k] * pr.segment(row, d));
    row += d;
  }
  const Eigen::MatrixXd a = sj.transpose() * dsj;    // J'S D S J
  const Eigen::MatrixXd b = dsj.transpose() * sdsj;  // J'S D S D S J
  const Eigen::MatrixXd ma = info_inv * a;
  const double tr_pd = tr_sd - ma.trace();
  t.info = tr_sdsd - 2.0 * (info_inv * b).trace() + (ma * ma).trace();
  t.score = q - tr_pd;
  t.ok = t.info > 0.0 && std::isfinite(t.info) && std::isfinite(t.score);
  return t;
}

}  // namespace

VarianceEstimate RemlVariance(const VarianceModel& m, double start) {
  VarianceEstimate out;
  double v = std::max(0.0, start);
  RemlTerms t = RemlAt(m, v);
  for (int it = 0; it < 200 && t.ok; ++it) {
    out.iterations = it + 1;
    const double scale = std::sqrt(2.0 / t.info);  // sigma of v at v
    // Far from the estimate (a misfit many sigma beyond the noise model)
    // the likelihood is not quadratic in v: grow at most tenfold a step.
    const double next = std::min(std::max(0.0, v + t.score / t.info), 10.0 * (v + scale));
    const bool done = std::abs(next - v) <= 1e-10 * std::max(v, scale);
    RemlTerms tn = RemlAt(m, next);
    if (!tn.ok) break;  // keeps the last good v
    v = next;
    t = tn;
    if (done) break;
  }
  out.value = v;
  out.sigma = t.ok ? std::sqrt(2.0 / t.info) : 0.0;
  out.chi2 = t.chi2;
  return out;
}

Expected<VarianceEstimate> EstimateVarianceComponent(const SolveAtVariance& solve, double start,
                                                     double max_value, const std::string& source) {
  double v = std::max(0.0, start);
  for (int it = 1; it <= 30; ++it) {
    auto model = solve(v);
    if (!model.ok()) return model.status();
    VarianceEstimate e = RemlVariance(*model, v);
    if (!(e.sigma > 0.0)) {
      return Unobservable(source +
                          ": the variance component cannot be estimated: the "
                          "restricted likelihood has no curvature at the solution");
    }
    if (std::abs(e.value - v) <= 1e-6 * std::max(v, e.sigma)) {
      e.value = v;  // the fit was solved at v
      e.iterations = it;
      return e;
    }
    if (e.value > max_value) {
      e.beyond_max = true;
      return e;
    }
    v = e.value;
  }
  return Status(StatusCode::kNotConverged,
                source +
                    ": the estimate of the misfit variance component did not settle in 30 "
                    "solves");
}

Status NotConverged(const std::string& source, const std::string& what,
                    const ceres::Solver::Summary& s) {
  return Status(StatusCode::kNotConverged, source + ": the " + what + " did not converge (" +
                                               ceres::TerminationTypeToString(s.termination_type) +
                                               "): " + s.message);
}

}  // namespace abical::estimation
