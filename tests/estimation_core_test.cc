// The estimation core (src/lib/estimation) through the fits that run on it:
// determinism (byte-identical result YAML, whatever the thread count) and one
// meaning of PositionResidual::norm in the full, thermal and gravity-norm fits;
// and the covariance's near-singularity rule (Ceres' sparse QR with the dense
// SVD's limit).
#include <cmath>
#include <vector>

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cstdlib>

#include "abical/model.h"
#include "abical/result.h"
#include "abical/simulate.h"
#include "estimation/fit.h"
#include "estimation/gravity_fit.h"
#include "estimation/problem.h"
#include "estimation/thermal.h"
#include "noise/observation_noise.h"
#include "test_schemes.h"
#include "test_support.h"
#include "util/stats.h"

namespace abical {
namespace {

// norm^2 against its leave-one-out reference: the fits are nonlinear, and
// the identity below holds to first order in the parameter change that one
// observation causes (~1e-6 relative here).
constexpr double kLeaveOneOutTolerance = 1e-3;
constexpr int kSamples = 100;

ThermalTruth ThermalTruthForTest() {
  ThermalTruth t;
  t.base = test::QuartzFlexTruth();
  t.thermal.t_ref_c = 83.75;  // the mean of the plateaus, which the fit takes as T_ref
  t.thermal.orders = {1, 1, 0, 0};
  t.thermal.terms = ThermalTermsFor(t.thermal.orders);
  for (ThermalTerm& term : t.thermal.terms) term.value = 1e-5 * (1 + Index(term.param_id) % 3);
  return t;
}

Dataset ThermalData(uint64_t seed) {
  auto scheme = ResolveScheme("eight", kOptimalTiltDeg);
  SimulationOptions so;
  so.samples_per_position = kSamples;
  so.sigma = 1e-5;
  so.seed = seed;
  return SimulateThermalDataset(ThermalTruthForTest(), *scheme, {25, 60, 100, 150}, so);
}

ThermalFitOptions ThermalOptions() {
  ThermalFitOptions o;
  o.thermal.orders = {1, 1, 0, 0};
  return o;
}

Calibration TruthWithLevel() {
  Calibration c = test::QuartzFlexTruth();
  c.Set(pid::kTiltAxisLevel, 20.0 * kArcsecToRad);
  return c;
}

using test::Grid45;

Dataset FullData(uint64_t seed) {
  SimulationOptions so;
  so.samples_per_position = kSamples;
  so.sigma = 1e-5;
  so.seed = seed;
  return SimulateDataset(TruthWithLevel(), Grid45(), so);
}

FullFitOptions FullOptions() {
  FullFitOptions o;
  o.turntable = {pid::kTiltAxisLevel};
  return o;
}

// Still intervals of a tumble through random gravity directions.
Dataset Tumble(int n, uint64_t seed) {
  const Calibration truth = [] {
    Calibration c = test::QuartzFlexTruth();
    for (ParamId id : GravityNormHeld()) c.Set(id, 0.0);
    return c;
  }();
  NormalRng rng(seed);
  const double sigma = 1e-4;
  Dataset d;
  d.source = "tumble";
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d f =
        Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal()).normalized();
    PositionData p;
    p.label = std::to_string(k + 1);
    p.count = kSamples;
    p.mean =
        TriadOutput(truth.bias.data(), truth.scale.data(), truth.mis.data(), truth.k2.data(), f);
    for (int i = 0; i < 3; ++i) p.mean[i] += sigma / std::sqrt(double(kSamples)) * rng.Normal();
    p.stddev.setConstant(sigma);
    d.positions.push_back(p);
    d.total_samples += kSamples;
  }
  return d;
}

Dataset Without(const Dataset& d, size_t k) {
  Dataset out = d;
  out.positions.erase(out.positions.begin() + static_cast<long>(k));
  out.total_samples -= d.positions[k].count;
  return out;
}

// The observation covariance of position k alone (it depends on its own
// samples only, without angle noise).
Eigen::Matrix3d CovarianceOf(const Dataset& d, size_t k, const Calibration& at) {
  Dataset one;
  one.source = d.source;
  one.positions = {d.positions[k]};
  auto noise = ComputeObservationNoise(one, at, NoiseOptions{});
  EXPECT_TRUE(noise.ok());
  return noise->cov[0];
}

// ---------------------------------------------------------------- determinism

