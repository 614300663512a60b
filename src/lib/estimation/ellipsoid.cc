// The gravity-norm fit's start and its rank check: the closed-form ellipsoid
// through the still readings, and the refusal of orientations that cannot separate.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "abical/model.h"
#include "estimation/gravity_fit.h"
#include "model/observability.h"

namespace abical {
namespace {

// Quadric fits whose second-smallest singular value is below this fraction
// of the largest have a second quadric through the readings: the ellipsoid
// is not determined (readings on one plane or conic, e.g. turns about one axis).
constexpr double kQuadricDegenerateTolerance = 1e-9;

std::string Fixed(double v, int decimals) {
  char b[48];
  std::snprintf(b, sizeof(b), "%.*f", decimals, v);
  return b;
}

// "the 18 gravity directions lie within 31.2 deg of (0.02, 0.99, 0.11)".
std::string DescribeSpread(const Dataset& data, const Calibration& c) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> dirs;
  for (const auto& p : data.positions) {
    dirs.push_back(CorrectReading(c, p.mean).normalized());
    sum += dirs.back();
  }
  const std::string count = std::to_string(dirs.size()) + " gravity directions";
  if (sum.norm() < 1e-6 * static_cast<double>(dirs.size())) return "the " + count;
  const Eigen::Vector3d axis = sum.normalized();
  double max_deg = 0.0;
  for (const auto& d : dirs)
    max_deg = std::max(max_deg, std::acos(std::clamp(d.dot(axis), -1.0, 1.0)) / kDegToRad);
  return "the " + count + " lie within " + Fixed(max_deg, 1) + " deg of (" + Fixed(axis.x(), 2) +
         ", " + Fixed(axis.y(), 2) + ", " + Fixed(axis.z(), 2) + ") in the body frame";
}

}  // namespace

Expected<Calibration> EllipsoidFit(const std::vector<Eigen::Vector3d>& readings,
                                   double gravity_norm_g, const std::string& source) {
  const int n = static_cast<int>(readings.size());
  if (n < kGravityMinIntervals) {
    return Unobservable(source + ": " + std::to_string(n) +
                        " still orientations; the ellipsoid needs at least " +
                        std::to_string(kGravityMinIntervals));
  }
  // Centre and scale the readings (raw counts reach 1e4: their squares would
  // swamp the linear terms).
  Eigen::Vector3d c0 = Eigen::Vector3d::Zero();
  for (const auto& v : readings) c0 += v;
  c0 /= n;
  double s0 = 0.0;
  for (const auto& v : readings) s0 = std::max(s0, (v - c0).cwiseAbs().maxCoeff());
  if (!(s0 > 0.0)) return Unobservable(source + ": every still interval reads the same");
  // w^T A w + 2 p^T w + c = 0, coefficients up to scale: the smallest right
  // singular vector.
  Eigen::MatrixXd d(n, 10);
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d w = (readings[k] - c0) / s0;
    d.row(k) << w.x() * w.x(), w.y() * w.y(), w.z() * w.z(), 2 * w.x() * w.y(), 2 * w.x() * w.z(),
        2 * w.y() * w.z(), 2 * w.x(), 2 * w.y(), 2 * w.z(), 1.0;
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(d, Eigen::ComputeFullV);
  const Eigen::VectorXd sv = svd.singularValues();
  if (sv[8] <= kQuadricDegenerateTolerance * sv[0]) {
    return Unobservable(source +
                        ": the still readings lie on more than one quadric (one "
                        "plane or conic: turns about a single axis?); the ellipsoid "
                        "is not determined");
  }
  const Eigen::VectorXd a = svd.matrixV().col(9);
  Eigen::Matrix3d A;
  A << a[0], a[3], a[4], a[3], a[1], a[5], a[4], a[5], a[2];
  const Eigen::Vector3d p(a[6], a[7], a[8]);
  Eigen::FullPivLU<Eigen::Matrix3d> lu(A);
  if (!lu.isInvertible()) {
    return Unobservable(source +
                        ": the quadric through the still readings has no centre: "
                        "not an ellipsoid");
  }
  const Eigen::Vector3d bw = -lu.solve(p);
  const double rho = bw.dot(A * bw) - a[9];
  const Eigen::Matrix3d m = rho != 0.0 ? Eigen::Matrix3d(A / rho) : Eigen::Matrix3d::Zero();
  // (w - bw)^T m (w - bw) = 1: an ellipsoid when m is positive definite.
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(m);
  if (eig.eigenvalues().minCoeff() <= 0.0) {
    return Unobservable(source +
                        ": the quadric through the still readings is not an "
                        "ellipsoid (orientations too few or too close together)");
  }
  // In v: (v - b)^T (m / s0^2) (v - b) = 1 = |f|^2 / g^2 with |f|^2 =
  // (v - b)^T K^-T K^-1 (v - b), so K K^T = s0^2 g^2 m^-1: K is its Cholesky
  // factor (lower triangular: the gauge of the header).
  const Eigen::Matrix3d kkt = (s0 * s0 * gravity_norm_g * gravity_norm_g) * m.inverse();
  Eigen::LLT<Eigen::Matrix3d> llt(kkt);
  if (llt.info() != Eigen::Success) {
    return Unobservable(source + ": the ellipsoid through the still readings is degenerate");
  }
  const Eigen::Matrix3d k = llt.matrixL();
  Calibration cal;
  if (!CalibrationFromK(k, c0 + s0 * bw, &cal)) {
    return Unobservable(source + ": the ellipsoid fit gave a singular scale matrix");
  }
  return cal;
}

Status CheckNormRank(const Dataset& data, const Eigen::MatrixXd& jw, const Calibration& cal) {
  const RankAnalysis ra = AnalyzeRank(jw, GravityNormEstimated(), kGravityRankTolerance);
  if (ra.FullRank()) return Status::Ok();
  std::string weak;
  for (const auto& nd : ra.null_directions)
    weak += (weak.empty() ? "" : "; ") + DescribeDirection(nd);
  const Eigen::VectorXd& sv = ra.singular_values;
  const double cond = sv.minCoeff() > 0.0 ? sv.maxCoeff() / sv.minCoeff() : INFINITY;
  return Unobservable(data.source + ": " + DescribeSpread(data, cal) + ": they cannot separate " +
                      weak + " (normalised condition number " + Fixed(cond, 0) + ", limit " +
                      Fixed(1.0 / kGravityRankTolerance, 0) +
                      "); tumble the unit so that each axis points up and down");
}

}  // namespace abical
