// The time order of a design and a linear bias drift (docs/design.md, "Position
// order and a linear bias drift").
//
// A run visits its positions in order; a bias that drifts linearly in time,
// bias_i(t) = bias_i + bias_i_dt (t - t_ref), puts bias_i_dt dt_k into the
// mean of position k. A fit that does not estimate the drift takes it into
// its parameters as
//   A = (J^T W J)^-1 J^T W J_d,   J_d = dv / d(bias_x_dt, bias_y_dt, bias_z_dt)
// (the same alias as the turntable errors' in design.h), where row k of J_d
// is dt_k on the diagonal. J and W do not depend on the order, J_d does: an
// order whose times are orthogonal (in W) to every column of J has A = 0.
#ifndef ABICAL_DESIGN_DRIFT_H_
#define ABICAL_DESIGN_DRIFT_H_

#include <array>
#include <string>
#include <vector>

#include "abical/design.h"
#include "abical/model.h"
#include "abical/scheme.h"
#include "abical/status.h"

namespace abical {

// How long a run takes: the table holds each position for dwell_s and takes
// move_s to go from one position to the next (the same definition as the
// dwell design's --move-s).
struct RunTiming {
  double dwell_s = 0.0;
  double move_s = 0.0;
  Status Validate() const;  // dwell_s > 0, move_s >= 0, both finite
};

// The positions in the given order with their times: position k's mean time
// is k (dwell_s + move_s) + dwell_s / 2, and dt_s is that about the mean of
// those times (t_ref).
std::vector<Position> TimedPositions(const std::vector<Position>& positions,
                                     const RunTiming& timing);

// The alias of a linear bias drift in a fit of `model` (whose drift field
// is ignored: the fit without the drift) at timed positions.
struct DriftAlias {
  std::vector<ParamId> free;  // the model's free parameters, canonical order
  // bias[a][c]: the bias in free[c] (people's units: ug, ppm, arcsec) per
  // 1 ug/s of drift on axis a (bias_x_dt, bias_y_dt, bias_z_dt).
  std::array<std::vector<double>, 3> bias_people;
  double max_abs = 0.0;  // max |bias_people|: the criterion's scale
  // sum of bias_people^2: what OrderForDrift minimises.
  double sum_sq = 0.0;
};
Expected<DriftAlias> AnalyzeDriftAlias(const std::vector<Position>& timed,
                                       const DesignModel& model);

// The order of `scheme`'s positions with the smallest sum_sq for `timing`:
// every order for up to kExhaustiveDriftOrder positions (8! = 40320 for the
// eight), otherwise pairwise swaps from the given order until no swap helps
// (a local optimum: `exhaustive` false). Ties keep the order found first
// (lexicographic from the given one, so the first position stays first when
// it can).
constexpr int kExhaustiveDriftOrder = 9;
struct DriftOrder {
  std::vector<int> order;  // order[s]: the index in `scheme` of the s-th position visited
  Scheme scheme;           // the positions in that order (name + "_drift_order")
  DriftAlias given, proposed;
  bool exhaustive = false;
  long orders_tried = 0;
};
Expected<DriftOrder> OrderForDrift(const Scheme& scheme, const RunTiming& timing,
                                   const DesignModel& model);

// Tables for people and YAML lines (indented by `indent`) of an alias.
std::string FormatDriftAlias(const DriftAlias& a, const std::string& title);
std::string DriftAliasYaml(const DriftAlias& a, int indent);

}  // namespace abical

#endif  // ABICAL_DESIGN_DRIFT_H_
