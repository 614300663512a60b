// How long to hold each position: the design analysis (design.h) with the
// variance of a position mean from a noise model (allan.h) instead of
// sigma^2 / samples, against dwell time. docs/noise.md.
//
// At a dwell T, the positions held in the scheme's order for T each with
// moves of M between them (position k over [k (T + M), k (T + M) + T], the
// times of design_drift.h), the predicted sigma of every free parameter is
// that of the estimator calibrate uses with the noise model: weighted by each
// axis' own sigma_A^2(T) (the Allan variance at tau = T, as calibrate
// weights), its covariance the sandwich with the position means' errors
// correlated across positions as the noise model says (mean_covariance.h:
// flicker and random walk; the bias is the bias averaged over the run). The
// rest of the analysis (rank, criteria, aliases) is AnalyzeDesign's with the
// noisiest axis' sigma_A(T).
//
// The floor dwell: the shortest T at which the worst sigma / target is
// within 5 % of its smallest value over T: a longer dwell buys at most 5 % in
// every target, or loses. None when the ratio still falls by more than that
// over the last decade up to 10^6 s (white noise alone).
#ifndef ABICAL_DESIGN_DWELL_H_
#define ABICAL_DESIGN_DWELL_H_

#include <string>
#include <vector>

#include "abical/allan.h"
#include "abical/design.h"
#include "abical/model.h"
#include "abical/status.h"

namespace abical {

// A sigma target in people's units (design.h PeopleUnit: ug, ppm, arcsec).
struct SigmaTarget {
  std::string name;             // "bias", "scale", "mis" (a whole block) or a parameter name
  std::vector<ParamId> params;  // what it applies to
  double people = 0.0;          // the largest acceptable sigma, people's units
};
// "bias:5ug,mis:2arcsec,scale:10ppm" (a parameter name also: "bias_z:3ug"); the
// unit must be the parameter's people's unit.
Expected<std::vector<SigmaTarget>> ParseSigmaTargets(const std::string& spec);

struct DwellDesign {
  bool reached = false;     // every target met at some dwell up to 10^6 s
  double dwell_s = 0.0;     // the shortest dwell meeting every target (or the best one)
  double total_s = 0.0;     // positions x (dwell + move)
  double mean_sigma = 0;    // sigma_A of the position means at that dwell (noisiest axis)
  DesignAnalysis analysis;  // at that dwell
  bool has_floor = false;
  double floor_dwell_s = 0.0;  // see the top
  double floor_ratio = 0.0;    // the smallest worst sigma / target over T
  double floor_sigma = 0.0;    // min over T of sigma_A(T), noisiest axis (for information)
  // The calibrated bias is the bias averaged over the run; after it the bias
  // wanders by the bias instability: its Allan floor 0.664 B (noisiest axis;
  // 0 without one), reported apart, not in the parameters' sigma.
  double bias_instability_sigma = 0.0;
  // The predicted sigma of each target against dwell (docs/noise.md's table):
  // dwell, then the worst ratio sigma / target over the targets.
  std::vector<std::pair<double, double>> curve;
};

// `base` gives the free parameters, angle noise and nominal scale; its sigma
// and samples are replaced. `move_s` is the table's time between positions.
Expected<DwellDesign> DesignDwell(const std::vector<Position>& positions, const DesignModel& base,
                                  const NoiseModel& noise, const std::vector<SigmaTarget>& targets,
                                  double move_s);

std::string FormatDwellDesign(const DwellDesign& d, const DesignModel& base,
                              const std::vector<SigmaTarget>& targets, int positions,
                              double move_s);
// YAML lines of the `dwell:` block (indented by `indent`).
std::string DwellDesignYaml(const DwellDesign& d, const std::vector<SigmaTarget>& targets,
                            double move_s, int indent);

}  // namespace abical

#endif  // ABICAL_DESIGN_DWELL_H_
