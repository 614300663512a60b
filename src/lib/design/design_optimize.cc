#include "abical/design.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Dense>

#include "abical/model.h"
#include "abical/status.h"
#include "util/golden_section.h"
#include "util/io_util.h"
#include "util/stats.h"

namespace abical {
namespace {

constexpr double kNegInf = -std::numeric_limits<double>::infinity();
constexpr double kInfCount = std::numeric_limits<double>::infinity();
// Ridge added to M (relative to its mean diagonal) while exchanging, so that
// a singular start still ranks its swaps by how much rank they add; far below
// any genuine eigenvalue of a full-rank design.
constexpr double kExchangeRidge = 1e-8;
// A swap must improve the criterion by more than this to count (stops the
// exchange from cycling among equivalent points).
constexpr double kExchangeGain = 1e-10;
constexpr int kMaxExchangePasses = 100;
constexpr int kMaxBfgsIterations = 400;
// Central-difference step on the angles, deg: the truncation error (h^2) and
// the rounding error (1e-15 / h) of the gradient are both below 1e-10.
constexpr double kGradientStepDeg = 1e-4;
// BFGS stops when a step moves no angle by more than this, deg.
constexpr double kStepToleranceDeg = 1e-9;

// Relative units of design.h: x_file = factor * x_rel.
Eigen::VectorXd RelativeScale(const DesignModel& model) {
  const std::vector<ParamId> free = model.FreeParams();
  Eigen::VectorXd s(free.size());
  for (size_t c = 0; c < free.size(); ++c) s[c] = IsAngle(free[c]) ? 1.0 : model.nominal_scale;
  return s;
}

class Criterion {
 public:
  Criterion(DesignCriterion c, int p) : kind_(c), llt_(p) {}

  // The value to maximise; -inf for a singular M.
  double operator()(const Eigen::MatrixXd& m) {
    if (kind_ == DesignCriterion::kE) {
      const double lmin = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(m, Eigen::EigenvaluesOnly)
                              .eigenvalues()[0];
      return lmin > 0.0 ? std::log(lmin) : kNegInf;
    }
    llt_.compute(m);
    if (llt_.info() != Eigen::Success) return kNegInf;
    const Eigen::MatrixXd& l = llt_.matrixLLT();
    if (kind_ == DesignCriterion::kD) {
      double s = 0.0;
      for (int i = 0; i < l.rows(); ++i) {
        if (!(l(i, i) > 0.0)) return kNegInf;
        s += 2.0 * std::log(l(i, i));
      }
      return s;
    }
    const Eigen::MatrixXd linv =
        llt_.matrixL().solve(Eigen::MatrixXd::Identity(m.rows(), m.cols()));
    const double trace = linv.squaredNorm();
    return std::isfinite(trace) && trace > 0.0 ? -std::log(trace) : kNegInf;
  }

