// Which parameters the turntable positions separate (estimation/fit.h's
// CheckObservability) and what is held or refused (HoldOrRefuse).
#include "estimation/observability_check.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "estimation/fit.h"
#include "model/jacobian.h"
#include "noise/observation_noise.h"
#include "util/io_util.h"

namespace abical {
namespace estimation {

std::vector<Eigen::Matrix3d> SqrtInformations(const std::vector<Eigen::Matrix3d>& cov) {
  std::vector<Eigen::Matrix3d> w(cov.size());
  for (size_t k = 0; k < cov.size(); ++k) {
    if (!SqrtInformation(cov[k], &w[k])) w[k].setZero();
  }
  return w;
}

Eigen::MatrixXd Columns(const Eigen::MatrixXd& j, const std::vector<ParamId>& ids) {
  Eigen::MatrixXd out(j.rows(), ids.size());
  for (size_t c = 0; c < ids.size(); ++c) out.col(c) = j.col(Index(ids[c]));
  return out;
}

}  // namespace estimation

namespace {

using estimation::Columns;
using estimation::SqrtInformations;

RankAnalysis RankOf(const Eigen::MatrixXd& j, const std::vector<ParamId>& ids) {
  return AnalyzeRank(Columns(j, ids), ids);
}

std::string Hint(ParamId id) {
  switch (id) {
    case pid::kTiltZero:
      return "add positions at tilt 90/270";
    case pid::kRotaryNonorth:
      return "add positions at more tilt angles, each at several rotary angles";
    case pid::kTiltAxisLevel:
      return "add positions at several rotary angles on each tilt";
    case pid::kTiltScale:
    case pid::kTiltH1c:
    case pid::kTiltH1s:
      return "add positions at more tilt angles (45 deg steps around the circle)";
    case pid::kRotaryScale:
    case pid::kRotaryH1c:
    case pid::kRotaryH1s:
      return "add positions at more rotary angles (45 deg steps around the circle)";
    case pid::kBiasXDt:
    case pid::kBiasYDt:
    case pid::kBiasZDt:
      return "spread the positions in time (not all at one time) in an order whose times do not "
             "follow an axis' readings (abical design --order-for-drift)";
    default:
      return "add positions that load this axis at more than two levels";
  }
}

// Components of a null direction below this fraction of its largest are not
// named: near-identity misalignments make the scale directions lean on the
// angles by ~1e-4, which would only clutter the message.
constexpr double kNamedComponentFraction = 0.05;

std::string Refusal(ParamId id, const NullDirection& d) {
  std::vector<ParamId> others;
  bool all_scales = true;
  double top = 0.0;
  for (const auto& [p, w] : d.components) top = std::max(top, std::abs(w));
  for (const auto& [p, w] : d.components) {
    if (p == Index(id) || std::abs(w) < kNamedComponentFraction * top) continue;
    others.push_back(ParamFromIndex(p));
    all_scales &= BlockOf(ParamFromIndex(p)) == Block::kScale;
  }
  std::sort(others.begin(), others.end());
  std::string list;
  for (ParamId p : others) list += (list.empty() ? "" : ", ") + std::string(ParamName(p));
  std::string what = others.empty() ? "it has no effect on the readings"
                     : all_scales   ? "it only rescales " + list
                                    : "it is confounded with " + list;
  return std::string(ParamName(id)) + " cannot be estimated from these positions: " + what + "; " +
         Hint(id) + " or hold it (--hold-unobservable)";
}

}  // namespace

ObservabilityCheck CheckObservability(const std::vector<Position>& positions,
                                      const std::vector<Eigen::Matrix3d>& noise_cov,
                                      const Calibration& at,
                                      const std::vector<ParamId>& requested) {
  ObservabilityCheck out;
  // At the nominal geometry: misalignments of tens of arcseconds would make
  // an exactly confounded pair (k2_z and bias_z on the eight scheme) look
  // separable through a 1e-4 lever, with a sigma 1e4 times the signal.
  Calibration nominal = at;
  nominal.mis.fill(0.0);
  nominal.table.fill(0.0);
  const Eigen::MatrixXd j = WhitenedModelJacobian(positions, SqrtInformations(noise_cov), nominal);
  std::vector<ParamId> core, optional;
  for (ParamId id : requested) {
    std::vector<ParamId>& list = Index(id) < kNumTriadLinear ? core : optional;
    if (std::find(list.begin(), list.end(), id) == list.end()) list.push_back(id);
  }
  std::sort(core.begin(), core.end());

  // The common case first: everything requested is separable.
  std::vector<ParamId> all = core;
  all.insert(all.end(), optional.begin(), optional.end());
  std::sort(all.begin(), all.end());
  RankAnalysis ra_all = RankOf(j, all);
  if (ra_all.FullRank()) {
    out.free = all;
    out.analysis = ra_all;
    return out;
  }

  // Otherwise add the optional parameters one at a time to the 12, so that
  // each refusal names its parameter and what it is confounded with.
  RankAnalysis base = RankOf(j, core);
  if (!base.FullRank()) {
    for (const NullDirection& d : base.null_directions) {
      out.messages.push_back("these positions cannot separate " + DescribeDirection(d));
    }
    out.analysis = base;
    out.unobservable = core;
    return out;
  }
  out.free = core;
  for (ParamId id : optional) {
    std::vector<ParamId> trial = out.free;
    trial.push_back(id);
    RankAnalysis ra = RankOf(j, trial);
    if (ra.FullRank()) {
      out.free = trial;
    } else {
      out.unobservable.push_back(id);
      out.messages.push_back(Refusal(id, ra.null_directions.front()));
    }
  }
  std::sort(out.free.begin(), out.free.end());
  out.analysis = RankOf(j, out.free);
  return out;
}

Status HoldOrRefuse(const ObservabilityCheck& check, bool hold_unobservable,
                    const std::map<ParamId, double>& configured_held, const Calibration& at,
                    const std::string& source, CalibrationResult* out) {
  if (!check.unobservable.empty()) {
    if (!hold_unobservable || Index(check.unobservable[0]) < kNumTriadLinear) {
      return Unobservable(source + ": " + JoinLines(check.messages));
    }
    for (size_t i = 0; i < check.unobservable.size(); ++i) {
      const ParamId id = check.unobservable[i];
      out->held.push_back(id);
      out->held_unobservable.push_back(id);
      out->warnings.push_back(check.messages[i] + " -> held at " + FormatDouble(at.Get(id)));
    }
  }
  const std::vector<ParamId>& free = check.free;
  for (const auto& [id, v] : configured_held) {
    if (std::find(free.begin(), free.end(), id) == free.end() &&
        std::find(out->held.begin(), out->held.end(), id) == out->held.end()) {
      out->held.push_back(id);
    }
  }
  std::sort(out->held.begin(), out->held.end());
  return Status::Ok();
}

}  // namespace abical
