// Private to the library: the one estimation core every Ceres estimator (the
// full turntable fit, the thermal fit, the gravity-norm fit) runs on. An
// estimator brings a cost functor (its residual blocks) and a parameter
// layout (which blocks, which of their values are free); this module owns the
// rest: the problem, the solve schedule and its convergence rule, Ceres'
// covariance, the checked predicted covariance, studentised residuals and the
// fit statistics. docs/architecture-estimation.md describes it. Not
// installed; Ceres stays out of the public headers.
#ifndef ABICAL_SRC_LIB_ESTIMATION_PROBLEM_H_
#define ABICAL_SRC_LIB_ESTIMATION_PROBLEM_H_

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <ceres/ceres.h>
#include <Eigen/Core>

#include "abical/ingest.h"
#include "abical/model.h"
#include "abical/result.h"
#include "abical/status.h"

namespace abical::estimation {

// One Ceres parameter block: `size` values at `data`, of which the indices in
// `held` are kept at their values (all of them: a constant block; some: a
// SubsetManifold). Held parameters are never special cases in a residual.
struct ParameterBlock {
  double* data = nullptr;
  int size = 0;
  std::vector<int> held;
  bool Constant() const { return static_cast<int>(held.size()) == size; }
};

// A free parameter: value `index` of layout block `block`.
struct Column {
  int block = 0;
  int index = 0;
};

// The parameters of a problem: every residual block takes `blocks` in this
// order; `free` lists the estimated values in the order of the covariance.
struct Layout {
  std::vector<ParameterBlock> blocks;
  std::vector<Column> free;
  std::vector<double*> Pointers() const;
};

// Adds the first `num_blocks` model.h blocks of `cal` (bias, scale, mis, k2,
// table) as layout blocks 0..num_blocks-1, holding every value whose id is
// not in `free`, and appends the ids of `free` (in that order) as columns.
void AddCalibrationBlocks(Calibration* cal, int num_blocks, const std::vector<ParamId>& free,
                          Layout* layout);

// The residual block of observation k (a new cost function, owned by the
// problem). Called at every solve, so it may read state that changed since.
using CostFactory = std::function<ceres::CostFunction*(int k)>;

// What varies between estimators in the solve: the loss (none | huber |
// cauchy, its scale in sigma of the whitened residual) and the iteration cap.
struct SolveOptions {
  std::string loss = "none";
  double loss_scale = 1.0;
  int max_iterations = 200;
};

// A robust loss (huber | cauchy), not none: the one place the loss is
// compared with "none".
bool IsRobust(const std::string& loss);

// none | huber | cauchy with its scale; nullptr for none.
std::unique_ptr<ceres::LossFunction> MakeLoss(const std::string& loss, double scale);

// The problem and its solve schedule. Every solve: Levenberg-Marquardt,
// DENSE_NORMAL_CHOLESKY, tight tolerances, silent, one thread (Ceres sums the cost over
// threads in no fixed order: results must be byte-identical), and it must end
// in CONVERGENCE with a usable solution, else kNotConverged (exit 1).
class Problem {
 public:
  // `source` and `what` name the fit in messages ("SOURCE: the WHAT did not
  // converge ..."); `num_observations` residual blocks from `cost`.
  Problem(std::string source, std::string what, Layout layout, int num_observations,
          CostFactory cost, SolveOptions options);
  ~Problem();

  // From the current values: for cauchy first Huber with the same scale
  // (Cauchy's loss is not convex: from a start an outlier dragged away every
  // residual can sit in its flat tail; Huber's brings the fit to the inliers),
  // then the loss itself.
  Status SolveFromStart();
  // One more solve with the loss alone (after the noise model or the start
  // was re-evaluated at the solution).
  Status Refine();
  // The problem at the current parameters with cost functions made anew (so
  // with the weights of now), not solved: for Covariance() at a solution
  // that is restored rather than solved again.
  void Rebuild();

  // Ceres' covariance (sparse QR, one thread, on the thread's Ceres context)
  // of the free parameters at the last solve's solution, robust loss
  // included as Ceres corrects the Jacobian for it. Rank-deficient there, or
  // nearly (lambda_min / lambda_max of the covariance below 1e-14, the limit
  // Ceres' dense SVD applies): kUnobservable (exit 2).
  Expected<Eigen::MatrixXd> Covariance() const;

