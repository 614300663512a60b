// The dwell design (design_dwell.h): sigma against dwell from a noise model.
#include "abical/design.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include <Eigen/Dense>

#include "abical/status.h"
#include "estimation/problem.h"
#include "model/jacobian.h"
#include "noise/mean_covariance.h"
#include "noise/observation_noise.h"

namespace abical {
namespace {

constexpr double kMinDwellS = 1e-3, kMaxDwellS = 1e6;
constexpr int kGrid = 241;             // 26.7 points a decade over 1e-3..1e6 s
constexpr double kFloorMargin = 1.05;  // "within 5 % of the smallest worst sigma / target"

double GridDwell(int i) {
  return kMinDwellS * std::pow(kMaxDwellS / kMinDwellS, double(i) / (kGrid - 1));
}

// sigma_A(T) of the noisiest axis.
double MeanSigma(const NoiseModel& noise, double dwell_s) {
  double v = 0.0;
  for (int k = 0; k < 3; ++k) v = std::max(v, noise.MeanVariance(k, dwell_s));
  return std::sqrt(v);
}

// The predicted covariance of the free parameters for the estimator
// calibrate uses with a noise model: weighted by each axis' own sigma_A^2(T)
// (plus the angle noise), the position means' errors correlated across
// positions as the noise model says for the planned times (position k held
// over [k (T + M), k (T + M) + T]: design_drift.h's times), the sandwich of
// the estimation core.
Expected<Eigen::MatrixXd> CorrelatedCovariance(const std::vector<Position>& timed,
                                               const DesignModel& m, const NoiseModel& noise,
                                               double dwell_s, double move_s) {
  const int n = static_cast<int>(timed.size());
  const std::vector<ParamId> free = m.FreeParams();
  Calibration at;
  at.scale = {m.nominal_scale, m.nominal_scale, m.nominal_scale};
  Eigen::Vector3d var;
  for (int i = 0; i < 3; ++i) {
    var[i] = noise.MeanVariance(i, dwell_s);
    if (!(var[i] > 0.0))
      return InvalidInput("--noise: axis " + std::string(1, "xyz"[i]) +
                          " has no noise term: its position means would be exact");
  }
  std::vector<TimeSpan> spans;
  for (int k = 0; k < n; ++k)
    spans.push_back({k * (dwell_s + move_s), k * (dwell_s + move_s) + dwell_s});
  ObservationNoise on;
  on.mean_var.resize(n, 3);
  for (int k = 0; k < n; ++k) {
    // The angle noise of PlannedObservationNoise, with each axis' own variance.
    Eigen::Matrix3d c = PlannedObservationNoise({timed[k]}, at, 0.0, 1, m.angle_sigma_arcsec)[0];
    c += var.asDiagonal();
    on.cov.push_back(c);
    on.mean_var.row(k) = var.transpose();
  }
  for (int i = 0; i < 3; ++i) on.mean_cov[i] = MeanErrorCovariance(noise.axis[i], spans);
  std::vector<Eigen::Matrix3d> w(n);
  for (int k = 0; k < n; ++k)
    if (!SqrtInformation(on.cov[k], &w[k]))
      return Unobservable("the planned noise of a position is not positive definite");
  Eigen::MatrixXd jw(3 * n, free.size());
  for (int k = 0; k < n; ++k) {
    const ModelJacobian mj = EvaluateModelJacobian(at, timed[k]);
    for (size_t c = 0; c < free.size(); ++c)
      jw.block<3, 1>(3 * k, c) = w[k] * mj.params.col(Index(free[c]));
  }
  return estimation::CorrelatedSandwich(jw, WhitenStacked(w, StackedCovariance(on.cov, on)),
                                        "design");
}

// AnalyzeDesign at the dwell (rank, criteria and aliases with the noisiest
// axis' sigma_A(T)), its sigma those of CorrelatedCovariance.
Expected<DesignAnalysis> AnalyzeAt(const std::vector<Position>& positions, DesignModel m,
                                   const NoiseModel& noise, double dwell_s, double move_s) {
  const std::vector<Position> timed = TimedPositions(positions, {dwell_s, move_s});
  m.sigma = MeanSigma(noise, dwell_s);
  m.samples = 1;
  auto a = AnalyzeDesign(timed, m);
  if (!a.ok() || !a->FullRank()) return a;
  auto c = CorrelatedCovariance(timed, m, noise, dwell_s, move_s);
  if (!c.ok()) return c.status();
  for (size_t k = 0; k < a->sigma.size(); ++k) {
    ParamSigma& ps = a->sigma[k];
    ps.sigma = std::sqrt((*c)(k, k));
    ps.sigma_people = ps.sigma * PeopleFactor(ps.id, m.nominal_scale);
  }
  return a;
}

// The worst sigma / target over the targets (inf when a target's parameter is
// not free or not estimable).
double WorstRatio(const DesignAnalysis& a, const std::vector<SigmaTarget>& targets) {
  double worst = 0.0;
  for (const auto& t : targets) {
    for (ParamId id : t.params) {
      const auto it = std::find(a.free.begin(), a.free.end(), id);
      if (it == a.free.end()) return INFINITY;
      const ParamSigma& s = a.sigma[it - a.free.begin()];
      if (!s.estimable) return INFINITY;
      worst = std::max(worst, std::abs(s.sigma_people) / t.people);
    }
  }
  return worst;
}

}  // namespace

Expected<std::vector<SigmaTarget>> ParseSigmaTargets(const std::string& spec) {
  std::vector<SigmaTarget> out;
  std::stringstream ss(spec);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const size_t colon = item.find(':');
    if (colon == std::string::npos)
      return InvalidInput("--target: expected NAME:VALUEUNIT (e.g. bias:5ug), found '" + item +
                          "'");
    SigmaTarget t;
    t.name = item.substr(0, colon);
    const std::string v = item.substr(colon + 1);
    if (t.name == "bias" || t.name == "scale" || t.name == "mis") {
      const Block b = t.name == "bias"    ? Block::kBias
                      : t.name == "scale" ? Block::kScale
                                          : Block::kMis;
      for (int k = 0; k < BlockSize(b); ++k) t.params.push_back(ParamOf(b, k));
    } else if (auto id = ParamIdFromName(t.name)) {
      t.params.push_back(*id);
    } else {
      return InvalidInput("--target: '" + t.name + "' is not bias, scale, mis or a parameter name");
    }
    for (const SigmaTarget& seen : out) {
      if (seen.name == t.name)
        return InvalidInput("--target: '" + t.name + "' is given twice ('" + spec +
                            "'); give each target once");
    }
    // A decimal number (no hex float, inf or nan), then the unit.
    size_t used = DecimalPrefix(v);
    if (used == 0 || !ParseDecimal(std::string_view(v).substr(0, used), &t.people)) used = 0;
    const std::string unit = used ? v.substr(used) : "";
    const std::string want = PeopleUnit(t.params.front());
    if (!used || !(std::isfinite(t.people) && t.people > 0))
      return InvalidInput("--target " + t.name + ": expected a positive number and " + want +
                          ", found '" + v + "'");
    if (unit != want)
      return InvalidInput("--target " + t.name + ": the unit is " + want + ", found '" + unit +
                          "'");
    out.push_back(t);
  }
  if (out.empty()) return InvalidInput("--target: no target given");
  if (spec.back() == ',') return InvalidInput("--target: '" + spec + "' ends with a comma");
  return out;
}

