#include "abical/design.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <sstream>

#include <Eigen/Dense>

#include "noise/observation_noise.h"
#include "util/io_util.h"

namespace abical {
namespace {

// Alias entries below this (people's units per 1 ug/s) are rounding of exact
// zeros; printed as 0 (design.cc's kAliasChop for the turntable errors).
constexpr double kDriftAliasChop = 1e-9;

double Chop(double v) { return std::abs(v) < kDriftAliasChop ? 0.0 : v; }

// The alias per unit time offset: per[k][a] is the bias (people's units per
// 1 ug/s) in each free parameter that position k's reading on axis a puts in
// per second of its dt. The alias of an order is sum_s tau_s per[order[s]][a].
struct AliasBasis {
  std::vector<ParamId> free;
  std::vector<std::array<Eigen::VectorXd, 3>> per;
};

Expected<AliasBasis> Basis(const std::vector<Position>& positions, DesignModel model) {
  model.drift = false;
  if (Status v = model.Validate(); !v.ok()) return v;
  if (positions.empty()) return InvalidInput("the design has no positions");
  AliasBasis b;
  b.free = model.FreeParams();
  Calibration at;
  at.scale = {model.nominal_scale, model.nominal_scale, model.nominal_scale};
  const std::vector<Eigen::Matrix3d> cov =
      PlannedObservationNoise(positions, at, model.sigma, model.samples, model.angle_sigma_arcsec);
  std::vector<Eigen::Matrix3d> w(cov.size());
  for (size_t k = 0; k < cov.size(); ++k) {
    if (!SqrtInformation(cov[k], &w[k]))
      return InvalidInput("a position's planned noise is not positive definite");
  }
  const Eigen::MatrixXd all = WhitenedModelJacobian(positions, w, at);
  const int p = static_cast<int>(b.free.size());
  Eigen::MatrixXd jw(all.rows(), p);
  for (int c = 0; c < p; ++c) jw.col(c) = all.col(Index(b.free[c]));
  const auto qr = jw.colPivHouseholderQr();
  if (qr.rank() < p) {
    return InvalidInput(
        "the positions cannot estimate the model's free parameters: no drift alias (see the "
        "design's unobservable list)");
  }
  // G = (Jw' Jw)^-1 Jw': the least-squares map from whitened readings.
  const Eigen::MatrixXd g = qr.solve(Eigen::MatrixXd::Identity(jw.rows(), jw.rows()));
  const double unit_file = 1.0 / PeopleFactor(pid::kBiasXDt, model.nominal_scale);  // 1 ug/s
  Eigen::VectorXd to_people(p);
  for (int c = 0; c < p; ++c) to_people[c] = PeopleFactor(b.free[c], model.nominal_scale);
  for (size_t k = 0; k < positions.size(); ++k) {
    std::array<Eigen::VectorXd, 3> per;
    for (int a = 0; a < 3; ++a) {
      per[a] = (g.middleCols(3 * static_cast<int>(k), 3) * w[k].col(a) * unit_file)
                   .cwiseProduct(to_people);
    }
    b.per.push_back(per);
  }
  return b;
}

// Slot s's time about the mean, for n slots.
std::vector<double> SlotTimes(int n, const RunTiming& t) {
  std::vector<double> tau(n);
  for (int s = 0; s < n; ++s) tau[s] = (s - 0.5 * (n - 1)) * (t.dwell_s + t.move_s);
  return tau;
}

DriftAlias AliasOf(const AliasBasis& b, const std::vector<double>& tau,
                   const std::vector<int>& order) {
  DriftAlias out;
  out.free = b.free;
  const int p = static_cast<int>(b.free.size());
  for (int a = 0; a < 3; ++a) {
    Eigen::VectorXd sum = Eigen::VectorXd::Zero(p);
    for (size_t s = 0; s < order.size(); ++s) sum += tau[s] * b.per[order[s]][a];
    out.bias_people[a].assign(sum.data(), sum.data() + p);
    out.sum_sq += sum.squaredNorm();
    out.max_abs = std::max(out.max_abs, sum.cwiseAbs().maxCoeff());
  }
  return out;
}

// sum_sq only, without building the struct: the search's inner loop.
double SumSq(const AliasBasis& b, const std::vector<double>& tau, const std::vector<int>& order,
             Eigen::VectorXd* scratch) {
  double total = 0.0;
  for (int a = 0; a < 3; ++a) {
    scratch->setZero();
    for (size_t s = 0; s < order.size(); ++s) *scratch += tau[s] * b.per[order[s]][a];
    total += scratch->squaredNorm();
  }
  return total;
}

// Pairwise swaps, the best one at a time, until none lowers sum_sq.
void SwapDescent(const AliasBasis& b, const std::vector<double>& tau, std::vector<int>* order,
                 long* tried) {
  const int n = static_cast<int>(order->size());
  Eigen::VectorXd scratch(b.free.size());
  double best = SumSq(b, tau, *order, &scratch);
  for (int round = 0; round < 10 * n * n; ++round) {
    int bi = -1, bj = -1;
    double improved = best;
    for (int i = 0; i < n; ++i) {
      for (int j = i + 1; j < n; ++j) {
        std::swap((*order)[i], (*order)[j]);
        const double v = SumSq(b, tau, *order, &scratch);
        ++*tried;
        std::swap((*order)[i], (*order)[j]);
        if (v < improved * (1.0 - 1e-12)) {
          improved = v;
          bi = i;
          bj = j;
        }
      }
    }
    if (bi < 0) return;
    std::swap((*order)[bi], (*order)[bj]);
    best = improved;
  }
}

}  // namespace

Status RunTiming::Validate() const {
  if (!(dwell_s > 0.0) || !std::isfinite(dwell_s))
    return InvalidInput("--dwell-s must be a finite number of seconds > 0");
  if (!(move_s >= 0.0) || !std::isfinite(move_s))
    return InvalidInput("--move-s must be a finite number of seconds >= 0");
  return Status::Ok();
}

std::vector<Position> TimedPositions(const std::vector<Position>& positions,
                                     const RunTiming& timing) {
  std::vector<Position> out = positions;
  const std::vector<double> tau = SlotTimes(static_cast<int>(out.size()), timing);
  for (size_t k = 0; k < out.size(); ++k) out[k].dt_s = tau[k];
  return out;
}

Expected<DriftAlias> AnalyzeDriftAlias(const std::vector<Position>& timed,
                                       const DesignModel& model) {
  auto b = Basis(timed, model);
  if (!b.ok()) return b.status();
  std::vector<double> tau;
  std::vector<int> order;
  for (size_t k = 0; k < timed.size(); ++k) {
    tau.push_back(timed[k].dt_s);
    order.push_back(static_cast<int>(k));
  }
  return AliasOf(*b, tau, order);
}

Expected<DriftOrder> OrderForDrift(const Scheme& scheme, const RunTiming& timing,
                                   const DesignModel& model) {
  if (Status v = timing.Validate(); !v.ok()) return v;
  auto b = Basis(scheme.positions, model);
  if (!b.ok()) return b.status();
  const int n = static_cast<int>(scheme.positions.size());
  const std::vector<double> tau = SlotTimes(n, timing);
  DriftOrder out;
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  out.given = AliasOf(*b, tau, order);
  Eigen::VectorXd scratch(b->free.size());
  if (n <= kExhaustiveDriftOrder) {
    out.exhaustive = true;
    std::vector<int> best = order;
    double best_v = SumSq(*b, tau, order, &scratch);
    // Below this an order's alias is rounding (1e-10 of the given order's):
    // such orders tie, and the first found (the given one's neighbours) stays.
    const double rounding = 1e-20 * out.given.sum_sq;
    do {
      const double v = SumSq(*b, tau, order, &scratch);
      ++out.orders_tried;
      if (v < best_v * (1.0 - 1e-9) && best_v > rounding) {
        best_v = v;
        best = order;
      }
    } while (std::next_permutation(order.begin(), order.end()));
    order = best;
  } else {
    SwapDescent(*b, tau, &order, &out.orders_tried);
  }
  out.order = order;
  out.proposed = AliasOf(*b, tau, order);
  out.scheme.name = scheme.name + "_drift_order";
  for (int k : order) out.scheme.positions.push_back(scheme.positions[k]);
  return out;
}

std::string FormatDriftAlias(const DriftAlias& a, const std::string& title) {
  std::ostringstream o;
  char buf[160];
  o << title << "\n";
  std::snprintf(buf, sizeof(buf), "  %-16s %14s %14s %14s\n", "parameter", "bias_x_dt 1ug/s",
                "bias_y_dt 1ug/s", "bias_z_dt 1ug/s");
  o << buf;
  for (size_t c = 0; c < a.free.size(); ++c) {
    std::snprintf(buf, sizeof(buf), "  %-16s %14.6g %14.6g %14.6g  %s\n", ParamName(a.free[c]),
                  Chop(a.bias_people[0][c]), Chop(a.bias_people[1][c]), Chop(a.bias_people[2][c]),
                  PeopleUnit(a.free[c]));
    o << buf;
  }
  std::snprintf(buf, sizeof(buf), "  largest |alias|: %.6g per 1 ug/s\n", Chop(a.max_abs));
  o << buf;
  return o.str();
}

std::string DriftAliasYaml(const DriftAlias& a, int indent) {
  const std::string i0(indent, ' '), i1(indent + 2, ' ');
  std::ostringstream o;
  o << i0 << "alias_per_ug_s:   # bias in people's units per 1 ug/s of drift on each axis\n";
  for (int ax = 0; ax < 3; ++ax) {
    o << i1 << ParamName(DriftParams()[ax]) << ": {";
    for (size_t c = 0; c < a.free.size(); ++c) {
      o << (c ? ", " : "") << ParamName(a.free[c]) << ": "
        << FormatDouble(Chop(a.bias_people[ax][c]));
    }
    o << "}\n";
  }
  o << i0 << "alias_max_abs: " << FormatDouble(Chop(a.max_abs)) << "\n";
  return o.str();
}

}  // namespace abical
