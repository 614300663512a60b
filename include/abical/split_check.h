// Checked by splitting (issue 14): one log cut into two halves must give two
// calibrations that agree within their own sigma.
//
//   time       the positions in time order (first line in the file), the
//              first ceil(n/2) against the rest: a drift or a jump inside
//              the session shows here;
//   alternate  every other position (1st, 3rd, ... against 2nd, 4th, ...):
//              the two halves share the session's conditions, so a
//              disagreement means the sigma are optimistic.
//
// Each half is calibrated with Calibrate (calibrate.h) as the whole is, and
// the two are compared with CompareResults (compare.h). A split agrees when
// the joint p-value is >= min_p_value and every |z| <= max_abs_z. A split
// whose halves cannot be calibrated (too few positions, unobservable
// parameters, a solver failure) is not made, and says why.
#ifndef ABICAL_SPLIT_CHECK_H_
#define ABICAL_SPLIT_CHECK_H_

#include <optional>
#include <string>
#include <vector>

#include "abical/compare.h"
#include "abical/config.h"
#include "abical/ingest.h"
#include "abical/progress.h"
#include "abical/status.h"

namespace abical {

struct SplitCheckOptions {
  double min_p_value = 1e-3;  // joint p below this: the halves disagree
  double max_abs_z = 4.0;     // any |z| above this: the halves disagree
  ProgressFn progress;        // fits done of the four (two halves, two splits)
};

struct SplitHalves {
  std::string kind;         // time | alternate
  std::string description;  // which positions each half holds, for people
  int positions_a = 0, positions_b = 0;
  bool made = false;                // both halves calibrated and compared
  std::string problem;              // when not made: why
  DriftReport drift;                // when made: the comparison (z_threshold = max_abs_z)
  double max_abs_z = 0.0;           // over the parameters estimated in both
  std::optional<ParamId> worst_id;  // the parameter with that |z| (none: no parameter compared)
  bool consistent = false;          // made, joint p >= min_p_value and max_abs_z <= the limit
};

struct SplitCheck {
  SplitCheckOptions options;
  std::vector<SplitHalves> splits;  // time, then alternate
  // "consistent": every split made and agreeing; "inconsistent": a split
  // made disagrees; "undetermined": otherwise (a split could not be made).
  std::string Verdict() const;
  bool Passed() const { return Verdict() == "consistent"; }
};

// Refuses (as Calibrate does) a config that does not validate; a half that
// cannot be calibrated is a split not made, not an error.
Expected<SplitCheck> CheckSplit(const Observations& observations, const Config& config,
                                const SplitCheckOptions& options = {});

// For people: one block per split and the verdict.
std::string FormatSplitCheck(const SplitCheck& check);

// The `split_check:` section (top level, appended to a result file by
// `abical calibrate --split-check`; the whole file of `abical check-split -o`).
std::string SplitCheckToYaml(const SplitCheck& check);

// The `split_check:` section of a YAML text (a result file), if it has one.
// Refuses a section of the wrong shape, naming `source` and the line.
Expected<std::optional<SplitCheck>> ParseSplitCheckYaml(const std::string& text,
                                                        const std::string& source);

}  // namespace abical

#endif  // ABICAL_SPLIT_CHECK_H_