// Bit-identical except Ceres' estimated covariance (see below): 1e-12 relative.
void ExpectSameThermalFit(const CalibrationResult& a, const CalibrationResult& b) {
  EXPECT_EQ(a.calibration.ToArray(), b.calibration.ToArray());
  for (size_t j = 0; j < a.thermal.terms.size(); ++j)
    EXPECT_EQ(a.thermal.terms[j].value, b.thermal.terms[j].value);
  EXPECT_EQ(a.fit.chi2, b.fit.chi2);
  EXPECT_EQ(a.solver.final_cost, b.solver.final_cost);
  EXPECT_EQ(a.solver.iterations, b.solver.iterations);
  EXPECT_TRUE(a.thermal.cov_predicted == b.thermal.cov_predicted);
  for (size_t k = 0; k < a.residuals.size(); ++k) {
    EXPECT_EQ(a.residuals[k].norm, b.residuals[k].norm);
    EXPECT_TRUE(a.residuals[k].residual == b.residuals[k].residual);
  }
  const Eigen::MatrixXd& ea = a.thermal.cov_estimated;
  EXPECT_LE((ea - b.thermal.cov_estimated).cwiseAbs().maxCoeff(), 1e-12 * ea.cwiseAbs().maxCoeff());
}

// Two processes, same input: byte-identical result files.
TEST(EstimationCoreDeterminism, ThermalFitIsByteIdenticalAcrossRuns) {
  test::TempDir dir;
  auto scheme = ResolveScheme("eight", kOptimalTiltDeg);
  SimulationOptions so;
  so.samples_per_position = kSamples;
  so.sigma = 1e-5;
  so.seed = 3;
  test::WriteText(dir.File("thermal.csv"),
                  SimulateThermalCsv(ThermalTruthForTest(), *scheme, {25, 60, 100, 150}, so));
  test::WriteText(dir.File("c.yaml"), "abical_config: 1\n");
  std::string yaml[2];
  // The result records the time (fixed by SOURCE_DATE_EPOCH) and the command
  // line (the same output path each time).
  setenv("SOURCE_DATE_EPOCH", "1765000000", 1);
  for (int run = 0; run < 2; ++run) {
    const std::string out = dir.File("r.yaml");
    const test::CliRun r =
        test::RunCli("calibrate '" + dir.File("c.yaml") + "' '" + dir.File("thermal.csv") +
                     "' --thermal bias:1,scale:1 -o '" + out + "'");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    yaml[run] = test::ReadText(out);
  }
  unsetenv("SOURCE_DATE_EPOCH");
  EXPECT_FALSE(yaml[0].empty());
  EXPECT_EQ(yaml[0], yaml[1]);
}

// In one process, whatever num_threads says: the solve and everything
// computed from it are bit-identical. Ceres' dense-SVD covariance of this
// 18-column problem was seen to vary in its last bit (1e-16 relative)
// between consecutive calls in one process (alternating, so with the heap
// addresses: not threads, and not across processes, above): compared to
// 1e-12 relative.
TEST(EstimationCoreDeterminism, ThermalFitDoesNotDependOnTheThreadCount) {
  const Dataset d = ThermalData(3);
  ThermalFitOptions o = ThermalOptions();
  auto a = FitThermal(d, o);
  ASSERT_TRUE(a.ok()) << a.status().message();
  for (int threads : {1, 4}) {
    o.base.num_threads = threads;
    auto b = FitThermal(d, o);
    ASSERT_TRUE(b.ok()) << b.status().message();
    ExpectSameThermalFit(*a, *b);
  }
}

TEST(EstimationCoreDeterminism, ThermalCauchyFitDoesNotDependOnTheThreadCount) {
  const Dataset d = ThermalData(4);
  ThermalFitOptions o = ThermalOptions();
  o.base.robust.loss = "cauchy";
  auto a = FitThermal(d, o);
  ASSERT_TRUE(a.ok()) << a.status().message();
  o.base.num_threads = 3;
  auto b = FitThermal(d, o);
  ASSERT_TRUE(b.ok()) << b.status().message();
  ExpectSameThermalFit(*a, *b);
}

