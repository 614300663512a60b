/// \file
/// Design analysis: the information matrix of a set of positions.
///
/// For the paper's linear model with equal noise on every axis,
/// M = I3 (x) sum_k h_k h_k^T with h_k = (f_k, 1), so |M| = |sum h h^T|^3.
/// Over unit vectors f, |sum h h^T| <= N^4 / 27 (sum f = 0, sum f f^T = N/3 I),
/// reached by the eight scheme at theta1 = atan(1/sqrt 2) and by the twelve.
#ifndef ABICAL_DESIGN_H_
#define ABICAL_DESIGN_H_

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "abical/model.h"
#include "abical/noise.h"
#include "abical/status.h"

namespace abical {

/// |sum_k h_k h_k^T| (4 x 4) for the ideal table.
double LinearInfoDet4(const std::vector<Position>& positions);
/// |M| of the 12-parameter linear model, unit noise: LinearInfoDet4^3.
double LinearInfoDet12(const std::vector<Position>& positions);
/// The bound N^4 / 27 on LinearInfoDet4 for N positions.
double LinearInfoDet4Bound(int num_positions);
/// (|M| / |M|_best)^(1/12): 1 for a D-optimal design.
double LinearDEfficiency(const std::vector<Position>& positions);

/// One row of a tilt sweep of the eight scheme (SweepEightTilt).
struct TiltSweepRow {
  double tilt_deg;      ///< theta1, deg
  double det12;         ///< |M| of the eight scheme at this theta1
  double d_efficiency;  ///< LinearDEfficiency of the eight scheme at this theta1
};
/// Finite, FROM <= TO within +-limits::kMaxSweepAbsDeg, STEP > 0, at most
/// limits::kMaxSweepPoints rows; the message names FROM, TO or STEP.
Status CheckTiltSweep(double from_deg, double to_deg, double step_deg);
/// The rows from FROM to TO; none when CheckTiltSweep refuses the sweep.
std::vector<TiltSweepRow> SweepEightTilt(double from_deg, double to_deg, double step_deg);
/// The theta1 in [0, 90] maximising |M| of the eight scheme, by golden-section
/// search to 1e-10 deg.
double OptimalEightTiltDeg();

/// \file
/// \details Analysis of a design under the full model of docs/model.md, linearised at the
/// nominal sensor (scale = nominal_scale, everything else 0).
///
/// \verbatim
///   M = sum_k J_k^T Sigma_k^-1 J_k      over the free parameters (file units)
///   cov(p_hat) = M^-1
/// \endverbatim
/// with J_k = dv/dp of the one model (model.h) and Sigma_k the planned
/// observation noise (noise.h: sigma^2/samples plus angle-setting noise).
///
/// Criteria are taken in relative units (bias and k2 divided by the nominal
/// scale, i.e. in g; scale as a fraction; angles in rad) so that they do not
/// depend on the output unit:
/// \verbatim
///   D = |M_r|^(1/p),  A = trace(M_r^-1),  E = lambda_min(M_r).
/// \endverbatim
/// D-efficiency = (|M| / |M_ref|)^(1/p) for the same number of positions: for
/// the 12-parameter model M_ref is the bound N^4/27 above (white noise, so an
/// upper bound when angle noise is on); for other models there is no closed
/// form and the reference is the best design the optimiser (OptimizeDesign, below)
/// finds, passed in by the caller.

/// Which parameters are free and how noisy a position mean is.
struct DesignModel {
  /// Turntable errors estimated (model.h ids). Default empty (none).
  std::vector<ParamId> turntable;
  /// Estimate k2_x, k2_y, k2_z. Default false.
  bool nonlinearity = false;
  /// Estimate the bias drift rates bias_x_dt.. (the positions need their
  /// times: TimedPositions). Default false.
  bool drift = false;
  /// Per-sample output noise, output units; > 0. Default 1e-5 (output units).
  double sigma = 1e-5;
  /// Samples averaged at each position; >= 1. Default 100.
  int samples = 100;
  /// The table's angle-setting error per position, arcsec, 1 sigma; >= 0.
  /// Default 0.
  double angle_sigma_arcsec = 0.0;
  /// Output units per g: the linearisation point, and the people's units; > 0.
  /// Default 1.
  double nominal_scale = 1.0;

