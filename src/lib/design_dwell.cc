// The dwell design (design_dwell.h): sigma against dwell from a noise model.
#include "abical/design_dwell.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace abical {
namespace {

constexpr double kMinDwellS = 1e-3, kMaxDwellS = 1e6;
constexpr int kGrid = 241;             // 25 points a decade over 1e-3..1e6 s
constexpr double kFloorMargin = 1.05;  // "within 5 % of the smallest sigma_A"

double GridDwell(int i) {
  return kMinDwellS * std::pow(kMaxDwellS / kMinDwellS, double(i) / (kGrid - 1));
}

// sigma_A(T) of the noisiest axis.
double MeanSigma(const NoiseModel& noise, double dwell_s) {
  double v = 0.0;
  for (int k = 0; k < 3; ++k) v = std::max(v, noise.MeanVariance(k, dwell_s));
  return std::sqrt(v);
}

Expected<DesignAnalysis> AnalyzeAt(const std::vector<Position>& positions, DesignModel m,
                                   const NoiseModel& noise, double dwell_s) {
  m.sigma = MeanSigma(noise, dwell_s);
  m.samples = 1;
  return AnalyzeDesign(positions, m);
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
    size_t used = 0;
    try {
      t.people = std::stod(v, &used);
    } catch (const std::exception&) {
      used = 0;
    }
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
  return out;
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
    auto a = AnalyzeAt(positions, base, noise, GridDwell(i));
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
        auto a = AnalyzeAt(positions, base, noise, std::exp(mid));
        if (!a.ok()) return a.status();
        (WorstRatio(*a, targets) <= 1.0 ? hi : lo) = mid;
      }
      dwell = std::exp(hi);
    }
  }
  auto a = AnalyzeAt(positions, base, noise, dwell);
  if (!a.ok()) return a.status();
  d.analysis = *a;
  d.dwell_s = dwell;
  d.total_s = double(positions.size()) * (dwell + move_s);
  d.mean_sigma = MeanSigma(noise, dwell);
  // The floor: the smallest sigma_A over the grid, and the first dwell within 5 % of it.
  double floor = INFINITY;
  for (int i = 0; i < kGrid; ++i) floor = std::min(floor, MeanSigma(noise, GridDwell(i)));
  d.floor_sigma = floor;
  // No floor when sigma_A is smallest at the longest dwell and still falls by
  // more than the margin over the last decade.
  const double at_max = MeanSigma(noise, kMaxDwellS);
  d.has_floor = at_max > floor || MeanSigma(noise, kMaxDwellS / 10) <= kFloorMargin * at_max;
  if (d.has_floor) {
    for (int i = 0; i < kGrid; ++i) {
      if (MeanSigma(noise, GridDwell(i)) <= kFloorMargin * floor) {
        double lo = std::log(GridDwell(std::max(0, i - 1))), hi = std::log(GridDwell(i));
        for (int it = 0; it < 50; ++it) {
          const double mid = 0.5 * (lo + hi);
          (MeanSigma(noise, std::exp(mid)) <= kFloorMargin * floor ? hi : lo) = mid;
        }
        d.floor_dwell_s = std::exp(hi);
        break;
      }
    }
  }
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
    std::snprintf(
        b, sizeof b,
        "targets NOT reachable with this noise and design: the best dwell is %.4g s "
        "(worst sigma/target %.3g)\n",
        d.dwell_s, d.curve.empty() ? NAN : [&] {
          double m = INFINITY;
          for (const auto& c : d.curve) m = std::min(m, c.second);
          return m;
        }());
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
                  "floor: beyond %.4g s of dwell sigma_A is within 5 %% of its minimum (%.4g ug): "
                  "more time is useless\n",
                  d.floor_dwell_s, d.floor_sigma * 1e6 / base.nominal_scale);
  } else {
    std::snprintf(b, sizeof b, "floor: none (sigma_A still falls at 1e6 s: white noise)\n");
  }
  o << b;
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
