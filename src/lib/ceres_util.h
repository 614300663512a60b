// Private to the library: the Ceres set-up every estimator shares (the
// turntable fit, the gravity-norm fit, the thermal fit), written once. Not
// installed; Ceres stays out of the public headers.
#ifndef ABICAL_SRC_LIB_CERES_UTIL_H_
#define ABICAL_SRC_LIB_CERES_UTIL_H_

#include <memory>
#include <string>
#include <vector>

#include <ceres/ceres.h>

#include "abical/model.h"
#include "abical/result.h"
#include "abical/status.h"

namespace abical::ceres_util {

// none | huber | cauchy with its scale in sigma units of the whitened
// residual; nullptr for none.
std::unique_ptr<ceres::LossFunction> MakeLoss(const std::string& loss, double scale);

// Levenberg-Marquardt to tight tolerances (the fits must reproduce the
// linear solution to ~1e-12 where the models coincide; the problems are
// small, so the last iterations are cheap), silent, on ONE thread: Ceres sums
// the cost over threads in no fixed order, which changes the last digits and
// can change a step, and results must be byte-identical across runs.
ceres::Solver::Options TightOptions(ceres::LinearSolverType linear_solver, int max_iterations);

// Holds every parameter of `block` (stored at `data`) that is not in `free`:
// a constant block when none is free, else a SubsetManifold. Held parameters
// are never special cases in a residual.
void HoldAllBut(ceres::Problem* problem, Block block, double* data,
                const std::vector<int>& free);

// Ceres' covariance (dense SVD, one thread) of the parameters `free`, in
// that order, over the blocks of `cal` that `problem` holds and varies.
Status CovarianceOfFree(ceres::Problem* problem, const std::vector<int>& free,
                        Calibration* cal, Eigen::MatrixXd* out);

// Termination, message, iterations and costs of one solve.
SolverInfo SolverInfoFrom(const ceres::Solver::Summary& s);

// "SOURCE: the WHAT did not converge (TERMINATION): Ceres' message".
Status NotConverged(const std::string& source, const std::string& what,
                    const ceres::Solver::Summary& s);

}  // namespace abical::ceres_util

#endif  // ABICAL_SRC_LIB_CERES_UTIL_H_