  std::vector<ParamId> FreeParams() const;  ///< canonical order
  /// The errors the model does not estimate (turntable errors held at 0, k2
  /// left out): the columns of the alias analysis.
  std::vector<ParamId> UnmodelledErrors() const;
  /// The paper's 12-parameter linear model (no turntable, k2 or drift terms).
  bool IsLinear12() const { return turntable.empty() && !nonlinearity && !drift; }
  /// sigma > 0, samples >= 1, angle_sigma_arcsec >= 0, nominal_scale > 0, all
  /// finite; `turntable` holds turntable errors only.
  Status Validate() const;
};

/// Parameters in people's units: bias and k2 in ug (ug/g^2), scale in ppm of
/// the nominal scale, angles in arcsec. Multiply a file-unit value by this.
double PeopleFactor(ParamId id, double nominal_scale);
const char* PeopleUnit(ParamId id);  ///< "ug", "ppm", "ug/g^2", "arcsec"

/// The predicted sigma of one free parameter.
struct ParamSigma {
  ParamId id = ParamId::kBiasX;  ///< the parameter
  bool estimable = false;        ///< false: the positions cannot separate it (sigma is inf)
  double sigma = 0.0;            ///< file units
  double sigma_people = 0.0;     ///< the same in people's units (PeopleUnit)
};

/// The bias an unmodelled error puts into the estimated parameters, per unit
/// of that error, and what it leaves in the residuals:
/// \verbatim
///   A = (J^T W J)^-1 J^T W J_u,   r = J_u - J A
/// \endverbatim
struct AliasColumn {
  ParamId error_id = ParamId::kTiltZero;  ///< tilt_zero, ..., k2_x, ...
  double unit_file = 0.0;            ///< the unit of error used: 1 arcsec or 1 ug/g^2, file units
  std::vector<double> bias_people;   ///< per free parameter (order of `free`), people's units
  double residual_rms_people = 0.0;  ///< RMS of r over the 3N readings, ug
  double residual_max_people = 0.0;  ///< max |r|, ug
  double residual_chi = 0.0;         ///< |W^1/2 r|: how many sigma the error shows in the fit
};

/// What a set of positions can estimate under a DesignModel, and how well (AnalyzeDesign).
struct DesignAnalysis {
  std::vector<ParamId> free;  ///< canonical order
  int num_positions = 0;      ///< N
  int num_measurements = 0;   ///< 3 N
  int rank = 0;               ///< the rank of M
  /// Of M scaled to unit diagonal (= the normalised Jacobian's, squared); inf if singular.
  double condition_number = 0.0;
  std::vector<std::string> unobservable;  ///< null directions, in parameter names
  std::vector<ParamSigma> sigma;          ///< order of `free`
  double log10_det = 0.0;                 ///< log10 |M|, file units (-inf if singular)
  double d_criterion = 0.0;               ///< |M_r|^(1/p)
  double a_criterion = 0.0;               ///< trace(M_r^-1) (inf if singular)
  double e_criterion = 0.0;               ///< lambda_min(M_r)
  double d_efficiency = 0.0;              ///< NaN when no reference is known
  std::string d_reference;                ///< "bound N^4/27", "optimiser", or ""
  std::vector<AliasColumn> alias;         ///< one per UnmodelledErrors(); empty if rank-deficient
  /// Every free parameter can be estimated (rank = free parameters).
  bool FullRank() const { return rank == static_cast<int>(free.size()); }
};

/// The information matrix over model.FreeParams() (file units).
Eigen::MatrixXd DesignInformation(const std::vector<Position>& positions, const DesignModel& model);
/// The contribution J_k^T Sigma_k^-1 J_k of one position (file units).
Eigen::MatrixXd PositionInformation(const Position& position, const DesignModel& model);
/// log |M| in file units of the 12-parameter model's best N-position design.
double LinearBestLogDet(int num_positions, const DesignModel& model);

/// `reference_log_det`: log |M| (natural log, file units) of the best known
/// design of as many positions for this model; ignored for the 12-parameter
/// model (the bound is used).
Expected<DesignAnalysis> AnalyzeDesign(const std::vector<Position>& positions,
                                       const DesignModel& model,
                                       std::optional<double> reference_log_det = std::nullopt);

/// For people and for files.
std::string FormatDesignAnalysis(const DesignAnalysis& a, const DesignModel& model);
/// YAML lines (indented by `indent` spaces) with the keys of docs/design.md's
/// "Design analysis" section: rank, condition_number, d_efficiency, ...
std::string DesignAnalysisYaml(const DesignAnalysis& a, const DesignModel& model, int indent);

}  // namespace abical