  // Termination and message of the last solve, iterations over every solve,
  // initial cost of the first (at the start), final cost of the last.
  SolverInfo Info() const;

  const Layout& layout() const { return layout_; }
  const SolveOptions& options() const { return options_; }

 private:
  Status SolveWith(const std::string& loss);
  void Build(const std::string& loss);

  std::string source_, what_;
  Layout layout_;
  int num_observations_;
  CostFactory cost_;
  SolveOptions options_;
  std::unique_ptr<ceres::Problem> last_;
  SolverInfo info_;
  bool solved_ = false;
};

// The information matrix of a fit at its solution, from the whitened
// Jacobian `jw` (`rows_per_observation` rows per observation, one column per
// free parameter), and its checked inverses.
struct Information {
  Eigen::MatrixXd predicted;  // (Jw' Jw)^-1: the design and the noise model alone
  Eigen::MatrixXd irls;       // (Jw' diag(rho') Jw)^-1: the iteratively reweighted fit's
  Eigen::VectorXd weight;     // rho'(|e_k|^2) per observation; 1 without a loss
};

// `whitened_sq[k]` is |e_k|^2 of observation k. Either matrix singular (LLT
// fails): kUnobservable (exit 2), "SOURCE: the information matrix is singular
// at the solution ...".
Expected<Information> InformationAt(const Eigen::MatrixXd& jw, int rows_per_observation,
                                    const Eigen::VectorXd& whitened_sq, const SolveOptions& loss,
                                    const std::string& source);

// Inverse of a symmetric positive definite matrix, symmetrised; false when
// it is not positive definite.
bool InverseSpd(const Eigen::MatrixXd& m, Eigen::MatrixXd* inv);

// A residual studentised by its own covariance (any dimension d)
//   R_k = Sigma_k - rho'_k L_k J_k C J_k' L_k'
// (Sigma_k = L_k L_k' the observation covariance, J_k the observation's d
// whitened Jacobian rows, C = Information::irls): per value r_i / sqrt(R_ii)
// and the Mahalanobis norm sqrt(r' R^+ r), the directions the fit absorbed
// completely (eigenvalues of R below 1e-12 of its largest) left out. For a
// 1-D whitened residual (Sigma = 1) the norm is |r| / sqrt(1 - h_kk).
struct Studentised {
  Eigen::VectorXd normalized;
  double norm = 0.0;
};
Studentised Studentise(const Eigen::VectorXd& r, const Eigen::MatrixXd& sigma,
                       const Eigen::MatrixXd& sqrt_info, const Eigen::MatrixXd& jw_rows,
                       double weight, const Eigen::MatrixXd& irls);

// Turntable positions (3 residual values each, Sigma_k = cov[k], W_k = w[k],
// rows 3k..3k+2 of `jw`): appends their residuals `resid` (observed - model),
// studentised, and the outlier flags (norm > outlier_threshold) to `out`;
// returns chi2 = sum |W_k r_k|^2 and the per-axis sums of squares in `sum_sq`.
double StudentisePositions(const std::vector<PositionData>& positions,
                           const std::vector<Eigen::Vector3d>& resid,
                           const std::vector<Eigen::Matrix3d>& cov,
                           const std::vector<Eigen::Matrix3d>& w, const Eigen::MatrixXd& jw,
                           const Information& info, double outlier_threshold,
                           std::vector<PositionResidual>* out, Eigen::Vector3d* sum_sq);

// The fit statistics every estimator reports: chi2 and its p-value for `dof`.
// With sigma_source noise_model and no fit->noise_correlation set by the
// estimator: "diagonal".
void SetFitStatistics(int observations, long samples, int dof, const Eigen::Vector3d& sum_sq,
                      double chi2, const char* sigma_source, const Eigen::Vector3d& noise_sigma,
                      FitInfo* fit);

// The M-estimator's sandwich covariance of a robust fit (loss huber or
// cauchy on s_k = |e_k|^2 of each d-row whitened observation), A^-1 B A^-1
// with A and B in their weighted isotropic form:
//   A = a W, B = b W, W = sum_k w_k J_k' J_k, w_k = rho'_k (the IRLS weight),
//   a = sum_k (rho'_k + 2 rho''_k s_k / d) / sum_k w_k,
//   b = N / (N - p) sum_k rho'_k^2 s_k / d / sum_k w_k
// so C = b / a^2 W^-1 (N = d n rows, p columns; N / (N - p) undoes the
// shrinking of residuals by the fit). Per observation, A_k and B_k are
// sums of a_k and b_k times J_k'J_k: estimating them per observation (HC0)
// left NEES 13.6 for 12 on 32 positions (tests/honest_sigma_test.cc); the
// pooled scalars keep only the scale's noise. A gross outlier has w_k ~ 0 and
// drops out. Ceres' covariance of a robust fit is A^-1 alone (its
// loss-corrected Jacobian), which overstated sigma by 10% for cauchy
// (docs/estimators.md). Not positive definite: kUnobservable.
Expected<Eigen::MatrixXd> SandwichCovariance(const Eigen::MatrixXd& jw, int rows_per_observation,
                                             const Eigen::VectorXd& whitened_sq,
                                             const SolveOptions& loss, const std::string& source);

// The sandwich covariance of a weighted least-squares fit whose whitened
// residuals are correlated (the weights W are the observations' own
// variances, the covariance Sigma across observations is known in full, e.g.
// a noise model's flicker across positions):
//   C = H^-1 Jw' S Jw H^-1,  H = Jw' Jw,  S = W Sigma W'
// (`whitened_cov` is S, one row per row of `jw`; S = I gives H^-1). H or C
// not positive definite: kUnobservable.
Expected<Eigen::MatrixXd> CorrelatedSandwich(const Eigen::MatrixXd& jw,
                                             const Eigen::MatrixXd& whitened_cov,
                                             const std::string& source);

// A variance component of the observation noise (a per-observation
// placement or angle-setting error): Sigma_k(v) = base_k + v shape_k, v >= 0.
// `jacobian` is d(model)/d(free parameters), NOT whitened, d rows per
// observation; `residual` is observed - model at the solution for Sigma(v).
struct VarianceModel {
  std::vector<Eigen::MatrixXd> base, shape;
  Eigen::MatrixXd jacobian;
  std::vector<Eigen::VectorXd> residual;
};

struct VarianceEstimate {
  double value = 0.0;       // v, in the units of shape's inverse
  double sigma = 0.0;       // sqrt(2 / tr(P D P D)) at v: the restricted-likelihood Fisher bound
  double chi2 = 0.0;        // sum_k r_k' Sigma_k(v)^-1 r_k
  int iterations = 0;       // outer solves (EstimateVarianceComponent) or scoring steps
  bool beyond_max = false;  // EstimateVarianceComponent stopped: v > max_value
};

// REML of v for the model linearised at the solution, by Fisher scoring from
// `start` with v kept >= 0:
//   v <- v + (r'P D P r - tr(P D)) / tr(P D P D),
//   P = S - S J (J'S J)^-1 J'S,  S = Sigma(v)^-1,  D = blockdiag(shape_k).
// Exact for a linear model (the restricted likelihood depends on the data
// only through P r, the same for the residuals at any parameters); computed
// block by block, O(n p^2).
VarianceEstimate RemlVariance(const VarianceModel& m, double start);

// The outer loop around an estimator's solve: `solve(v)` re-solves the fit
// with Sigma(v) and returns the model at its solution; REML updates v; until
// v moves by less than 1e-6 of max(v, its sigma) (at most 30 solves, else
// kNotConverged). On return the fit is solved at the returned value, except
// when REML asks for v > max_value (a misfit the component's linear model
// cannot describe, e.g. a gross error): then `beyond_max`, and the fit is
// at the last v it was solved at (the caller restores its own state).
using SolveAtVariance = std::function<Expected<VarianceModel>(double v)>;
Expected<VarianceEstimate> EstimateVarianceComponent(const SolveAtVariance& solve, double start,
                                                     double max_value, const std::string& source);

// "SOURCE: the WHAT did not converge (TERMINATION): Ceres' message".
Status NotConverged(const std::string& source, const std::string& what,
                    const ceres::Solver::Summary& s);

}  // namespace abical::estimation

#endif  // ABICAL_SRC_LIB_ESTIMATION_PROBLEM_H_