// The floor: the smallest worst sigma / target over the grid, and the first
// dwell at which it is within 5 % of that (bisected). None when the ratio is
// smallest at the longest dwell and still falls by more than the margin over
// the last decade (white noise alone).
Status FloorDwell(const std::vector<Position>& positions, const DesignModel& base,
                  const NoiseModel& noise, const std::vector<SigmaTarget>& targets, double move_s,
                  DwellDesign* d) {
  double floor = INFINITY;
  for (const auto& c : d->curve) floor = std::min(floor, c.second);
  d->floor_ratio = floor;
  const double at_max = d->curve.back().second;
  auto before = AnalyzeAt(positions, base, noise, kMaxDwellS / 10, move_s);
  if (!before.ok()) return before.status();
  const double decade_before = WorstRatio(*before, targets);
  d->has_floor = at_max > floor || decade_before <= kFloorMargin * at_max;
  if (!d->has_floor) return Status::Ok();
  for (int i = 0; i < kGrid; ++i) {
    if (d->curve[i].second > kFloorMargin * floor) continue;
    double lo = std::log(GridDwell(std::max(0, i - 1))), hi = std::log(GridDwell(i));
    for (int it = 0; i > 0 && it < 50; ++it) {
      const double mid = 0.5 * (lo + hi);
      auto a = AnalyzeAt(positions, base, noise, std::exp(mid), move_s);
      if (!a.ok()) return a.status();
      (WorstRatio(*a, targets) <= kFloorMargin * floor ? hi : lo) = mid;
    }
    d->floor_dwell_s = std::exp(hi);
    break;
  }
  return Status::Ok();
}