// =============================================================================
/// \file
/// \details The time order of a design and a linear bias drift (docs/design.md, "Position
/// order and a linear bias drift").
///
/// A run visits its positions in order; a bias that drifts linearly in time,
/// bias_i(t) = bias_i + bias_i_dt (t - t_ref), puts bias_i_dt dt_k into the
/// mean of position k. A fit that does not estimate the drift takes it into
/// its parameters as
/// \verbatim
///   A = (J^T W J)^-1 J^T W J_d,   J_d = dv / d(bias_x_dt, bias_y_dt, bias_z_dt)
/// \endverbatim
/// (the same alias as the turntable errors' in design.h), where row k of J_d
/// is dt_k on the diagonal. J and W do not depend on the order, J_d does: an
/// order whose times are orthogonal (in W) to every column of J has A = 0.
// =============================================================================
namespace abical {

/// How long a run takes: the table holds each position for dwell_s and takes
/// move_s to go from one position to the next (the same definition as the
/// dwell design's --move-s).
struct RunTiming {
  double dwell_s = 0.0;     ///< the hold at each position, s; > 0 (default 0: must be set)
  double move_s = 0.0;      ///< the move between positions, s; >= 0. Default 0
  Status Validate() const;  ///< dwell_s > 0, move_s >= 0, both finite
};

/// The positions in the given order with their times: position k's mean time
/// is k (dwell_s + move_s) + dwell_s / 2, and dt_s is that about the mean of
/// those times (t_ref).
std::vector<Position> TimedPositions(const std::vector<Position>& positions,
                                     const RunTiming& timing);

/// The alias of a linear bias drift in a fit of `model` (whose drift field
/// is ignored: the fit without the drift) at timed positions.
struct DriftAlias {
  std::vector<ParamId> free;  ///< the model's free parameters, canonical order
  /// bias[a][c]: the bias in free[c] (people's units: ug, ppm, arcsec) per
  /// 1 ug/s of drift on axis a (bias_x_dt, bias_y_dt, bias_z_dt).
  std::array<std::vector<double>, 3> bias_people;
  double max_abs = 0.0;  ///< max |bias_people|: the criterion's scale
  /// sum of bias_people^2: what OrderForDrift minimises.
  double sum_sq = 0.0;
};
/// The alias of a linear bias drift at `timed` positions (TimedPositions) in
/// a fit of `model` without the drift.
Expected<DriftAlias> AnalyzeDriftAlias(const std::vector<Position>& timed,
                                       const DesignModel& model);

/// OrderForDrift tries every order for up to this many positions.
constexpr int kExhaustiveDriftOrder = 9;
/// A position order for a linear bias drift (OrderForDrift).
struct DriftOrder {
  std::vector<int> order;  ///< order[s]: the index in `scheme` of the s-th position visited
  Scheme scheme;           ///< the positions in that order (name + "_drift_order")
  /// The drift alias of the given order ...
  DriftAlias given, proposed;  ///< ... and of the proposed one
  bool exhaustive = false;     ///< every order was tried (else a local optimum)
  long orders_tried = 0;       ///< the orders evaluated
};
/// The order of `scheme`'s positions with the smallest sum_sq for `timing`:
/// every order for up to kExhaustiveDriftOrder positions (8! = 40320 for the
/// eight), otherwise pairwise swaps from the given order until no swap helps
/// (a local optimum: `exhaustive` false). Ties keep the order found first
/// (lexicographic from the given one, so the first position stays first when
/// it can).
Expected<DriftOrder> OrderForDrift(const Scheme& scheme, const RunTiming& timing,
                                   const DesignModel& model);

/// A table for people of an alias, under `title`.
std::string FormatDriftAlias(const DriftAlias& a, const std::string& title);
/// YAML lines (indented by `indent`) of an alias.
std::string DriftAliasYaml(const DriftAlias& a, int indent);

}  // namespace abical