TEST(EstimationCoreDeterminism, GravityNormFitIsByteIdenticalAcrossRuns) {
  const Dataset d = Tumble(24, 11);
  for (const char* loss : {"none", "cauchy"}) {
    GravityFitOptions o;
    o.robust.loss = loss;
    auto a = FitGravityNorm(d, o);
    ASSERT_TRUE(a.ok()) << loss << ": " << a.status().message();
    auto b = FitGravityNorm(d, o);
    ASSERT_TRUE(b.ok()) << loss << ": " << b.status().message();
    EXPECT_EQ(ResultToYaml(*a), ResultToYaml(*b)) << loss;
  }
}

TEST(EstimationCoreDeterminism, FullFitIsByteIdenticalAcrossThreadCounts) {
  const Dataset d = FullData(5);
  FullFitOptions o = FullOptions();
  auto a = FitFull(d, o);
  ASSERT_TRUE(a.ok()) << a.status().message();
  o.num_threads = 4;
  auto b = FitFull(d, o);
  ASSERT_TRUE(b.ok()) << b.status().message();
  EXPECT_EQ(ResultToYaml(*a), ResultToYaml(*b));
}

// ------------------------------------------------------- one meaning of norm
//
// `norm` is the Mahalanobis norm of the residual by its own covariance, the
// observation's less the fit's share: sqrt(e_k' (I - H_kk)^-1 e_k) for the
// whitened residual e_k and hat-matrix block H_kk. (I - H_kk)^-1 e_k is the
// whitened residual of observation k under the fit WITHOUT it (leave one
// out), so norm^2 = r_k' Sigma_k^-1 r_(k): a reference from two public fits,
// for any residual dimension.

void ExpectLeaveOneOut(double norm, double reference, const std::string& what) {
  EXPECT_NEAR(norm * norm, reference, kLeaveOneOutTolerance * std::max(1.0, reference)) << what;
}

TEST(EstimationCoreResidualNorm, FullFitNormIsTheMahalanobisNorm) {
  const Dataset d = FullData(7);
  auto all = FitFull(d, FullOptions());
  ASSERT_TRUE(all.ok()) << all.status().message();
  for (size_t k : {0u, 5u, 17u, 31u}) {
    auto loo = FitFull(Without(d, k), FullOptions());
    ASSERT_TRUE(loo.ok()) << loo.status().message();
    const PositionData& p = d.positions[k];
    const Eigen::Vector3d r = p.mean - PredictOutput(all->calibration, p.tilt_deg, p.rotary_deg);
    const Eigen::Vector3d r_loo =
        p.mean - PredictOutput(loo->calibration, p.tilt_deg, p.rotary_deg);
    const Eigen::Matrix3d cov = CovarianceOf(d, k, all->calibration);
    EXPECT_NEAR((r - all->residuals[k].residual).norm(), 0.0, 1e-12);
    ExpectLeaveOneOut(all->residuals[k].norm, r.dot(cov.ldlt().solve(r_loo)),
                      "full, position " + std::to_string(k));
  }
}

TEST(EstimationCoreResidualNorm, ThermalFitNormIsTheMahalanobisNorm) {
  const Dataset d = ThermalData(8);
  auto all = FitThermal(d, ThermalOptions());
  ASSERT_TRUE(all.ok()) << all.status().message();
  for (size_t k : {0u, 9u, 22u}) {
    auto loo = FitThermal(Without(d, k), ThermalOptions());
    ASSERT_TRUE(loo.ok()) << loo.status().message();
    const PositionData& p = d.positions[k];
    auto model = [&](const CalibrationResult& r) {
      return PredictOutput(r.thermal.At(r.calibration, p.temp_mean_c), p.tilt_deg, p.rotary_deg);
    };
    const Eigen::Vector3d r = p.mean - model(*all);
    const Eigen::Vector3d r_loo = p.mean - model(*loo);
    const Eigen::Matrix3d cov = CovarianceOf(d, k, all->calibration);
    ExpectLeaveOneOut(all->residuals[k].norm, r.dot(cov.ldlt().solve(r_loo)),
                      "thermal, position " + std::to_string(k));
  }
}