Expected<DwellDesign> DesignDwell(const std::vector<Position>& positions, const DesignModel& base,
                                  const NoiseModel& noise, const std::vector<SigmaTarget>& targets,
                                  double move_s) {
  if (!(std::isfinite(move_s) && move_s >= 0))
    return InvalidInput("--move-s: must be finite and >= 0");
  DwellDesign d;
  double best_ratio = INFINITY, best_dwell = kMinDwellS;
  int first_ok = -1;
  for (int i = 0; i < kGrid; ++i) {
    auto a = AnalyzeAt(positions, base, noise, GridDwell(i), move_s);
    if (!a.ok()) return a.status();
    const double r = WorstRatio(*a, targets);
    if (!std::isfinite(r))
      return Unobservable("a target's parameter is not estimable by this design: " +
                          targets.front().name);
    d.curve.push_back({GridDwell(i), r});
    if (r < best_ratio) best_ratio = r, best_dwell = GridDwell(i);
    if (r <= 1.0 && first_ok < 0) first_ok = i;
  }
  double dwell = best_dwell;
  if (first_ok >= 0) {
    d.reached = true;
    dwell = GridDwell(first_ok);
    if (first_ok > 0) {
      // Bisection in log T between the last grid dwell that missed and the first that met.
      double lo = std::log(GridDwell(first_ok - 1)), hi = std::log(GridDwell(first_ok));
      for (int it = 0; it < 50; ++it) {
        const double mid = 0.5 * (lo + hi);
        auto a = AnalyzeAt(positions, base, noise, std::exp(mid), move_s);
        if (!a.ok()) return a.status();
        (WorstRatio(*a, targets) <= 1.0 ? hi : lo) = mid;
      }
      dwell = std::exp(hi);
    }
  }
  if (Status st = FloorDwell(positions, base, noise, targets, move_s, &d); !st.ok()) return st;
  // Targets out of reach: the shortest dwell within 5 % of the best the design
  // can do (the floor), not the longest of the grid where the ratio creeps down.
  if (!d.reached && d.has_floor) dwell = d.floor_dwell_s;
  auto a = AnalyzeAt(positions, base, noise, dwell, move_s);
  if (!a.ok()) return a.status();
  d.analysis = *a;
  d.dwell_s = dwell;
  d.total_s = double(positions.size()) * (dwell + move_s);
  d.mean_sigma = MeanSigma(noise, dwell);
  double floor = INFINITY;
  for (int i = 0; i < kGrid; ++i) floor = std::min(floor, MeanSigma(noise, GridDwell(i)));
  d.floor_sigma = floor;
  for (const AxisNoise& a : noise.axis)
    if (a.bias_instability.present)
      d.bias_instability_sigma = std::max(
          d.bias_instability_sigma, std::sqrt(2 * std::log(2.0) / kPi) * a.bias_instability.value);
  return d;
}

