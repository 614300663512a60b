// abical: calibration of accelerometer triads on two-axis turntables.
#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <string>
#include <vector>

#include <glog/logging.h>

#include "abical/version.h"
#include "cli.h"

namespace {

struct Command {
  const char* name;
  int (*run)(const std::vector<std::string>&);
  const char* about;
};

const Command kCommands[] = {
    {"calibrate", abical::cli::RunCalibrate, "fit a calibration to a CSV of positions"},
    {"design", abical::cli::RunDesign, "analyse (or optimise) a position scheme"},
    {"simulate", abical::cli::RunSimulate, "write a simulated calibration run as CSV"},
    {"montecarlo", abical::cli::RunMonteCarlo, "check reported sigmas against simulated trials"},
    {"report", abical::cli::RunReport, "write a self-contained HTML report of a result"},
    {"compare", abical::cli::RunCompare, "compare two calibrations for drift"},
    {"apply", abical::cli::RunApply, "correct readings: specific force, inclination, toolface"},
    {"export", abical::cli::RunExport, "write a calibration as imu_tk's .calib or imucal's JSON"},
    {"check-split", abical::cli::RunCheckSplit,
     "calibrate two halves of one log and check that they agree"},
    {"registry", abical::cli::RunRegistry,
     "keep calibrations in a database: the history and drift of each unit"},
    {"noise", abical::cli::RunNoise, "Allan deviation and noise terms of a static log"},
    {"run", abical::cli::RunRun, "drive the turntable through the plan and record the triad"},
    {"instruments", abical::cli::RunInstruments, "serve a simulated turntable and triad"},
};

void PrintHelp(std::ostream& o) {
  o << "abical: calibration of accelerometer triads on two-axis turntables\n\n"
       "usage: abical COMMAND [ARGS...]\n\ncommands:\n";
  for (const auto& c : kCommands) {
    std::string n = c.name;
    o << "  " << n << std::string(12 - n.size(), ' ') << c.about << "\n";
  }
  o << "\n'abical COMMAND --help' lists every flag of a command.\n"
       "exit codes: 0 ok, 1 a check failed (or the solver did not converge), 2 bad input or "
       "usage\n";
}

}  // namespace

namespace {

// Ceres logs through glog: uninitialised, glog writes its warnings to stderr
// as raw "W1215 12:00:00.000000 123 file.cc:42] ..." lines, and initialised
// with its defaults it writes log files under /tmp. Everything a user must
// know already comes back as a Status or a result warning, so glog is
// initialised once here to log to stderr only at FATAL (a CHECK failure, a
// programmer error) and to no files at all.
void QuietSolverLogging(const char* argv0) {
  FLAGS_logtostderr = true;  // no log files
  FLAGS_minloglevel = google::GLOG_FATAL;
  FLAGS_stderrthreshold = google::GLOG_FATAL;
  google::InitGoogleLogging(argv0);
}

// Standard output is checked at exit, for every command: a write that failed
// (a full disk, /dev/full, a closed stream) means the output is truncated, so
// the exit is 2 (or the command's own code when that is worse) with a message
// naming standard output, never 0.
int CheckStandardOutput(const std::string& who, int code) {
  std::cout.flush();
  errno = 0;
  const bool flushed = std::fflush(stdout) == 0;
  const int err = errno;
  if (flushed && std::cout.good() && std::ferror(stdout) == 0) return code;
  std::cerr << who << ": cannot write to standard output"
            << (!flushed && err != 0 ? std::string(": ") + std::strerror(err)
                                     : std::string(" (a write failed: a full disk or a closed "
                                                   "stream)"))
            << "; the output is incomplete\n";
  return code == 0 || code == 1 ? 2 : code;
}

int Run(const std::vector<std::string>& args);

}  // namespace

int main(int argc, char** argv) {
  QuietSolverLogging(argv[0]);
  const std::vector<std::string> args(argv + 1, argv + argc);
  const int code = Run(args);
  std::string who = "abical";
  for (const auto& c : kCommands)
    if (!args.empty() && args[0] == c.name) who += std::string(" ") + c.name;
  return CheckStandardOutput(who, code);
}

namespace {

int Run(const std::vector<std::string>& in) {
  std::vector<std::string> args = in;
  if (args.empty()) {
    PrintHelp(std::cerr);
    return 2;
  }
  // "abical help CMD" is "abical CMD --help".
  if (args[0] == "help" && args.size() > 1) args = {args[1], "--help"};
  if (args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    PrintHelp(std::cout);
    return 0;
  }
  if (args[0] == "--version") {
    std::cout << "abical " << abical::VersionString() << "\n";
    return 0;
  }
  for (const auto& c : kCommands) {
    if (args[0] == c.name) {
      // Every command answers --version (anywhere among its flags).
      if (std::find(args.begin() + 1, args.end(), "--version") != args.end()) {
        std::cout << "abical " << abical::VersionString() << "\n";
        return 0;
      }
      try {
        return c.run(std::vector<std::string>(args.begin() + 1, args.end()));
      } catch (const std::exception& e) {
        std::cerr << "abical " << c.name << ": internal error: " << e.what() << "\n";
        return 3;
      }
    }
  }
  std::cerr << "abical: unknown command '" << args[0] << "'\n\n";
  PrintHelp(std::cerr);
  return 2;
}

}  // namespace
