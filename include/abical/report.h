/// \file
/// The text summary of a calibration for people: units people read (ug, ppm,
/// arcsec; model.h), each with its 1 sigma.
#ifndef ABICAL_REPORT_H_
#define ABICAL_REPORT_H_

#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "abical/calibrate.h"
#include "abical/model.h"
#include "abical/options.h"
#include "abical/qa.h"
#include "abical/result.h"
#include "abical/status.h"

namespace abical {

/// The text summary of `r` (what `abical calibrate` prints): model, positions
/// and samples, the parameter table in people's units with 1 sigma, residual
/// rms, per-sample sigma, chi2 and its p-value, the solver, the fitted
/// directions, the outlier positions, the unobserved turntable errors and the
/// number of warnings (the warnings themselves are not listed).
std::string FormatSummary(const CalibrationResult& r);

/// Parameter `id` of `r` and its 1 sigma in people's units (model.h): "2100.3
/// ug", "+49.2 ppm", "2.55 arcsec".
PeopleValue ToPeopleUnits(const CalibrationResult& r, ParamId id);
/// What `value` of parameter `id` would read as in `r`'s people's units (a QA
/// limit, say): a bias or k2 at `r`'s scale of its axis.
PeopleValue ToPeopleUnitsAt(const CalibrationResult& r, ParamId id, double value);

/// A position's fitted gravity direction (gravity_norm) for people:
/// "(+0.57735, -0.57735, +0.57735)".
std::string FormatDirection(const Eigen::Vector3d& d);

}  // namespace abical

// =============================================================================
/// \file
/// \details The calibration report for people: one self-contained HTML page (inline
/// CSS, inline SVG, no external resources) with the parameter table in the
/// units people read (ug, ppm, arcsec) and 1 sigma, K and K^-1 with their
/// sigmas, the correlation matrix as a heat map, the residuals per position
/// (table and plot), the fit diagnostics, the warnings and pass/fail against
/// the config's QA limits (qa.NAME.min/max, file units).
///
/// The plots are SVG drawn by abical itself (no other program is run, and no
/// string from an input is interpreted: everything is XML-escaped and renders
/// literally). Without plots (plots = false, or no residuals) the page keeps
/// every table and says why; the reason is also in Report::notes.
// =============================================================================
namespace abical {

struct MonteCarloSummary;  ///< calibrate.h

/// What RenderReport puts on the page besides the result itself.
struct ReportOptions {
  /// A config's qa section: qa.NAME.min/max, file units. Default empty: no
  /// limit checks.
  std::map<ParamId, QaLimit> limits;
  /// Where the limits came from (for the page). Default "".
  std::string limits_source;
  /// The rest of the verdict's inputs (qa.h): the policy and the config's
  /// units; `limits` and `limits_source` above override qa.limits and
  /// qa.limits_source. Default: QaInputs' defaults (no config).
  QaInputs qa;
  /// The result file's name (for the page). Default "".
  std::string result_source;
  /// Draw the plots; false: none (the page says so). Default true.
  bool plots = true;
  /// The page's title and heading. Default "abical calibration report".
  std::string title = "abical calibration report";
  /// A split check of the same log: its own section and a verdict item.
  /// Default nullptr (none).
  const SplitCheck* split_check = nullptr;
  /// gravity_norm results: the local gravity the fit used (gravity.local, in
  /// the result's gravity unit), for |a| - g per still interval. Default NaN:
  /// assumed 1.
  double gravity_local = NAN;
  /// A Monte Carlo of the same plan (abical montecarlo ... -o MC.yaml): its
  /// own section and a verdict item, as the split check. It must have
  /// estimated the result's parameters (CheckMonteCarloFor). Default nullptr
  /// (none).
  const MonteCarloSummary* monte_carlo = nullptr;
  /// The change since the previous calibration of the same unit (report
  /// --against-registry): its own section. Default nullptr (none).
  const DriftReport* previous = nullptr;
  /// Which calibration `previous` was (for the page). Default "".
  std::string previous_source;
};

/// OK when `mc` estimated the same parameters with the same model as `r`;
/// otherwise "MC_SOURCE: the Monte Carlo estimated ..., the result ...".
Status CheckMonteCarloFor(const CalibrationResult& r, const MonteCarloSummary& mc,
                          const std::string& mc_source);

/// A rendered report: the page and the QA verdict it shows.
struct Report {
  std::string html;                ///< the whole self-contained page
  std::vector<QaCheck> checks;     ///< one per parameter with a min or max limit
  QaVerdict verdict;               ///< every check (qa.h); checks == verdict.limits
  std::vector<std::string> notes;  ///< e.g. "plots missing: plots were not requested"
  bool QaPassed() const;           ///< the verdict passes
};

/// Renders the HTML page of `r` with `options`, and evaluates the QA verdict
/// it shows (EvaluateQa, plus the split check and the Monte Carlo when given).
/// Never fails: what cannot be drawn is left out and said in Report::notes.
Report RenderReport(const CalibrationResult& r, const ReportOptions& options);

/// How report --pdf prints the page: a headless Chromium, locked down.

struct PdfPrintOptions {
  /// Chromium (or a program that takes its flags); empty: FindChromium().
  std::string chromium;
  /// Chromium is killed (with every process it started) after this long.
  double timeout_s = 120.0;
};

/// The first of chromium, chromium-browser, google-chrome on PATH, or "".
std::string FindChromium();

/// "file://" + the absolute `path`, every byte other than A-Z a-z 0-9 - . _ ~ /
/// percent-encoded (so '#', '?' or '%' in a name stay part of the path).
std::string FileUrl(const std::string& path);

/// The page as printed: `html` with a Content-Security-Policy meta element
/// (no script, no frames, no loads but data: images and inline styles) first
/// in its head.
std::string LockedDownHtml(const std::string& html);

/// Prints `html` to `pdf_path`: refuses an output over any of `inputs` or one
/// that is not a regular file (a link, a FIFO), like every other output. The
/// notes say how Chromium ran (without its sandbox as root, or where the
/// kernel does not allow one).
Status PrintHtmlToPdf(const std::string& html, const std::string& pdf_path,
                      const std::vector<std::string>& inputs, const PdfPrintOptions& options,
                      std::vector<std::string>* notes);

}  // namespace abical

#endif  // ABICAL_REPORT_H_
