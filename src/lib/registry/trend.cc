// The trend of each parameter over a unit's history (registry.h,
// docs/registry.md "Trend statistics"): weighted least squares of the value
// against time in years with each calibration's own sigma, the drift rate at
// the latest calibration, chi2 of no drift, and the crossing of the QA limit
// with its sigma by the delta method.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include <Eigen/Dense>

#include "abical/model.h"
#include "abical/registry.h"
#include "util/stats.h"

namespace abical {
namespace {

constexpr double kSecondsPerYear = 365.25 * 86400.0;

struct Point {
  double t;  // years from t0
  double y, sigma;
};

struct Fit {
  Eigen::VectorXd coef;
  Eigen::MatrixXd cov;
  double chi2 = 0.0;
  bool ok = false;
};

Fit WeightedPolyFit(const std::vector<Point>& pts, int order) {
  const int n = static_cast<int>(pts.size()), m = order + 1;
  Fit f;
  if (n < m) return f;
  Eigen::MatrixXd A(n, m);
  Eigen::VectorXd b(n);
  for (int i = 0; i < n; ++i) {
    const double w = 1.0 / pts[i].sigma;
    double tk = 1.0;
    for (int k = 0; k < m; ++k, tk *= pts[i].t) A(i, k) = w * tk;
    b(i) = w * pts[i].y;
  }
  // Column-pivoted QR: the normal matrix of times in years is well scaled
  // around t0, and a rank test tells distinct times from too few.
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
  qr.setThreshold(1e-10);
  if (qr.rank() < m) return f;
  f.coef = qr.solve(b);
  const Eigen::MatrixXd N = A.transpose() * A;
  f.cov = N.inverse();
  f.chi2 = (A * f.coef - b).squaredNorm();
  f.ok = f.coef.allFinite() && f.cov.allFinite();
  return f;
}

double Poly(const std::vector<double>& c, double t) {
  double v = 0.0, tk = 1.0;
  for (double ck : c) {
    v += ck * tk;
    tk *= t;
  }
  return v;
}

double PolyDerivative(const std::vector<double>& c, double t) {
  double v = 0.0, tk = 1.0;
  for (size_t k = 1; k < c.size(); ++k, tk *= t) v += static_cast<double>(k) * c[k] * tk;
  return v;
}

double Quadratic(const std::vector<std::vector<double>>& cov, const std::vector<double>& g) {
  double v = 0.0;
  for (size_t i = 0; i < g.size(); ++i) {
    for (size_t j = 0; j < g.size(); ++j) v += g[i] * cov[i][j] * g[j];
  }
  return v;
}

// The roots of poly(t) = level after t_from, smallest first.
std::vector<double> RootsAfter(const std::vector<double>& c, double level, double t_from) {
  std::vector<double> roots;
  const double a0 = c[0] - level, a1 = c.size() > 1 ? c[1] : 0.0, a2 = c.size() > 2 ? c[2] : 0.0;
  if (a2 == 0.0) {
    if (a1 != 0.0) roots.push_back(-a0 / a1);
  } else {
    const double disc = a1 * a1 - 4.0 * a2 * a0;
    if (disc >= 0.0) {
      // The numerically stable pair.
      const double q = -0.5 * (a1 + std::copysign(std::sqrt(disc), a1));
      roots.push_back(q / a2);
      if (q != 0.0) roots.push_back(a0 / q);
    }
  }
  std::vector<double> out;
  for (double r : roots) {
    if (std::isfinite(r) && r > t_from) out.push_back(r);
  }
  std::sort(out.begin(), out.end());
  return out;
}

// The crossing of a limit after the latest calibration and its sigma: the
// crossing time tau solves p(tau; theta) = L, so d tau / d theta_k =
// -tau^k / p'(tau) and var(tau) = g' C g (the delta method).
void FindCrossing(const QaLimit& lim, double t_last, ParamTrend* tr) {
  const double now = Poly(tr->coef, t_last);
  if ((lim.HasMax() && now > lim.max) || (lim.HasMin() && now < lim.min)) {
    tr->crossing = Crossing::kOutside;
    tr->crossing_limit = lim.HasMax() && now > lim.max ? "max" : "min";
    tr->limit_value = tr->crossing_limit == "max" ? lim.max : lim.min;
    tr->crossing_epoch = tr->latest_epoch;
    return;
  }
  double best = INFINITY;
  for (const char* which : {"max", "min"}) {
    const bool is_max = which[1] == 'a';
    if (is_max ? !lim.HasMax() : !lim.HasMin()) continue;
    const double level = is_max ? lim.max : lim.min;
    const auto roots = RootsAfter(tr->coef, level, t_last);
    if (!roots.empty() && roots[0] < best) {
      best = roots[0];
      tr->crossing_limit = which;
      tr->limit_value = level;
    }
  }
  if (!std::isfinite(best)) {
    tr->crossing = Crossing::kNone;
    return;
  }
  const double slope = PolyDerivative(tr->coef, best);
  std::vector<double> g(tr->coef.size());
  double tk = 1.0;
  for (size_t k = 0; k < g.size(); ++k, tk *= best) g[k] = -tk / slope;
  tr->crossing = Crossing::kAhead;
  tr->crossing_epoch = tr->t0_epoch + best * kSecondsPerYear;
  tr->crossing_sigma_years = std::sqrt(std::max(0.0, Quadratic(tr->cov, g)));
}

void SetOf(const Fit& f, ParamTrend* tr) {
  tr->order = static_cast<int>(f.coef.size()) - 1;
  tr->coef.assign(f.coef.data(), f.coef.data() + f.coef.size());
  tr->cov.assign(f.coef.size(), std::vector<double>(f.coef.size()));
  for (int i = 0; i < f.cov.rows(); ++i) {
    for (int j = 0; j < f.cov.cols(); ++j) tr->cov[i][j] = f.cov(i, j);
  }
}

// One parameter's trend; false (and a note) when the history cannot give one.
bool TrendOf(ParamId id, const std::vector<RegistryRecord>& history, const TrendOptions& o,
             const TrendResult& t, ParamTrend* tr, std::string* note) {
  std::vector<Point> pts;
  std::vector<double> epochs;
  for (const RegistryRecord& r : history) {
    const RegistryParam* p = r.Find(id);
    if (p == nullptr || !(p->sigma > 0.0) || !std::isfinite(p->value)) continue;
    pts.push_back({0.0, p->value, p->sigma});
    epochs.push_back(static_cast<double>(r.run_epoch));
  }
  if (pts.size() < 2) return false;
  double sw = 0.0, swt = 0.0, swy = 0.0;
  for (size_t i = 0; i < pts.size(); ++i) {
    const double w = 1.0 / (pts[i].sigma * pts[i].sigma);
    sw += w;
    swt += w * epochs[i];
    swy += w * pts[i].y;
  }
  tr->id = id;
  tr->points = static_cast<int>(pts.size());
  tr->t0_epoch = swt / sw;
  tr->latest_epoch = *std::max_element(epochs.begin(), epochs.end());
  for (size_t i = 0; i < pts.size(); ++i) pts[i].t = (epochs[i] - tr->t0_epoch) / kSecondsPerYear;
  const double mean = swy / sw;
  for (const Point& p : pts) tr->chi2_no_drift += std::pow((p.y - mean) / p.sigma, 2);
  tr->dof_no_drift = tr->points - 1;
  tr->p_no_drift = Chi2SurvivalFunction(tr->chi2_no_drift, tr->dof_no_drift);

  Fit lin = WeightedPolyFit(pts, 1);
  if (!lin.ok) {
    *note = std::string(ParamName(id)) + ": no trend: its calibrations are all at one time";
    return false;
  }
  Fit use = lin;
  // Auto: a line unless the history rejects it (its chi2 p below
  // linear_reject_p) and the curvature is significant. A curvature fitted to
  // noise extrapolates badly (the crossing date), so both must hold.
  const int lin_dof = tr->points - 2;
  const bool line_rejected =
      lin_dof > 0 && Chi2SurvivalFunction(lin.chi2, lin_dof) < o.linear_reject_p;
  const bool quad_allowed =
      o.order == 2 || (o.order == 0 && tr->points >= o.quadratic_min_points && line_rejected);
  if (quad_allowed && tr->points >= 3) {
    Fit quad = WeightedPolyFit(pts, 2);
    if (quad.ok &&
        (o.order == 2 || std::abs(quad.coef(2)) >= o.curvature_z * std::sqrt(quad.cov(2, 2))))
      use = quad;
  }
  SetOf(use, tr);
  tr->chi2_fit = use.chi2;
  tr->dof_fit = tr->points - static_cast<int>(tr->coef.size());
  tr->p_fit = tr->dof_fit > 0 ? Chi2SurvivalFunction(tr->chi2_fit, tr->dof_fit) : 1.0;
  const double t_last = (tr->latest_epoch - tr->t0_epoch) / kSecondsPerYear;
  std::vector<double> g = {0.0, 1.0};
  if (tr->order == 2) g.push_back(2.0 * t_last);
  tr->rate = PolyDerivative(tr->coef, t_last);
  tr->rate_sigma = std::sqrt(std::max(0.0, Quadratic(tr->cov, g)));
  const double axis = AxisScaleOf(id, t.people_axes);
  tr->rate_people = PeopleChangeOf(id, tr->rate, tr->rate_sigma, axis, t.nominal_scale);
  if (tr->dof_fit > 0 && tr->p_fit < 1e-3) {
    *note = std::string(ParamName(id)) + ": the " + (tr->order == 2 ? "quadratic" : "linear") +
            " trend does not describe the history (chi2 p = " + std::to_string(tr->p_fit) +
            "): its sigmas are too small";
  }
  const auto lim = o.limits.find(id);
  if (lim != o.limits.end() && (lim->second.HasMin() || lim->second.HasMax())) {
    FindCrossing(lim->second, t_last, tr);
    // A date from a rate indistinguishable from zero is noise: not predicted.
    if (tr->crossing == Crossing::kAhead &&
        !(std::abs(tr->rate) >= o.significance_z * tr->rate_sigma))
      tr->crossing = Crossing::kNotSignificant;
  }
  return true;
}

std::string Years(double y) {
  char b[64];
  std::snprintf(b, sizeof(b), "%.2f years", y);
  return b;
}

void Advise(const TrendOptions& o, TrendResult* t) {
  t->interval_years = NAN;
  bool any_limit = false;
  for (const ParamTrend& p : t->params) {
    if (p.crossing == Crossing::kNoLimit) continue;  // kNotSignificant, kNone: no date
    any_limit = true;
    double years = NAN;
    if (p.crossing == Crossing::kOutside) years = 0.0;
    if (p.crossing == Crossing::kAhead) {
      years = (p.crossing_epoch - t->latest_epoch) / kSecondsPerYear -
              o.advice_k * p.crossing_sigma_years;
    }
    if (std::isfinite(years) && !(years >= t->interval_years)) {
      t->interval_years = std::max(0.0, years);
      t->interval_param = ParamName(p.id);
    }
  }
  if (!any_limit) {
    t->advice = "no QA limits given (--config): no date is predicted";
  } else if (std::isnan(t->interval_years)) {
    t->advice = "no parameter has a significant drift toward its QA limit: keep the lab's interval";
  } else {
    char k[32];
    std::snprintf(k, sizeof(k), "%g", o.advice_k);
    if (t->interval_years <= 0.0) {
      t->advice = "recalibrate now: " + t->interval_param +
                  " is predicted beyond its QA limit, or within " + k + " sigma of it";
    } else {
      t->advice = "recalibrate within " + Years(t->interval_years) + " (by " +
                  FormatUtcDate(t->latest_epoch + t->interval_years * kSecondsPerYear) +
                  "): " + t->interval_param + " is predicted to reach its QA limit " + k +
                  " sigma later";
    }
  }
}

}  // namespace

double ParamTrend::Predict(double epoch) const {
  return Poly(coef, (epoch - t0_epoch) / kSecondsPerYear);
}

double ParamTrend::PredictSigma(double epoch) const {
  const double t = (epoch - t0_epoch) / kSecondsPerYear;
  std::vector<double> g(coef.size());
  double tk = 1.0;
  for (size_t k = 0; k < g.size(); ++k, tk *= t) g[k] = tk;
  return std::sqrt(std::max(0.0, Quadratic(cov, g)));
}

Expected<TrendResult> ComputeTrend(const std::string& serial,
                                   const std::vector<RegistryRecord>& history,
                                   const TrendOptions& o) {
  if (history.size() < 2) {
    return InvalidInput("serial '" + serial +
                        "': a trend needs at least 2 calibrations, the registry has " +
                        std::to_string(history.size()));
  }
  if (o.order < 0 || o.order > 2) return InvalidInput("trend order must be 0 (auto), 1 or 2");
  TrendResult t;
  t.serial = serial;
  t.calibrations = static_cast<int>(history.size());
  const RegistryRecord* latest = &history[0];
  for (const RegistryRecord& r : history) {
    if (r.run_epoch >= latest->run_epoch) latest = &r;
  }
  t.latest_epoch = static_cast<double>(latest->run_epoch);
  t.nominal_scale = latest->nominal_scale;
  t.output_unit = latest->output_unit;
  for (const RegistryParam& p : latest->parameters) t.people_axes.Set(p.id, p.value);
  for (ParamId id : AllParams()) {
    ParamTrend tr;
    std::string note;
    if (TrendOf(id, history, o, t, &tr, &note)) t.params.push_back(std::move(tr));
    if (!note.empty()) t.notes.push_back(note);
  }
  Advise(o, &t);
  return t;
}

}  // namespace abical