// For the 1-D gravity residual e_k = (|f_k| - g) / sigma_k the same norm is
// |e_k| / sqrt(1 - h_kk), and e_k e_(k) = e_k^2 / (1 - h_kk).
TEST(EstimationCoreResidualNorm, GravityNormFitNormIsTheMahalanobisNorm) {
  const Dataset d = Tumble(30, 21);
  GravityFitOptions o;
  auto all = FitGravityNorm(d, o);
  ASSERT_TRUE(all.ok()) << all.status().message();
  const Eigen::Matrix3d k_inv = KFromCalibration(all->calibration).inverse();
  for (size_t k : {0u, 7u, 29u}) {
    auto loo = FitGravityNorm(Without(d, k), o);
    ASSERT_TRUE(loo.ok()) << loo.status().message();
    const Eigen::Vector3d& v = d.positions[k].mean;
    const Eigen::Vector3d f = CorrectReading(all->calibration, v);
    const Eigen::Vector3d n = f.normalized();
    const Eigen::Matrix3d cov = CovarianceOf(d, k, all->calibration);
    const double sigma = std::sqrt(n.dot(k_inv * cov * k_inv.transpose() * n));
    const double e = (f.norm() - 1.0) / sigma;
    const double e_loo = (CorrectReading(loo->calibration, v).norm() - 1.0) / sigma;
    ExpectLeaveOneOut(all->residuals[k].norm, e * e_loo, "gravity, interval " + std::to_string(k));
  }
}

// ------------------------------------------------- covariance near-singularity

// r_i = x0 + (1 + eps t_i) x1 - y_i, t_i = +-1: J'J = [[n, n], [n, n (1 + eps^2)]]
// has lambda_min / lambda_max = eps^2 / 4 (to O(eps^2) relative), and the
// inverse (n eps^2)^-1 [[1 + eps^2, -1], [-1, 1]].
class NearlyCollinearCost final : public ceres::SizedCostFunction<1, 2> {
 public:
  NearlyCollinearCost(double slope, double y) : slope_(slope), y_(y) {}
  bool Evaluate(double const* const* x, double* r, double** jac) const override {
    r[0] = x[0][0] + slope_ * x[0][1] - y_;
    if (jac != nullptr && jac[0] != nullptr) {
      jac[0][0] = 1.0;
      jac[0][1] = slope_;
    }
    return true;
  }

 private:
  const double slope_, y_;
};

Expected<Eigen::MatrixXd> CollinearCovariance(double eps, int n) {
  double x[2] = {0.5, -0.25};  // the truth, and the start: every residual exactly 0
  estimation::Layout layout;
  layout.blocks.push_back({x, 2, {}});
  layout.free = {{0, 0}, {0, 1}};
  auto slope = [eps](int k) { return 1.0 + eps * (k % 2 == 0 ? 1.0 : -1.0); };
  const double x0 = x[0], x1 = x[1];
  estimation::Problem problem(
      "collinear", "test fit", layout, n,
      [&](int k) { return new NearlyCollinearCost(slope(k), x0 + slope(k) * x1); },
      estimation::SolveOptions{});
  if (Status s = problem.SolveFromStart(); !s.ok()) return s;
  return problem.Covariance();
}

// Ceres' DENSE_SVD refused sigma_min / sigma_max < 1e-7 (lambda ratio 1e-14);
// the sparse QR alone would not (its R is far from exactly singular at these
// eps): the core applies the same limit on the covariance's eigenvalues.
TEST(EstimationCoreCovariance, RefusesWhereTheDenseSvdRefusedAndMatchesTheInverseElsewhere) {
  const int n = 8;
  for (double eps : {1e-8, 1e-7}) {  // lambda ratio 2.5e-17, 2.5e-15
    auto c = CollinearCovariance(eps, n);
    ASSERT_FALSE(c.ok()) << "eps " << eps;
    EXPECT_EQ(c.status().code(), StatusCode::kUnobservable);
    EXPECT_NE(c.status().message().find("could not compute the test covariance"), std::string::npos)
        << c.status().message();
  }
  for (double eps : {1e-6, 1e-3, 0.5}) {  // lambda ratio 2.5e-13 and above
    auto c = CollinearCovariance(eps, n);
    ASSERT_TRUE(c.ok()) << "eps " << eps << ": " << c.status().message();
    const double f = 1.0 / (n * eps * eps);
    Eigen::Matrix2d expected;
    expected << f * (1.0 + eps * eps), -f, -f, f;
    // QR's accuracy: ~cond(J) * 1e-16 relative, cond(J) = 2 / eps.
    const double tol = std::max(1e-12, 1e-14 / eps);
    EXPECT_LE(((*c) - expected).cwiseAbs().maxCoeff(), tol * expected.cwiseAbs().maxCoeff())
        << "eps " << eps << "\n"
        << *c;
  }
}

}  // namespace
}  // namespace abical
