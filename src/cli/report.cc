// abical report RESULT.yaml -o report.html [--config CONFIG.yaml] [--no-plots]
#include <iostream>

#include "abical/config.h"
#include "abical/report.h"
#include "abical/result.h"
#include "abical/result_io.h"
#include "abical/split_check.h"
#include "cli.h"
#include "internal/io_util.h"

namespace abical::cli {
namespace {

const char kUsage[] =
    "abical report RESULT.yaml -o report.html [--config CONFIG.yaml] [--no-plots]";

const std::vector<FlagSpec> kFlags = {
    {"-o", true, "the HTML page to write (atomically; never over an input)"},
    {"--config", true, "a config whose qa section gives the pass/fail limits"},
    {"--no-plots", false, "leave the plots out; the page says so"},
};

}  // namespace

int RunReport(const std::vector<std::string>& args) {
  for (const auto& a : args) {
    if (a == "--help" || a == "-h") {
      std::cout << HelpText(kUsage,
                            "Writes one self-contained HTML page of a result: parameters in "
                            "people's units with\n1 sigma, K and K_inv, the correlation heat map, "
                            "residuals per position, fit diagnostics,\nwarnings and pass/fail "
                            "against the config's QA limits. The plots are SVG drawn by abical\n"
                            "itself. Exit 1 when a QA limit fails.",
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
    o.limits = config->qa;
    o.limits_source = flags->Get("--config");
  }
  if (Status s = CheckOutputs({out_path}, {"-o"}, inputs); !s.ok()) return Fail("report", s);
  auto result = LoadResultFile(result_path);
  if (!result.ok()) return Fail("report", result.status());
  // A result of `abical calibrate --split-check` carries its split check.
  auto text = ReadWholeFile(result_path);
  if (!text.ok()) return Fail("report", text.status());
  auto split = ParseSplitCheckYaml(*text, result_path);
  if (!split.ok()) return Fail("report", split.status());
  if (*split) o.split_check = &**split;
  const Report rep = RenderReport(*result, o);
  for (const auto& n : rep.notes) std::cerr << "note: " << n << "\n";
  Status s = WriteFileAtomic(out_path, rep.html, inputs);
  if (!s.ok()) return Fail("report", s);
  int failed = 0;
  for (const auto& c : rep.checks) failed += !c.pass;
  std::cout << "report written to " << out_path << " (QA: "
            << (rep.checks.empty() ? std::string("no limits")
                : failed ? std::to_string(failed) + " of " + std::to_string(rep.checks.size()) +
                               " limits failed"
                         : std::string("pass"))
            << ")\n";
  return failed ? 1 : 0;
}

}  // namespace abical::cli
