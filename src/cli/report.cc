// abical report RESULT.yaml -o report.html [--config CONFIG.yaml] [--no-plots]
#include <iostream>
#include <optional>

#include "abical/calibrate.h"
#include "abical/config.h"
#include "abical/qa.h"
#include "abical/report.h"
#include "abical/result.h"
#include "abical/status.h"
#include "cli.h"

namespace abical::cli {
namespace {

const char kUsage[] =
    "abical report RESULT.yaml -o report.html [--config CONFIG.yaml] [--no-plots] [--pdf "
    "cert.pdf] [--montecarlo MC.yaml] [--against-registry [--registry URL] [--serial S]]";

const std::vector<FlagSpec> kFlags = {
    {"-o", true, "the HTML page to write (atomically; never over an input)", "FILE.html"},
    {"--config", true, "a config whose qa section gives the pass/fail limits", "FILE"},
    {"--no-plots", false, "leave the plots out; the page says so"},
    {"--pdf", true,
     "also print the page to this PDF (A4) with headless Chromium, where it is installed",
     "FILE.pdf"},
    {"--pdf-timeout", true,
     "stop Chromium after this long; no PDF then (default 120, at most 3600)", "S", "120"},
    {"--montecarlo", true,
     "MC.yaml of abical montecarlo for the same plan: shown as an independent check, and a "
     "verdict item"},
    {"--against-registry", false,
     "add the change since the previous calibration of the result's serial in the registry"},
    {"--registry", true,
     "PATH or URL of the registry (default: the config's registry.path, else "
     "abical-registry.sqlite)"},
    {"--serial", true, "S: the serial to look up (default the result's provenance.unit.serial)"},
};

}  // namespace

int RunReport(const std::vector<std::string>& args) {
  for (const auto& a : args) {
    if (a == "--help" || a == "-h") {
      std::cout << HelpText(
          kUsage,
          "Writes one self-contained HTML page of a result: parameters in "
          "people's units with\n1 sigma, K and K_inv, the correlation heat map, "
          "residuals per position, fit diagnostics,\nwarnings and pass/fail "
          "against the config's QA limits. The plots are SVG drawn by abical\n"
          "itself. Exit 1 when a QA check fails (qa.h: convergence, chi2, outliers, limits,\n"
          "units, observability).",
          kFlags);
      return 0;
    }
  }
  for (const auto& a : args) {
    if (a == "--gnuplot" || a.rfind("--gnuplot=", 0) == 0) {
      return UsageError("report",
                        "--gnuplot is no longer supported: abical draws the SVG plots itself "
                        "and runs no other program",
                        kUsage);
    }
  }
  auto flags = Flags::Parse(args, kFlags);
  if (!flags.ok()) return UsageError("report", flags.status().message(), kUsage);
  if (flags->positional().size() != 1) return UsageError("report", "expected RESULT.yaml", kUsage);
  if (!flags->Has("-o")) return UsageError("report", "-o report.html is required", kUsage);
  const std::string result_path = flags->positional()[0];
  const std::string out_path = flags->Get("-o");
  std::vector<std::string> inputs = {result_path};
  ReportOptions o;
  o.result_source = result_path;
  if (flags->Has("--no-plots")) o.plots = false;
  if (flags->Has("--config")) {
    inputs.push_back(flags->Get("--config"));
    auto config = LoadConfigFile(flags->Get("--config"));
    if (!config.ok()) return Fail("report", config.status());
    o.qa = QaInputsFromConfig(*config);
    o.gravity_local = config->gravity.local;
    o.limits = config->qa;
    o.limits_source = flags->Get("--config");
  }
  if (flags->Has("--montecarlo")) inputs.push_back(flags->Get("--montecarlo"));
  if (flags->Has("--against-registry")) {
    // The registry is an input too: no output may replace the database.
    auto files = RegistryInputFiles(*flags);
    if (!files.ok()) return Fail("report", files.status());
    inputs.insert(inputs.end(), files->begin(), files->end());
  }
  const std::string pdf_path = flags->Get("--pdf");
  if (flags->Has("--pdf") && pdf_path.empty())
    return UsageError("report", "flag '--pdf': empty (name the PDF to write)", kUsage);
  PdfPrintOptions pdf_options;
  if (auto t = flags->GetDouble("--pdf-timeout", pdf_options.timeout_s); !t.ok()) {
    return UsageError("report", t.status().message(), kUsage);
  } else if (!(*t > 0 && *t <= limits::kMaxPdfTimeoutS)) {
    return UsageError("report", "flag '--pdf-timeout': must be > 0 and at most 3600 s", kUsage);
  } else {
    pdf_options.timeout_s = *t;
  }
  if (Status s = CheckOutputs({out_path, pdf_path}, {"-o", "--pdf"}, inputs); !s.ok())
    return Fail("report", s);
  auto result = LoadResultFile(result_path);
  if (!result.ok()) return Fail("report", result.status());
  // A result of `abical calibrate --split-check` carries its split check.
  auto text = ReadWholeFile(result_path);
  if (!text.ok()) return Fail("report", text.status());
  auto split = ParseSplitCheckYaml(*text, result_path);
  if (!split.ok()) return Fail("report", split.status());
  if (*split) o.split_check = &**split;
  // A Monte Carlo of the same plan, shown as an independent check.
  std::optional<MonteCarloSummary> mc;
  if (flags->Has("--montecarlo")) {
    auto loaded = LoadMonteCarloFile(flags->Get("--montecarlo"));
    if (!loaded.ok()) return Fail("report", loaded.status());
    if (Status same = CheckMonteCarloFor(*result, *loaded, flags->Get("--montecarlo")); !same.ok())
      return Fail("report", same);
    mc = std::move(*loaded);
    o.monte_carlo = &*mc;
  }
  // --against-registry: the change since the unit's previous calibration.
  std::optional<DriftReport> previous;
  bool rows_skipped = false;
  if (flags->Has("--against-registry")) {
    auto old = PreviousFromRegistry(*flags, result_path, &o.previous_source, &rows_skipped);
    if (!old.ok()) return Fail("report", old.status());
    DriftOptions d;
    d.limits = o.limits;
    d.qa = o.qa;
    auto drift = CompareResults(*old, *result, d);
    if (!drift.ok()) return Fail("report", drift.status());
    previous = std::move(*drift);
    o.previous = &*previous;
    std::cout << "previous calibration: " << o.previous_source << "\n";
  }
  const Report rep = RenderReport(*result, o);
  for (const auto& n : rep.notes) std::cerr << "note: " << n << "\n";
  Status s = WriteFileAtomic(out_path, rep.html, inputs);
  if (!s.ok()) return Fail("report", s);
  if (!pdf_path.empty()) {
    std::vector<std::string> pdf_inputs = inputs;
    pdf_inputs.push_back(out_path);
    std::vector<std::string> pdf_notes;
    const Status p = PrintHtmlToPdf(rep.html, pdf_path, pdf_inputs, pdf_options, &pdf_notes);
    for (const auto& n : pdf_notes) std::cerr << "note: " << n << "\n";
    if (!p.ok()) {
      return Fail("report", Status(p.code(), p.message() + "; the HTML page was written to " +
                                                 out_path + ": print it from a browser instead"));
    }
    std::cout << "certificate written to " << pdf_path << "\n";
  }
  std::cout << FormatVerdict(rep.verdict);
  for (const auto& n : rep.verdict.notices) std::cout << n << "\n";
  std::cout << "report written to " << out_path << " ("
            << (rep.QaPassed() ? "QA pass" : "QA FAILED") << ")\n";
  // One rule with `calibrate --report` and `compare`: exit 1 when a check
  // fails (or a stored registry row failed its check and was skipped).
  return rep.QaPassed() && !rows_skipped ? 0 : 1;
}

}  // namespace abical::cli
