// abical run CONFIG -o LOG.csv [--resume] [--result RESULT.yaml] [--report R.html] [--dry-run]
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <iostream>

#include "abical/calibrate.h"
#include "abical/config.h"
#include "abical/model.h"
#include "abical/status.h"
#include "cli.h"

namespace abical::cli {
namespace {

const char kUsage[] =
    "abical run CONFIG.yaml -o LOG.csv [--resume] [--result RESULT.yaml] [--report R.html] "
    "[--dry-run] [--table URL] [--stream URL]";

const std::vector<FlagSpec> kFlags = {
    {"-o", true, "the log to record (refused when it exists, unless --resume)", "LOG.csv"},
    {"--resume", false,
     "continue LOG.csv at its first incomplete position (same config and plan only)"},
    {"--result", true,
     "then calibrate LOG.csv with CONFIG into this file (as abical calibrate CONFIG LOG.csv -o)",
     "RESULT.yaml"},
    {"--report", true, "then also write the calibration's HTML report", "R.html"},
    {"--dry-run", false,
     "connect to the table and the stream, check the limits, print the sequence; move nothing"},
    {"--table", true, "the table's address instead of table.connect", "URL"},
    {"--stream", true, "the stream's address instead of stream.connect", "URL"},
};

std::atomic<bool> g_stop{false};

extern "C" void OnStopSignal(int) { g_stop.store(true); }

void InstallStopHandlers() {
  struct sigaction sa {};
  sa.sa_handler = OnStopSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  signal(SIGPIPE, SIG_IGN);
}

std::string Minutes(double s) {
  char b[32];
  if (s < 90) {
    std::snprintf(b, sizeof(b), "%.0f s", s);
  } else {
    std::snprintf(b, sizeof(b), "%.1f min", s / 60.0);
  }
  return b;
}

// "position 3 of 8 (tilt 35.26, rotary 90): recording 12.0/30 s, sigma 1.2e-06, about 4.1 min left"
std::string ProgressText(const RunProgress& p) {
  char b[256];
  std::snprintf(b, sizeof(b), "position %d of %d (tilt %.4g, rotary %.4g): %s", p.position, p.total,
                p.tilt_deg, p.rotary_deg, p.phase.c_str());
  std::string s = b;
  if (p.phase == "recording") {
    std::snprintf(b, sizeof(b), " %.1f/%.4g s, sigma %.3g", p.recorded_s, p.dwell_s, p.sigma);
    s += b;
  }
  return s + ", about " + Minutes(std::max(0.0, p.eta_s)) + " left";
}

}  // namespace

int RunRun(const std::vector<std::string>& args) {
  for (const auto& a : args) {
    if (a == "--help" || a == "-h") {
      std::cout << HelpText(kUsage,
                            "Runs the config's plan on the table (table:, stream:, run:; "
                            "docs/lab.md) and records every hold into LOG.csv,\nwhich abical "
                            "calibrate CONFIG LOG.csv reads; a failure leaves a log that --resume "
                            "continues.",
                            kFlags);
      return 0;
    }
  }
  auto flags = Flags::Parse(args, kFlags);
  if (!flags.ok()) return UsageError("run", flags.status().message(), kUsage);
  if (flags->positional().size() != 1) return UsageError("run", "expected CONFIG.yaml", kUsage);
  const bool dry = flags->Has("--dry-run");
  if (!dry && !flags->Has("-o")) return UsageError("run", "-o LOG.csv is required", kUsage);
  if (dry && (flags->Has("--resume") || flags->Has("--result") || flags->Has("--report")))
    return UsageError("run", "--dry-run records nothing: no --resume, --result or --report",
                      kUsage);
  const std::string config_path = flags->positional()[0];
  auto loaded = LoadConfigFile(config_path);
  if (!loaded.ok()) return Fail("run", loaded.status());
  Config c = *loaded;
  if (flags->Has("--table")) c.table.connect = flags->Get("--table");
  if (flags->Has("--stream")) c.stream.connect = flags->Get("--stream");
  if (Status s = c.Validate(); !s.ok()) return Fail("run", s);
  auto plan = ResolveScheme(c.plan.scheme, c.plan.tilt_deg);
  if (!plan.ok()) return Fail("run", plan.status());
  const std::string log = flags->Get("-o");
  std::vector<std::string> inputs = {config_path};
  if (c.plan.scheme != "eight" && c.plan.scheme != "twelve") inputs.push_back(c.plan.scheme);
  if (!dry) {
    if (Status s = CheckOutputs({log}, {"-o"}, inputs); !s.ok()) return Fail("run", s);
    std::vector<std::string> with_log = inputs;
    with_log.push_back(log);
    if (Status s = CheckOutputs({flags->Get("--result"), flags->Get("--report")},
                                {"--result", "--report"}, with_log);
        !s.ok())
      return Fail("run", s);
  }
  InstallStopHandlers();
  const bool tty = ::isatty(STDERR_FILENO);
  bool shown = false;
  auto clear = [&] {
    if (shown) std::cerr << "\r\033[K" << std::flush;
    shown = false;
  };
  LabRunRequest r;
  r.config_path = config_path;
  r.log_path = log;
  r.resume = flags->Has("--resume");
  r.dry_run = dry;
  r.stop = &g_stop;
  if (tty) {
    r.progress = [&](const RunProgress& p) {
      std::cerr << "\r\033[K" << ProgressText(p) << std::flush;
      shown = true;
    };
  }
  r.note = [&](const std::string& line) {
    clear();
    std::cerr << line << "\n";
  };
  auto summary = RunLab(c, *plan, r);
  clear();
  if (!summary.ok()) return Fail("run", summary.status());
  if (dry) {
    for (const std::string& line : summary->sequence) std::cout << line << "\n";
    return 0;
  }
  std::cerr << "recorded " << summary->recorded << " of " << summary->positions << " positions ("
            << summary->samples << " samples";
  if (summary->skipped_lines > 0)
    std::cerr << ", " << summary->skipped_lines << " stream lines skipped";
  std::cerr << ") into " << log << "\n";
  if (!flags->Has("--result") && !flags->Has("--report")) return 0;
  std::vector<std::string> cal = {config_path, log};
  if (flags->Has("--result")) cal.insert(cal.end(), {"-o", flags->Get("--result")});
  if (flags->Has("--report")) cal.insert(cal.end(), {"--report", flags->Get("--report")});
  return RunCalibrate(cal);
}

}  // namespace abical::cli