 private:
  DesignCriterion kind_;
  Eigen::LLT<Eigen::MatrixXd> llt_;
};

// The information of one position in relative units.
struct InfoModel {
  const DesignModel& model;
  Eigen::VectorXd scale;
  Eigen::MatrixXd At(double tilt_deg, double rotary_deg) const {
    Eigen::MatrixXd a = PositionInformation({tilt_deg, rotary_deg}, model);
    return scale.asDiagonal() * a * scale.asDiagonal();
  }
};

// How many values GridValues gives, in double (a tiny step must not
// overflow an int before it is refused).
double GridCount(const AngleRange& r, double step) {
  if (r.FullCircle()) return std::max(1.0, std::floor(360.0 / step + 1e-9));
  const double n = std::floor((r.to_deg - r.from_deg) / step + 1e-9);
  return n + 2.0;  // at most: 0..n, and the end point when the step does not reach it
}

std::vector<double> GridValues(const AngleRange& r, double step) {
  std::vector<double> v;
  if (r.FullCircle()) {
    const int n = std::max(1, static_cast<int>(std::floor(360.0 / step + 1e-9)));
    for (int i = 0; i < n; ++i) v.push_back(r.from_deg + i * 360.0 / n);
  } else {
    const int n = static_cast<int>(std::floor((r.to_deg - r.from_deg) / step + 1e-9));
    for (int i = 0; i <= n; ++i) v.push_back(r.from_deg + i * step);
    if (r.to_deg - v.back() > 1e-9) v.push_back(r.to_deg);
  }
  return v;
}

double Clamp(double x, const AngleRange& r) {
  return r.FullCircle() ? x : std::min(std::max(x, r.from_deg), r.to_deg);
}

double Wrap(double x, const AngleRange& r) {
  if (!r.FullCircle()) return x;
  double y = std::fmod(x - r.from_deg, 360.0);
  if (y < 0) y += 360.0;
  return r.from_deg + y;
}

struct Candidate {
  Position position;
  Eigen::MatrixXd info;  // relative units
};

// Modified Fedorov exchange from `design` (indices into `cand`).
void Exchange(const std::vector<Candidate>& cand, double ridge, Criterion& crit,
              std::vector<int>* design) {
  const int p = static_cast<int>(cand[0].info.rows());
  Eigen::MatrixXd m = ridge * Eigen::MatrixXd::Identity(p, p);
  for (int c : *design) m += cand[c].info;
  Eigen::MatrixXd trial(p, p);
  for (int pass = 0; pass < kMaxExchangePasses; ++pass) {
    bool improved = false;
    for (size_t i = 0; i < design->size(); ++i) {
      const Eigen::MatrixXd without = m - cand[(*design)[i]].info;
      double best = crit(m);
      int best_c = -1;
      for (size_t c = 0; c < cand.size(); ++c) {
        trial = without + cand[c].info;
        const double v = crit(trial);
        if (v > best + kExchangeGain * (1.0 + std::abs(best))) {
          best = v;
          best_c = static_cast<int>(c);
        }
      }
      if (best_c >= 0) {
        (*design)[i] = best_c;
        m = without + cand[best_c].info;
        improved = true;
      }
    }
    if (!improved) break;
  }
}

// BFGS on x = (tilt_0, rotary_0, tilt_1, ...) in degrees, minimising
// F = -criterion; positions stay within the ranges by clamping.
void Refine(const InfoModel& info, const DesignSearchOptions& o, Criterion& crit,
            std::vector<Position>* positions) {
  const int n = static_cast<int>(positions->size());
  const int dim = 2 * n;
  Eigen::VectorXd x(dim);
  for (int k = 0; k < n; ++k) {
    x[2 * k] = (*positions)[k].tilt_deg;
    x[2 * k + 1] = (*positions)[k].rotary_deg;
  }
  auto range = [&](int i) -> const AngleRange& { return i % 2 == 0 ? o.tilt : o.rotary; };
  auto clamp = [&](Eigen::VectorXd v) {
    for (int i = 0; i < dim; ++i) v[i] = Clamp(v[i], range(i));
    return v;
  };
  std::vector<Eigen::MatrixXd> parts(n);
  auto set_parts = [&](const Eigen::VectorXd& v) {
    for (int k = 0; k < n; ++k) parts[k] = info.At(v[2 * k], v[2 * k + 1]);
  };
  auto total = [&]() {
    Eigen::MatrixXd m = parts[0];
    for (int k = 1; k < n; ++k) m += parts[k];
    return m;
  };
  // Value and gradient at v (parts must hold v's contributions).
  auto value_grad = [&](const Eigen::VectorXd& v, Eigen::VectorXd* g) {
    const Eigen::MatrixXd m = total();
    const double f = -crit(m);
    for (int i = 0; i < dim && g != nullptr; ++i) {
      const int k = i / 2;
      Eigen::VectorXd vp = v, vm = v;
      vp[i] += kGradientStepDeg;
      vm[i] -= kGradientStepDeg;
      const Eigen::MatrixXd base = m - parts[k];
      const double fp = -crit(base + info.At(vp[2 * k], vp[2 * k + 1]));
      const double fm = -crit(base + info.At(vm[2 * k], vm[2 * k + 1]));
      (*g)[i] = (fp - fm) / (2.0 * kGradientStepDeg);
    }
    return f;
  };
  set_parts(x);
  Eigen::VectorXd g(dim);
  double f = value_grad(x, &g);
  if (!std::isfinite(f) || !g.allFinite()) return;
  // Initial inverse Hessian: a first step of at most half a grid step.
  const double gmax = std::max(g.cwiseAbs().maxCoeff(), 1e-300);
  Eigen::MatrixXd h = Eigen::MatrixXd::Identity(dim, dim) * (0.5 * o.grid_step_deg / gmax);
  for (int it = 0; it < kMaxBfgsIterations; ++it) {
    Eigen::VectorXd d = -h * g;
    if (g.dot(d) >= 0.0) {  // not a descent direction: restart from steepest descent
      h = Eigen::MatrixXd::Identity(dim, dim) * (0.5 * o.grid_step_deg / gmax);
      d = -h * g;
    }
    double alpha = 1.0;
    Eigen::VectorXd xn;
    double fn = 0.0;
    bool accepted = false;
    for (int ls = 0; ls < 40; ++ls, alpha *= 0.5) {
      xn = clamp(x + alpha * d);
      set_parts(xn);
      fn = value_grad(xn, nullptr);
      if (std::isfinite(fn) && fn <= f + 1e-4 * g.dot(xn - x)) {
        accepted = true;
        break;
      }
    }
    if (!accepted) {
      set_parts(x);
      break;
    }
    Eigen::VectorXd gn(dim);
    fn = value_grad(xn, &gn);
    const Eigen::VectorXd s = xn - x, y = gn - g;
    const double sy = s.dot(y);
    x = xn;
    const double df = f - fn;
    f = fn;
    g = gn;
    if (sy > 1e-300) {
      const Eigen::VectorXd hy = h * y;
      h += ((sy + y.dot(hy)) / (sy * sy)) * (s * s.transpose()) -
           (hy * s.transpose() + s * hy.transpose()) / sy;
    }
    if (s.cwiseAbs().maxCoeff() < kStepToleranceDeg || df < 1e-15 * (1.0 + std::abs(f))) break;
  }
  for (int k = 0; k < n; ++k) (*positions)[k] = {x[2 * k], x[2 * k + 1]};
}

double LogDetFile(const std::vector<Position>& positions, const DesignModel& model) {
  const Eigen::MatrixXd m = DesignInformation(positions, model);
  Eigen::LLT<Eigen::MatrixXd> llt(m);
  if (llt.info() != Eigen::Success) return kNegInf;
  double s = 0.0;
  for (int i = 0; i < m.rows(); ++i) s += 2.0 * std::log(llt.matrixLLT()(i, i));
  return s;
}

std::string FreeList(const DesignModel& model) {
  std::string s;
  for (ParamId id : model.FreeParams()) s += (s.empty() ? "" : ", ") + std::string(ParamName(id));
  return s;
}

Expected<DesignSearchResult> SearchEight(const DesignModel& model, const DesignSearchOptions& o) {
  const int p = static_cast<int>(model.FreeParams().size());
  Criterion crit(o.criterion, p);
  const InfoModel info{model, RelativeScale(model)};
  auto value = [&](double t1) {
    Eigen::MatrixXd m = Eigen::MatrixXd::Zero(p, p);
    for (const Position& q : EightPositionScheme(t1).positions)
      m += info.At(q.tilt_deg, q.rotary_deg);
    return crit(m);
  };
  const std::vector<double> grid = GridValues(o.tilt, o.grid_step_deg);
  double best_t = grid[0], best_v = kNegInf;
  for (double t : grid) {
    const double v = value(t);
    if (v > best_v) {
      best_v = v;
      best_t = t;
    }
  }
  if (!std::isfinite(best_v)) {
    return Unobservable("no eight-position design with t1 in the tilt range makes all of " +
                        FreeList(model) + " observable");
  }
  if (o.refine) {
    // Golden section on [best - step, best + step] within the range.
    double a = best_t - o.grid_step_deg, b = best_t + o.grid_step_deg;
    if (!o.tilt.FullCircle()) {
      a = std::max(a, o.tilt.from_deg);
      b = std::min(b, o.tilt.to_deg);
    }
    const double t = GoldenSectionMax(value, a, b, 1e-10);
    if (value(t) >= best_v) best_t = t;
  }
  DesignSearchResult out;
  out.scheme = EightPositionScheme(Wrap(best_t, o.tilt));
  out.scheme.name = std::string("optimal_eight_") + DesignCriterionName(o.criterion);
  out.objective = value(best_t);
  out.log_det = LogDetFile(out.scheme.positions, model);
  out.starts_run = 1;
  out.starts_full_rank = 1;
  return out;
}

}  // namespace

Expected<DesignCriterion> ParseDesignCriterion(const std::string& s) {
  if (s == "D" || s == "d") return DesignCriterion::kD;
  if (s == "A" || s == "a") return DesignCriterion::kA;
  if (s == "E" || s == "e") return DesignCriterion::kE;
  return InvalidInput("unknown design criterion '" + s + "' (expected D, A or E)");
}

const char* DesignCriterionName(DesignCriterion c) {
  switch (c) {
    case DesignCriterion::kA:
      return "A";
    case DesignCriterion::kE:
      return "E";
    default:
      return "D";
  }
}

double DesignCandidateCount(const DesignSearchOptions& o) {
  if (!(o.grid_step_deg > 0.0) || !std::isfinite(o.grid_step_deg)) return kInfCount;
  const double t = GridCount(o.tilt, o.grid_step_deg);
  return o.structure == DesignStructure::kEight ? t : t * GridCount(o.rotary, o.grid_step_deg);
}

Status DesignSearchOptions::Validate() const {
  std::vector<std::string> e;
  if (num_positions < 1 || num_positions > limits::kMaxDesignPositions)
    e.push_back("the number of positions (" + std::to_string(num_positions) +
                ") is out of range (1.." + std::to_string(limits::kMaxDesignPositions) + ")");
  if (structure == DesignStructure::kEight && num_positions != 8)
    e.push_back("the eight structure has 8 positions, not " + std::to_string(num_positions));
  for (const auto& [name, r] :
       {std::pair<const char*, AngleRange>{"tilt", tilt}, {"rotary", rotary}}) {
    if (!std::isfinite(r.from_deg) || !std::isfinite(r.to_deg) || r.to_deg < r.from_deg ||
        std::abs(r.from_deg) > limits::kMaxSweepAbsDeg ||
        std::abs(r.to_deg) > limits::kMaxSweepAbsDeg)
      e.push_back(std::string(name) + " range: expected FROM <= TO, finite, in degrees within +-" +
                  FormatDouble(limits::kMaxSweepAbsDeg));
  }
  if (!(grid_step_deg > 0.0) || grid_step_deg > 360.0) {
    e.push_back("grid step must be in (0, 360] degrees");
  } else if (e.empty() && DesignCandidateCount(*this) > limits::kMaxDesignCandidates) {
    e.push_back("grid step " + FormatDouble(grid_step_deg) + " deg gives " +
                FormatDouble(DesignCandidateCount(*this)) + " candidates; the limit is " +
                std::to_string(limits::kMaxDesignCandidates) +
                " (a coarser step or narrower ranges)");
  }
  if (e.empty() && structure == DesignStructure::kFree &&
      static_cast<double>(starts) * num_positions * DesignCandidateCount(*this) >
          limits::kMaxDesignWork) {
    e.push_back(
        "the search is too large: " + std::to_string(starts) + " starts (--starts) x " +
        std::to_string(num_positions) + " positions (--positions) x " +
        FormatDouble(DesignCandidateCount(*this)) + " candidates (--grid-step) = " +
        FormatDouble(static_cast<double>(starts) * num_positions * DesignCandidateCount(*this)) +
        "; the limit is " + std::to_string(static_cast<long long>(limits::kMaxDesignWork)));
  }
  if (starts < 1 || starts > limits::kMaxDesignStarts)
    e.push_back("starts (" + std::to_string(starts) + ") is out of range (1.." +
                std::to_string(limits::kMaxDesignStarts) + ")");
  if (!e.empty()) return InvalidInput(JoinLines(e));
  return Status::Ok();
}

Expected<DesignSearchResult> OptimizeDesign(const DesignModel& model,
                                            const DesignSearchOptions& o) {
  Status valid = model.Validate();
  if (!valid.ok()) return valid;
  valid = o.Validate();
  if (!valid.ok()) return valid;
  const std::vector<ParamId> free = model.FreeParams();
  const int p = static_cast<int>(free.size());
  const int n = o.num_positions;
  if (p > 3 * n) {
    return InvalidInput(std::to_string(n) + " positions give " + std::to_string(3 * n) +
                        " readings, fewer than the " + std::to_string(p) + " free parameters (" +
                        FreeList(model) + "): no design can make them " +
                        "observable; use at least " + std::to_string((p + 2) / 3) +
                        " positions or free fewer parameters");
  }
  if (o.structure == DesignStructure::kEight) return SearchEight(model, o);

  const InfoModel info{model, RelativeScale(model)};
  std::vector<Candidate> cand;
  for (double t : GridValues(o.tilt, o.grid_step_deg)) {
    for (double r : GridValues(o.rotary, o.grid_step_deg)) {
      cand.push_back({{t, r}, info.At(t, r)});
    }
  }
  Eigen::MatrixXd mean_info = Eigen::MatrixXd::Zero(p, p);
  for (const Candidate& c : cand) mean_info += c.info;
  const double ridge = kExchangeRidge * mean_info.trace() / p / cand.size() * n;

  Criterion crit(o.criterion, p);
  NormalRng rng(o.seed);
  DesignSearchResult best;
  best.objective = kNegInf;
  for (int s = 0; s < o.starts; ++s) {
    std::vector<int> design(n);
    for (int& d : design) d = static_cast<int>(rng.Next() % cand.size());
    Exchange(cand, ridge, crit, &design);
    std::vector<Position> positions;
    for (int d : design) positions.push_back(cand[d].position);
    if (o.refine) Refine(info, o, crit, &positions);
    Eigen::MatrixXd m = Eigen::MatrixXd::Zero(p, p);
    for (const Position& q : positions) m += info.At(q.tilt_deg, q.rotary_deg);
    const double v = crit(m);
    ++best.starts_run;
    if (o.progress) o.progress(s + 1, o.starts);
    auto a = AnalyzeDesign(positions, model);
    if (!a.ok()) return a.status();
    if (!a->FullRank()) continue;
    ++best.starts_full_rank;
    if (v > best.objective) {
      best.objective = v;
      best.scheme.positions = positions;
    }
  }
  if (best.starts_full_rank == 0) {
    return Unobservable("no design of " + std::to_string(n) +
                        " positions found in the table's ranges makes all of " + FreeList(model) +
                        " observable (" + std::to_string(o.starts) +
                        " starts); add positions, widen the ranges or free fewer parameters");
  }
  for (Position& q : best.scheme.positions) {
    q.tilt_deg = Wrap(q.tilt_deg, o.tilt);
    q.rotary_deg = Wrap(q.rotary_deg, o.rotary);
  }
  std::sort(best.scheme.positions.begin(), best.scheme.positions.end(),
            [](const Position& a, const Position& b) {
              return a.tilt_deg != b.tilt_deg ? a.tilt_deg < b.tilt_deg
                                              : a.rotary_deg < b.rotary_deg;
            });
  best.scheme.name = std::string("optimal_") + DesignCriterionName(o.criterion) + "_" +
                     std::to_string(n) + "_positions";
  best.log_det = LogDetFile(best.scheme.positions, model);
  return best;
}

Expected<DesignSearchResult> SmallestObservableDesign(const DesignModel& model,
                                                      const DesignSearchOptions& options,
                                                      int max_positions) {
  const int p = static_cast<int>(model.FreeParams().size());
  if (max_positions > limits::kMaxDesignPositions) {
    return InvalidInput("the largest number of positions tried (" + std::to_string(max_positions) +
                        ") is out of range (.." + std::to_string(limits::kMaxDesignPositions) +
                        ")");
  }
  std::string last;
  const int first = (p + 2) / 3;
  for (int n = first; n <= max_positions; ++n) {
    DesignSearchOptions o = options;
    o.num_positions = n;
    if (options.progress) {  // the starts of every N tried (the search may end early)
      const int64_t before = static_cast<int64_t>(n - first) * options.starts;
      const int64_t total = static_cast<int64_t>(max_positions - first + 1) * options.starts;
      o.progress = [&options, before, total](int64_t done, int64_t) {
        options.progress(before + done, total);
      };
    }
    auto r = OptimizeDesign(model, o);
    if (r.ok()) return r;
    if (r.status().code() != StatusCode::kUnobservable) return r.status();
    last = r.status().message();
  }
  return Unobservable("no design of up to " + std::to_string(max_positions) +
                      " positions makes all of " + FreeList(model) + " observable" +
                      (last.empty() ? "" : ": " + last));
}

}  // namespace abical
