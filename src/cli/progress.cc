#include "progress.h"

#include <unistd.h>

#include <cstdio>

namespace abical::cli {

std::string FormatProgress(const std::string& label, int64_t done, int64_t total,
                           const std::string& unit, double elapsed_s) {
  char buf[200];
  const double f = total > 0 ? static_cast<double>(done) / static_cast<double>(total) : 0.0;
  const bool mb = unit == "MB";
  const double scale = mb ? 1e-6 : 1.0;
  if (mb) {
    std::snprintf(buf, sizeof(buf), "%s: %3.0f%% (%.0f/%.0f MB)", label.c_str(), 100.0 * f,
                  static_cast<double>(done) * scale, static_cast<double>(total) * scale);
  } else {
    std::snprintf(buf, sizeof(buf), "%s: %3.0f%% (%lld/%lld %s)", label.c_str(), 100.0 * f,
                  static_cast<long long>(done), static_cast<long long>(total), unit.c_str());
  }
  std::string s = buf;
  if (done > 0 && done < total) {
    const double left = elapsed_s * (1.0 - f) / f;
    if (left < 120.0) {
      std::snprintf(buf, sizeof(buf), ", about %.0f s left", left);
    } else {
      std::snprintf(buf, sizeof(buf), ", about %.0f min left", left / 60.0);
    }
    s += buf;
  }
  return s;
}

ProgressLine::ProgressLine(std::string label, std::string unit)
    : label_(std::move(label)),
      unit_(std::move(unit)),
      tty_(isatty(STDERR_FILENO) != 0),
      start_(std::chrono::steady_clock::now()),
      last_(start_) {}

void ProgressLine::Done() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!shown_) return;
  std::fprintf(stderr, "\r\033[K");  // erased: what follows starts on a clean line
  std::fflush(stderr);
  shown_ = false;
}

ProgressFn ProgressLine::Callback() {
  if (!tty_) return {};
  return [this](int64_t done, int64_t total) { Update(done, total); };
}

void ProgressLine::Update(int64_t done, int64_t total) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto now = std::chrono::steady_clock::now();
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  // Shown once the work has taken half a second, then at most 10 times a second.
  if (elapsed < 0.5 || (shown_ && now - last_ < std::chrono::milliseconds(100) && done < total))
    return;
  last_ = now;
  shown_ = true;
  std::fprintf(stderr, "\r\033[K%s", FormatProgress(label_, done, total, unit_, elapsed).c_str());
  std::fflush(stderr);
}

}  // namespace abical::cli