std::string FormatDwellDesign(const DwellDesign& d, const DesignModel& base,
                              const std::vector<SigmaTarget>& targets, int positions,
                              double move_s) {
  std::ostringstream o;
  char b[256];
  if (d.reached) {
    std::snprintf(b, sizeof b, "dwell per position: %.4g s (the shortest meeting every target)\n",
                  d.dwell_s);
  } else {
    // The floor line below says where the best ratio is reached.
    std::snprintf(b, sizeof b,
                  "targets NOT reachable with this noise and design: the sigmas below are at %s "
                  "%.4g s (worst sigma/target %.3g)\n",
                  d.has_floor ? "the floor dwell" : "the best dwell", d.dwell_s, d.floor_ratio);
  }
  o << b;
  std::snprintf(b, sizeof b,
                "total run: %d positions x (%.4g s dwell + %.4g s move) = %.4g s (%.3g min)\n",
                positions, d.dwell_s, move_s, d.total_s, d.total_s / 60.0);
  o << b;
  std::snprintf(b, sizeof b,
                "sigma of a position mean at that dwell: %.4g output units (%.4g ug)\n",
                d.mean_sigma, d.mean_sigma * 1e6 / base.nominal_scale);
  o << b;
  if (d.has_floor) {
    std::snprintf(b, sizeof b,
                  "floor: beyond %.4g s of dwell every target's sigma is within 5 %% of its "
                  "smallest (worst sigma/target %.3g): more time is useless\n",
                  d.floor_dwell_s, d.floor_ratio);
  } else {
    std::snprintf(b, sizeof b,
                  "floor: none (the targets' sigma still fall at 1e6 s of dwell: white noise, or "
                  "bias alone, whose bias of the run has no floor)\n");
  }
  o << b;
  if (d.bias_instability_sigma > 0.0) {
    std::snprintf(b, sizeof b,
                  "bias: the bias of the run (averaged over it); later it wanders by the bias "
                  "instability, sigma_A %.4g ug at its floor (noisiest axis)\n",
                  d.bias_instability_sigma * 1e6 / base.nominal_scale);
    o << b;
  }
  o << "targets:\n";
  for (const auto& t : targets) {
    for (ParamId id : t.params) {
      const auto it = std::find(d.analysis.free.begin(), d.analysis.free.end(), id);
      if (it == d.analysis.free.end()) continue;
      const ParamSigma& s = d.analysis.sigma[it - d.analysis.free.begin()];
      std::snprintf(b, sizeof b, "  %-10s sigma %9.4g %s (target %g)%s\n", ParamName(id),
                    std::abs(s.sigma_people), PeopleUnit(id), t.people,
                    std::abs(s.sigma_people) <= t.people * (1 + 1e-9) ? "" : "  MISSED");
      o << b;
    }
  }
  return o.str();
}

std::string DwellDesignYaml(const DwellDesign& d, const std::vector<SigmaTarget>& targets,
                            double move_s, int indent) {
  const std::string i0(indent, ' '), i1(indent + 2, ' ');
  std::ostringstream o;
  char b[160];
  auto g = [&](double v) {
    std::snprintf(b, sizeof b, "%.10g", v);
    return std::string(b);
  };
  o << i0 << "dwell:\n";
  o << i1 << "reached: " << (d.reached ? "true" : "false") << "\n";
  o << i1 << "dwell_s: " << g(d.dwell_s) << "\n";
  o << i1 << "move_s: " << g(move_s) << "\n";
  o << i1 << "total_s: " << g(d.total_s) << "\n";
  o << i1 << "mean_sigma: " << g(d.mean_sigma) << "\n";
  o << i1 << "floor_dwell_s: " << (d.has_floor ? g(d.floor_dwell_s) : std::string("null")) << "\n";
  o << i1 << "floor_sigma: " << g(d.floor_sigma) << "\n";
  o << i1 << "floor_ratio: " << g(d.floor_ratio) << "\n";
  o << i1 << "bias_instability_sigma: " << g(d.bias_instability_sigma) << "\n";
  o << i1 << "sigma_people:\n";
  for (const auto& t : targets) {
    for (ParamId id : t.params) {
      const auto it = std::find(d.analysis.free.begin(), d.analysis.free.end(), id);
      if (it == d.analysis.free.end()) continue;
      o << i1 << "  " << ParamName(id)
        << ": {sigma: " << g(std::abs(d.analysis.sigma[it - d.analysis.free.begin()].sigma_people))
        << ", target: " << g(t.people) << ", unit: " << PeopleUnit(id) << "}\n";
    }
  }
  return o.str();
}

}  // namespace abical