// =============================================================================
/// \file
/// \details How long to hold each position: the design analysis (design.h) with the
/// variance of a position mean from a noise model (noise.h) instead of
/// sigma^2 / samples, against dwell time. docs/noise.md.
///
/// At a dwell T, the positions held in the scheme's order for T each with
/// moves of M between them (position k over [k (T + M), k (T + M) + T], the
/// times of TimedPositions), the predicted sigma of every free parameter is
/// that of the estimator calibrate uses with the noise model: weighted by each
/// axis' own sigma_A^2(T) (the Allan variance at tau = T, as calibrate
/// weights), its covariance the sandwich with the position means' errors
/// correlated across positions as the noise model says
/// (flicker and random walk; the bias is the bias averaged over the run). The
/// rest of the analysis (rank, criteria, aliases) is AnalyzeDesign's with the
/// noisiest axis' sigma_A(T).
///
/// The floor dwell: the shortest T at which the worst sigma / target is
/// within 5 % of its smallest value over T: a longer dwell buys at most 5 % in
/// every target, or loses. None when the ratio still falls by more than that
/// over the last decade up to 10^6 s (white noise alone).
// =============================================================================
namespace abical {

/// A sigma target in people's units (design.h PeopleUnit: ug, ppm, arcsec).
struct SigmaTarget {
  std::string name;             ///< "bias", "scale", "mis" (a whole block) or a parameter name
  std::vector<ParamId> params;  ///< what it applies to
  double people = 0.0;          ///< the largest acceptable sigma, people's units
};
/// "bias:5ug,mis:2arcsec,scale:10ppm" (a parameter name also: "bias_z:3ug"); the
/// unit must be the parameter's people's unit.
Expected<std::vector<SigmaTarget>> ParseSigmaTargets(const std::string& spec);

/// The dwell that meets a set of sigma targets under a noise model (DesignDwell).
struct DwellDesign {
  bool reached = false;        ///< every target met at some dwell up to 10^6 s
  double dwell_s = 0.0;        ///< the shortest dwell meeting every target (or the best one)
  double total_s = 0.0;        ///< positions x (dwell + move)
  double mean_sigma = 0;       ///< sigma_A of the position means at that dwell (noisiest axis)
  DesignAnalysis analysis;     ///< at that dwell
  bool has_floor = false;      ///< a floor dwell was found (see the top)
  double floor_dwell_s = 0.0;  ///< see the top
  double floor_ratio = 0.0;    ///< the smallest worst sigma / target over T
  double floor_sigma = 0.0;    ///< min over T of sigma_A(T), noisiest axis (for information)
  /// The calibrated bias is the bias averaged over the run; after it the bias
  /// wanders by the bias instability: its Allan floor 0.664 B (noisiest axis;
  /// 0 without one), reported apart, not in the parameters' sigma.
  double bias_instability_sigma = 0.0;
  /// The predicted sigma of each target against dwell (docs/noise.md's table):
  /// dwell, then the worst ratio sigma / target over the targets.
  std::vector<std::pair<double, double>> curve;
};

/// `base` gives the free parameters, angle noise and nominal scale; its sigma
/// and samples are replaced. `move_s` is the table's time between positions.
Expected<DwellDesign> DesignDwell(const std::vector<Position>& positions, const DesignModel& base,
                                  const NoiseModel& noise, const std::vector<SigmaTarget>& targets,
                                  double move_s);

/// The dwell design for people: the chosen dwell, the floor and the curve.
std::string FormatDwellDesign(const DwellDesign& d, const DesignModel& base,
                              const std::vector<SigmaTarget>& targets, int positions,
                              double move_s);
/// YAML lines of the `dwell:` block (indented by `indent`).
std::string DwellDesignYaml(const DwellDesign& d, const std::vector<SigmaTarget>& targets,
                            double move_s, int indent);

}  // namespace abical

