// Optimal position design: which N (tilt, rotary) pairs give the most
// information about the free parameters of a DesignModel (design.h).
//
// Free designs: a candidate-grid exchange (modified Fedorov: each design point
// in turn is swapped for the grid candidate that improves the criterion most,
// until no swap helps), from several random starts, each refined by BFGS on
// the 2N continuous angles (central-difference gradient). Structured designs
// ("eight": (t1, psi) and (t1 + 180, psi), psi = 0, 90, 180, 270) search t1
// on the grid, then by golden section.
//
// Criteria, all maximised, on M in relative units (design.h):
//   D: log |M|,  A: -log trace(M^-1),  E: log lambda_min(M).
#ifndef ABICAL_DESIGN_OPTIMIZE_H_
#define ABICAL_DESIGN_OPTIMIZE_H_

#include <cstdint>
#include <string>
#include <vector>

#include "abical/design.h"
#include "abical/progress.h"
#include "abical/scheme.h"
#include "abical/status.h"

namespace abical {

enum class DesignCriterion { kD, kA, kE };
enum class DesignStructure { kFree, kEight };

// "D" | "A" | "E" (either case).
Expected<DesignCriterion> ParseDesignCriterion(const std::string& s);
const char* DesignCriterionName(DesignCriterion c);

struct AngleRange {
  double from_deg = 0.0;
  double to_deg = 360.0;  // a span of 360 or more is the whole circle (no bounds)
  bool FullCircle() const { return to_deg - from_deg >= 360.0 - 1e-9; }
};

struct DesignSearchOptions {
  int num_positions = 8;
  DesignCriterion criterion = DesignCriterion::kD;
  DesignStructure structure = DesignStructure::kFree;
  // The table's limits. For the eight structure `tilt` bounds t1 (the other
  // tilt is t1 + 180); rotary is unused there.
  AngleRange tilt;
  AngleRange rotary;
  double grid_step_deg = 15.0;  // candidate grid spacing on both axes
  int starts = 8;               // random starts of the exchange
  uint64_t seed = 1;            // the same seed gives the same design
  bool refine = true;           // continuous refinement after the exchange
  // Starts done of `starts` (SmallestObservableDesign: of every N it tries).
  ProgressFn progress;

  // Also the sizes (limits.h): positions, candidates, starts, ranges.
  Status Validate() const;
};

// How many grid candidates the search would build (tilt x rotary values at
// grid_step_deg over the ranges; tilt only for the eight structure); inf for
// a step that is not a positive number. Validate refuses more than
// limits::kMaxDesignCandidates.
double DesignCandidateCount(const DesignSearchOptions& options);

struct DesignSearchResult {
  Scheme scheme;
  double objective = 0.0;  // the criterion maximised (relative units)
  double log_det = 0.0;    // natural log |M|, file units (design.h)
  int starts_run = 0;
  int starts_full_rank = 0;  // starts that ended at a design of full rank
};

// Fails with kInvalidInput when the request cannot be met by any design
// (more free parameters than 3N measurements, bad ranges) and with
// kUnobservable when no start found a design of full rank.
Expected<DesignSearchResult> OptimizeDesign(const DesignModel& model,
                                            const DesignSearchOptions& options);

// The smallest N in [ceil(p / 3), max_positions] for which the search finds a
// design of full rank, and that design (options.num_positions is ignored).
Expected<DesignSearchResult> SmallestObservableDesign(const DesignModel& model,
                                                      const DesignSearchOptions& options,
                                                      int max_positions);

}  // namespace abical

#endif  // ABICAL_DESIGN_OPTIMIZE_H_
