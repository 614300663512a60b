// A progress line for the commands that can take more than a second: on
// stderr, only when stderr is a terminal, with an ETA; cleared when done.
// Never written to files, pipes or the tests' captured output.
#ifndef ABICAL_CLI_PROGRESS_H_
#define ABICAL_CLI_PROGRESS_H_

#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

#include "abical/status.h"

namespace abical::cli {

// "design: 45% (9/20 starts), about 3 s left"
std::string FormatProgress(const std::string& label, int64_t done, int64_t total,
                           const std::string& unit, double elapsed_s);

class ProgressLine {
 public:
  // `unit` names what is counted ("starts", "trials", "MB" for bytes shown
  // in MB: then `done` and `total` are bytes).
  ProgressLine(std::string label, std::string unit);
  ~ProgressLine() { Done(); }
  // Clears the line (before the command prints what follows the work).
  void Done();
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;

  // The callback to hand to the library; empty when stderr is not a terminal.
  ProgressFn Callback();

 private:
  void Update(int64_t done, int64_t total);

  std::string label_, unit_;
  bool tty_ = false;
  bool shown_ = false;
  std::mutex mutex_;
  std::chrono::steady_clock::time_point start_, last_;
};

}  // namespace abical::cli

#endif  // ABICAL_CLI_PROGRESS_H_
