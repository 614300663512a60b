// Design analysis: the information matrix of a set of positions.
//
// For the paper's linear model with equal noise on every axis,
// M = I3 (x) sum_k h_k h_k^T with h_k = (f_k, 1), so |M| = |sum h h^T|^3.
// Over unit vectors f, |sum h h^T| <= N^4 / 27 (sum f = 0, sum f f^T = N/3 I),
// reached by the eight scheme at theta1 = atan(1/sqrt 2) and by the twelve.
#ifndef ABICAL_DESIGN_H_
#define ABICAL_DESIGN_H_

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "abical/model.h"
#include "abical/scheme.h"
#include "abical/status.h"

namespace abical {

// |sum_k h_k h_k^T| (4 x 4) for the ideal table.
double LinearInfoDet4(const std::vector<Position>& positions);
// |M| of the 12-parameter linear model, unit noise: LinearInfoDet4^3.
double LinearInfoDet12(const std::vector<Position>& positions);
// The bound N^4 / 27 on LinearInfoDet4 for N positions.
double LinearInfoDet4Bound(int num_positions);
// (|M| / |M|_best)^(1/12): 1 for a D-optimal design.
double LinearDEfficiency(const std::vector<Position>& positions);

struct TiltSweepRow {
  double tilt_deg;
  double det12;  // |M| of the eight scheme at this theta1
  double d_efficiency;
};
// Finite, FROM <= TO within +-limits::kMaxSweepAbsDeg, STEP > 0, at most
// limits::kMaxSweepPoints rows; the message names FROM, TO or STEP.
Status CheckTiltSweep(double from_deg, double to_deg, double step_deg);
// The rows from FROM to TO; none when CheckTiltSweep refuses the sweep.
std::vector<TiltSweepRow> SweepEightTilt(double from_deg, double to_deg, double step_deg);
// The theta1 in [0, 90] maximising |M| of the eight scheme, by golden-section
// search to 1e-10 deg.
double OptimalEightTiltDeg();

// ---------------------------------------------------------------------------
// Analysis of a design under the full model of docs/model.md, linearised at the
// nominal sensor (scale = nominal_scale, everything else 0).
//
//   M = sum_k J_k^T Sigma_k^-1 J_k      over the free parameters (file units)
//   cov(p_hat) = M^-1
// with J_k = dv/dp of the one model (jacobian.h) and Sigma_k the planned
// observation noise (noise.h: sigma^2/samples plus angle-setting noise).
//
// Criteria are taken in relative units (bias and k2 divided by the nominal
// scale, i.e. in g; scale as a fraction; angles in rad) so that they do not
// depend on the output unit:
//   D = |M_r|^(1/p),  A = trace(M_r^-1),  E = lambda_min(M_r).
// D-efficiency = (|M| / |M_ref|)^(1/p) for the same number of positions: for
// the 12-parameter model M_ref is the bound N^4/27 above (white noise, so an
// upper bound when angle noise is on); for other models there is no closed
// form and the reference is the best design the optimiser (design_optimize.h)
// finds, passed in by the caller.

// Which parameters are free and how noisy a position mean is.
struct DesignModel {
  std::vector<ParamId> turntable;   // turntable errors estimated (model.h ids)
  bool nonlinearity = false;        // estimate k2_x, k2_y, k2_z
  bool drift = false;               // estimate bias_x_dt.. (positions timed: design_drift.h)
  double sigma = 1e-5;              // per-sample output noise, output units
  int samples = 100;                // samples averaged at each position
  double angle_sigma_arcsec = 0.0;  // table angle-setting error per position, 1 sigma
  double nominal_scale = 1.0;       // output units per g: linearisation point, people's units

  std::vector<ParamId> FreeParams() const;  // canonical order
  // The errors the model does not estimate (turntable errors held at 0, k2
  // left out): the columns of the alias analysis.
  std::vector<ParamId> UnmodelledErrors() const;
  bool IsLinear12() const { return turntable.empty() && !nonlinearity && !drift; }
  Status Validate() const;
};

// Parameters in people's units: bias and k2 in ug (ug/g^2), scale in ppm of
// the nominal scale, angles in arcsec. Multiply a file-unit value by this.
double PeopleFactor(ParamId id, double nominal_scale);
const char* PeopleUnit(ParamId id);  // "ug", "ppm", "ug/g^2", "arcsec"

struct ParamSigma {
  ParamId id = ParamId::kBiasX;
  bool estimable = false;  // false: the positions cannot separate it (sigma is inf)
  double sigma = 0.0;      // file units
  double sigma_people = 0.0;
};

// The bias an unmodelled error puts into the estimated parameters, per unit
// of that error, and what it leaves in the residuals:
//   A = (J^T W J)^-1 J^T W J_u,   r = J_u - J A
struct AliasColumn {
  ParamId error_id = ParamId::kTiltZero;  // tilt_zero, ..., k2_x, ...
  double unit_file = 0.0;            // the unit of error used: 1 arcsec or 1 ug/g^2, file units
  std::vector<double> bias_people;   // per free parameter (order of `free`), people's units
  double residual_rms_people = 0.0;  // RMS of r over the 3N readings, ug
  double residual_max_people = 0.0;  // max |r|, ug
  double residual_chi = 0.0;         // |W^1/2 r|: how many sigma the error shows in the fit
};

struct DesignAnalysis {
  std::vector<ParamId> free;  // canonical order
  int num_positions = 0;
  int num_measurements = 0;  // 3 N
  int rank = 0;
  // Of M scaled to unit diagonal (= the normalised Jacobian's, squared); inf if singular.
  double condition_number = 0.0;
  std::vector<std::string> unobservable;  // null directions, in parameter names
  std::vector<ParamSigma> sigma;          // order of `free`
  double log10_det = 0.0;                 // log10 |M|, file units (-inf if singular)
  double d_criterion = 0.0;               // |M_r|^(1/p)
  double a_criterion = 0.0;               // trace(M_r^-1) (inf if singular)
  double e_criterion = 0.0;               // lambda_min(M_r)
  double d_efficiency = 0.0;              // NaN when no reference is known
  std::string d_reference;                // "bound N^4/27", "optimiser", or ""
  std::vector<AliasColumn> alias;         // one per UnmodelledErrors(); empty if rank-deficient
  bool FullRank() const { return rank == static_cast<int>(free.size()); }
};

// The information matrix over model.FreeParams() (file units).
Eigen::MatrixXd DesignInformation(const std::vector<Position>& positions, const DesignModel& model);
// The contribution J_k^T Sigma_k^-1 J_k of one position (file units).
Eigen::MatrixXd PositionInformation(const Position& position, const DesignModel& model);
// log |M| in file units of the 12-parameter model's best N-position design.
double LinearBestLogDet(int num_positions, const DesignModel& model);

// `reference_log_det`: log |M| (natural log, file units) of the best known
// design of as many positions for this model; ignored for the 12-parameter
// model (the bound is used).
Expected<DesignAnalysis> AnalyzeDesign(const std::vector<Position>& positions,
                                       const DesignModel& model,
                                       std::optional<double> reference_log_det = std::nullopt);

// For people and for files.
std::string FormatDesignAnalysis(const DesignAnalysis& a, const DesignModel& model);
// YAML lines (indented by `indent` spaces) with the keys of docs/design.md's
// "Design analysis" section: rank, condition_number, d_efficiency, ...
std::string DesignAnalysisYaml(const DesignAnalysis& a, const DesignModel& model, int indent);

}  // namespace abical

#endif  // ABICAL_DESIGN_H_