// =============================================================================
/// \file
/// \details Optimal position design: which N (tilt, rotary) pairs give the most
/// information about the free parameters of a DesignModel (design.h).
///
/// Free designs: a candidate-grid exchange (modified Fedorov: each design point
/// in turn is swapped for the grid candidate that improves the criterion most,
/// until no swap helps), from several random starts, each refined by BFGS on
/// the 2N continuous angles (central-difference gradient). Structured designs
/// ("eight": (t1, psi) and (t1 + 180, psi), psi = 0, 90, 180, 270) search t1
/// on the grid, then by golden section.
///
/// Criteria, all maximised, on M in relative units (design.h):
/// \verbatim
///   D: log |M|,  A: -log trace(M^-1),  E: log lambda_min(M).
/// \endverbatim
// =============================================================================
namespace abical {

/// The criterion a design search maximises (see the top).
enum class DesignCriterion {
  kD,  ///< D: log |M|
  kA,  ///< A: -log trace(M^-1)
  kE   ///< E: log lambda_min(M)
};
/// The shape of the designs searched.
enum class DesignStructure {
  kFree,  ///< any N (tilt, rotary) pairs
  kEight  ///< the eight scheme's structure: only t1 is searched
};

/// "D" | "A" | "E" (either case).
Expected<DesignCriterion> ParseDesignCriterion(const std::string& s);
const char* DesignCriterionName(DesignCriterion c);  ///< "D", "A" or "E"

/// A range of table angles, deg.
struct AngleRange {
  double from_deg = 0.0;  ///< the start, deg. Default 0
  double to_deg = 360.0;  ///< a span of 360 or more is the whole circle (no bounds)
  /// The range covers the whole circle.
  bool FullCircle() const { return to_deg - from_deg >= 360.0 - 1e-9; }
};

/// How OptimizeDesign searches.
struct DesignSearchOptions {
  /// N, the positions of the design, 1 to limits::kMaxDesignPositions (8 for
  /// the eight structure). Default 8.
  int num_positions = 8;
  DesignCriterion criterion = DesignCriterion::kD;     ///< the criterion. Default D
  DesignStructure structure = DesignStructure::kFree;  ///< the shape. Default free
  /// The table's limits. For the eight structure `tilt` bounds t1 (the other
  /// tilt is t1 + 180); rotary is unused there. Default 0 to 360 deg (no
  /// bound).
  AngleRange tilt;
  AngleRange rotary;            ///< the rotary axis's limits. Default 0 to 360 deg (no bound)
  double grid_step_deg = 15.0;  ///< candidate grid spacing on both axes, deg. Default 15
  int starts = 8;               ///< random starts of the exchange. Default 8
  uint64_t seed = 1;            ///< the same seed gives the same design. Default 1
  bool refine = true;           ///< continuous (BFGS) refinement after the exchange. Default true
  /// Starts done of `starts` (SmallestObservableDesign: of every N it tries).
  /// Default empty (none).
  ProgressFn progress;

  /// Also the sizes (status.h's limits): positions, candidates, starts, ranges.
  Status Validate() const;
};

/// How many grid candidates the search would build (tilt x rotary values at
/// grid_step_deg over the ranges; tilt only for the eight structure); inf for
/// a step that is not a positive number. Validate refuses more than
/// limits::kMaxDesignCandidates.
double DesignCandidateCount(const DesignSearchOptions& options);

/// The best design a search found.
struct DesignSearchResult {
  Scheme scheme;             ///< the design's positions
  double objective = 0.0;    ///< the criterion maximised (relative units)
  double log_det = 0.0;      ///< natural log |M|, file units (design.h)
  int starts_run = 0;        ///< random starts run
  int starts_full_rank = 0;  ///< starts that ended at a design of full rank
};

/// Fails with kInvalidInput when the request cannot be met by any design
/// (more free parameters than 3N measurements, bad ranges) and with
/// kUnobservable when no start found a design of full rank.
Expected<DesignSearchResult> OptimizeDesign(const DesignModel& model,
                                            const DesignSearchOptions& options);

/// The smallest N in [ceil(p / 3), max_positions] for which the search finds a
/// design of full rank, and that design (options.num_positions is ignored).
Expected<DesignSearchResult> SmallestObservableDesign(const DesignModel& model,
                                                      const DesignSearchOptions& options,
                                                      int max_positions);

}  // namespace abical

#endif  // ABICAL_DESIGN_H_
