// The report's section on the previous calibration of the same unit (report
// --against-registry, docs/registry.md): each parameter's change with its
// sigma from both covariances and its z-score, in people's units.
#include "abical/model.h"
#include "abical/qa.h"
#include "report/report_sections.h"

namespace abical::report {

std::string PreviousHtml(const CalibrationResult& r, const DriftReport& d,
                         const std::string& previous_source) {
  std::string h =
      "<h2>Change since the previous calibration</h2>\n<p>Against " + Esc(previous_source) +
      " (from the registry). &chi;&sup2; of the joint change: " + Num("%.2f", d.chi2) + " with " +
      std::to_string(d.chi2_dof) + " degrees of freedom, p = " + Num("%.3g", d.chi2_p_value) +
      "; |z| &gt; " + Num("%g", d.z_threshold) + " is flagged.</p>\n";
  h += "<table><tr><th>parameter</th><th>previous</th><th>this</th><th>change "
       "(1&sigma;)</th><th>z</th><th></th></tr>\n";
  for (const ParamDrift& p : d.params) {
    const double axis = AxisScaleOf(p.id, r.calibration);
    const PeopleValue o = PeopleValueOf(p.id, p.old_value, p.old_sigma, axis, r.nominal_scale);
    const PeopleValue n = PeopleValueOf(p.id, p.new_value, p.new_sigma, axis, r.nominal_scale);
    const PeopleValue c = PeopleChangeOf(p.id, p.change, p.sigma, axis, r.nominal_scale);
    std::string flag = p.table_property ? "table" : "";
    if (p.significant) flag += flag.empty() ? "significant" : ", significant";
    if (p.beyond_limit)
      flag += flag.empty() ? "beyond the drift limit" : ", beyond the drift limit";
    h += "<tr><td>" + Esc(ParamName(p.id)) + "</td><td>" +
         (p.in_old ? Esc(FormatValueSigma(o)) : std::string("held")) + "</td><td>" +
         (p.in_new ? Esc(FormatValueSigma(n)) : std::string("held")) + "</td><td>" +
         Esc(FormatValueSigma(c)) + "</td><td>" + Num("%+.2f", p.z) + "</td><td>" + Esc(flag) +
         "</td></tr>\n";
  }
  h += "</table>\n";
  for (const std::string& note : d.notes) h += "<p>Note: " + Esc(note) + "</p>\n";
  return h;
}

}  // namespace abical::report
