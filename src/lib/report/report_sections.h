// Private to the library: the report's QA sections (report.cc calls each
// once): provenance, the uncertainty budget, the sign-off block, the
// independent checks (sigma estimated against predicted, both tails of chi2,
// the QQ plot of the studentised residuals), the thermal coefficients and the
// print stylesheet.
#ifndef ABICAL_REPORT_REPORT_SECTIONS_H_
#define ABICAL_REPORT_REPORT_SECTIONS_H_

#include <string>

#include "abical/qa.h"
#include "abical/result.h"

namespace abical::report {

// Every string from a file goes through the SVG module's escaping: entities
// for & < > " ', invalid UTF-8 and control characters as U+FFFD.
std::string Esc(const std::string& s);
// `v` by printf format `fmt`; "&ndash;" when it is not finite.
std::string Num(const char* fmt, double v);

// "ug" -> "µg", "ug/g^2" -> "µg/g²": one spelling on the page.
std::string PrettyUnit(const std::string& unit);

std::string PrintCss();  // a <style> element: A4, no cut rows or plots
std::string ProvenanceHtml(const CalibrationResult& r);
std::string BudgetHtml(const CalibrationResult& r, const UncertaintyBudget& b);
std::string SignOffHtml(const CalibrationResult& r);
std::string IndependentChecksHtml(const CalibrationResult& r, bool split_check, bool monte_carlo,
                                  bool plots);
std::string ThermalHtml(const CalibrationResult& r, bool plots);
// gravity_norm results: |a| - g per still interval before calibration (the
// reading over the nominal scale) and after, in ug of the local g; "" otherwise.
// The change of each parameter since the previous calibration of the unit
// (report --against-registry; report_previous.cc), in people's units.
std::string PreviousHtml(const CalibrationResult& r, const DriftReport& d,
                         const std::string& previous_source);
std::string GravityNormHtml(const CalibrationResult& r, double gravity_local, bool plots);

}  // namespace abical::report

#endif  // ABICAL_REPORT_REPORT_SECTIONS_H_
