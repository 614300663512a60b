// The diagnostics every estimator ends with (estimation/diagnostics.h): the
// warnings on chi2, few dof, sigma from the residuals, small samples, sigma
// against the predicted, outliers; the data's and the conditioning warning.
#include "estimation/diagnostics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "estimation/linear_fit.h"
#include "model/observability.h"
#include "noise/observation_noise.h"
#include "util/io_util.h"

namespace abical {
namespace {

std::string F(double v) { return FormatDouble(v); }

// P(|T| <= t) for Student's t with nu dof (nu may be fractional, as dof / 3
// is): with x = sqrt(nu) tan(u) it is 2 c sqrt(nu) times the integral of
// cos(u)^(nu - 1) from 0 to atan(t / sqrt(nu)), by Simpson's rule.
double StudentTCoverage(double t, double nu) {
  const int steps = 200;
  const double end = std::atan(t / std::sqrt(nu)), h = end / steps;
  const double c = std::exp(std::lgamma(0.5 * (nu + 1.0)) - std::lgamma(0.5 * nu)) /
                   std::sqrt(3.14159265358979323846);
  auto f = [&](double u) { return std::pow(std::cos(u), nu - 1.0); };
  double sum = f(0.0) + f(end);
  for (int k = 1; k < steps; ++k) sum += (k % 2 ? 4.0 : 2.0) * f(k * h);
  return std::min(1.0, 2.0 * c * sum * h / 3.0);
}

// The t of a two-sided 95% interval for nu dof (bisection).
double StudentT95(double nu) {
  double lo = 1.0, hi = 1e4;
  for (int it = 0; it < 60; ++it) {
    const double mid = std::sqrt(lo * hi);
    (StudentTCoverage(mid, nu) < 0.95 ? lo : hi) = mid;
  }
  return std::sqrt(lo * hi);
}

// Residuals per observation: 3 for a position, 1 for a still interval's norm.
double ResidualsPerItem(const std::string& item) { return item == "position" ? 3.0 : 1.0; }

// Few residual dof: chi2 and the outlier test can hardly see a misfit, and
// parameters added to the 12 (k2, turntable errors) fit it away.
void FewDofWarnings(const std::string& item, CalibrationResult* r) {
  const int dof = r->fit.dof;
  int added = 0;
  std::string names;
  for (ParamId id : r->estimated) {
    if (Index(id) < kNumTriadLinear) continue;
    ++added;
    names += (names.empty() ? "" : ", ") + std::string(ParamName(id));
  }
  const int base = dof + added;
  if (added > 0 && 2 * added > base) {
    r->warnings.push_back("the " + std::to_string(added) + " parameter(s) added to the model (" +
                          names + ") take " + std::to_string(added) + " of the " +
                          std::to_string(base) + " residual degrees of freedom the " +
                          "model leaves without them: they can fit away a misfit, and every "
                          "sigma rests on " +
                          std::to_string(dof) + " dof; add " + item + "s");
  } else if (dof > 0 && dof <= 3) {
    r->warnings.push_back("only " + std::to_string(dof) + " residual degree(s) of freedom (" +
                          std::to_string(r->fit.positions) + " " + item + "s, " +
                          std::to_string(r->estimated.size()) +
                          " parameters): chi2 and the "
                          "outlier test can hardly see a misfit; add " +
                          item + "s");
  }
}

// Sigma from the residuals (one averaged row per position): chi2 = dof by
// construction, and the errors follow Student's t with the per-axis dof.
void ResidualSigmaWarning(const std::string& item, CalibrationResult* r) {
  if (r->fit.sigma_source != "residuals" || r->fit.dof <= 0) return;
  const double nu = r->fit.dof / ResidualsPerItem(item);
  std::string t_part;
  if (nu > 2.0) {
    t_part = "+-1.96 sigma covers " + F(std::round(1000.0 * StudentTCoverage(1.96, nu)) / 10.0) +
             "%, 95% needs +-" + F(std::round(100.0 * StudentT95(nu)) / 100.0) +
             " sigma, and the RMS of (estimate - truth)/sigma is " +
             F(std::round(100.0 * std::sqrt(nu / (nu - 2.0))) / 100.0);
  } else {
    t_part =
        "with so few the spread of (estimate - truth)/sigma is unbounded: these sigma "
        "are no standard deviations; 95% needs +-" +
        F(std::round(100.0 * StudentT95(nu)) / 100.0) + " sigma";
  }
  r->warnings.push_back(
      "one row per " + item + ": the noise is estimated from the residuals, so chi2 = " +
      "dof by construction and its p-value tests nothing; the errors follow Student's t with " +
      F(std::round(100.0 * nu) / 100.0) + " dof per axis: " + t_part +
      "; give the raw samples (or their scatter) for sigma that do not depend on the fit");
}

// Positions weighted by the pooled scatter (noise.h, kMinSamplesForOwnScatter).
void SmallSampleWarning(const std::string& item, CalibrationResult* r) {
  if (r->fit.sigma_source != "scatter") return;
  int few = 0;
  long fewest = 0;
  for (const auto& p : r->residuals) {
    if (p.count >= 2 && p.count < kMinSamplesForOwnScatter) {
      fewest = few == 0 ? p.count : std::min(fewest, p.count);
      ++few;
    }
  }
  if (few == 0) return;
  r->warnings.push_back(std::to_string(few) + " of " + std::to_string(r->residuals.size()) + " " +
                        item + "s have fewer than " + std::to_string(kMinSamplesForOwnScatter) +
                        " samples (fewest " + std::to_string(fewest) +
                        "): too few for their own scatter, they are weighted by the "
                        "scatter pooled over every " +
                        item +
                        ", which assumes the same noise at each; the "
                        "sigma hold when it is, or with " +
                        std::to_string(kMinSamplesForOwnScatter) + " samples or more per " + item);
}

}  // namespace

void FinishFitDiagnostics(const std::string& item, const std::string& chi2_hint,
                          CalibrationResult* r) {
  // A max with what the estimator set already (the thermal fit's joint one).
  const int p = static_cast<int>(r->cov_estimated.rows());
  if (r->cov_predicted.rows() == p) {
    for (int a = 0; a < p; ++a) {
      const double se = std::sqrt(r->cov_estimated(a, a));
      const double sp = std::sqrt(r->cov_predicted(a, a));
      if (sp > 0.0) r->sigma_rel_diff = std::max(r->sigma_rel_diff, std::abs(se / sp - 1.0));
    }
  }
  const FitInfo& f = r->fit;
  if (f.sigma_source != "residuals" && f.dof > 0 && f.p_value < 1e-3) {
    r->warnings.push_back("chi2 = " + F(f.chi2) + " for " + std::to_string(f.dof) + " dof (p = " +
                          F(f.p_value) + "): the residuals exceed the noise model; " + chi2_hint);
  }
  // The lower tail too: a noise model that overstates the noise passes
  // every outlier test and reports pessimistic sigma.
  if (f.sigma_source != "residuals" && f.dof > 0 && 1.0 - f.p_value < 1e-3) {
    r->warnings.push_back("chi2 = " + F(f.chi2) + " for " + std::to_string(f.dof) +
                          " dof is far below its dof (lower-tail p = " + F(1.0 - f.p_value) +
                          "): the noise model overstates the noise (angle_sigma_arcsec or "
                          "sigma_floor too large?), so the sigma are pessimistic");
  }
  FewDofWarnings(item, r);
  ResidualSigmaWarning(item, r);
  SmallSampleWarning(item, r);
  if (r->sigma_rel_diff > 0.05) {
    r->warnings.push_back("reported and predicted sigmas differ by up to " +
                          F(std::round(r->sigma_rel_diff * 1000) / 10) +
                          "%: the noise model or the data is wrong, or a robust loss has "
                          "down-weighted some " +
                          item + "s");
  }
  for (const auto& res : r->residuals) {
    if (res.outlier) {
      r->warnings.push_back(item + " '" + res.label + "' is an outlier: studentised residual " +
                            F(std::round(res.norm * 100) / 100) + " sigma");
    }
  }
}

std::vector<std::string> DatasetWarnings(const Dataset& data) {
  std::vector<std::string> w;
  bool all_small = true, any_nonzero = false;
  for (const auto& p : data.positions) {
    all_small &= std::abs(p.tilt_deg) <= 2.0 * kPi && std::abs(p.rotary_deg) <= 2.0 * kPi;
    any_nonzero |= p.tilt_deg != 0.0 || p.rotary_deg != 0.0;
  }
  if (all_small && any_nonzero && data.positions.size() >= 4) {
    w.push_back(data.source +
                ": every tilt_deg and rotary_deg is within +-2*pi: are the angles in radians? "
                "They are read as degrees");
  }
  return w;
}

std::string ConditioningWarning(const RankAnalysis& whitened, const CalibrationResult& r) {
  if (whitened.num_params == 0 || !(whitened.condition_number > kIllConditionedThreshold)) {
    return "";
  }
  // The combination's main parameters only.
  NullDirection main;
  std::string sigmas;
  for (const auto& [id, w] : whitened.weakest.components) {
    if (std::abs(w) < 0.1) continue;
    main.components.push_back({id, w});
    char b[96];
    const ParamId p = ParamFromIndex(id);
    std::snprintf(b, sizeof(b), "%s%s %.3g%s", sigmas.empty() ? "" : ", ", ParamName(p), r.Sigma(p),
                  IsAngle(p) ? " rad" : "");
    sigmas += b;
  }
  char c[160];
  std::snprintf(c, sizeof(c), "condition number %.3g of the whitened Jacobian exceeds %.3g",
                whitened.condition_number, kIllConditionedThreshold);
  return "the design is nearly singular: " + std::string(c) + "; weakest combination " +
         DescribeDirection(main) + "; sigma " + sigmas +
         " (file units): add positions that separate them";
}

}  // namespace abical
