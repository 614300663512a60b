// Errors as values: every library call that can fail on user input returns a
// Status or an Expected<T>; the library never prints and never exits.
#ifndef ABICAL_STATUS_H_
#define ABICAL_STATUS_H_

#include <optional>
#include <string>
#include <utility>
#include <variant>

namespace abical {

enum class StatusCode {
  kOk = 0,
  kInvalidInput,  // bad file, bad value, bad flag: exit code 2
  kUnobservable,  // the positions cannot separate what was asked: exit code 2
  kNotConverged,  // the solver failed: exit code 1
  kIoError,       // cannot read or write a file: exit code 2
  kCheckFailed,   // a QA check failed: exit code 1
  kInstrument,    // a table or stream failed during a run (lab.h): exit code 1
};

class Status {
 public:
  Status() = default;
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}

  static Status Ok() { return Status(); }
  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

inline Status InvalidInput(std::string message) {
  return Status(StatusCode::kInvalidInput, std::move(message));
}
inline Status Unobservable(std::string message) {
  return Status(StatusCode::kUnobservable, std::move(message));
}
inline Status IoError(std::string message) {
  return Status(StatusCode::kIoError, std::move(message));
}

// CLI exit code for a status: 0 ok, 1 a check or the solver failed, 2 bad input.
inline int ExitCode(const Status& s) {
  switch (s.code()) {
    case StatusCode::kOk:
      return 0;
    case StatusCode::kNotConverged:
    case StatusCode::kCheckFailed:
    case StatusCode::kInstrument:
      return 1;
    default:
      return 2;
  }
}

// A value or the Status that explains why there is none.
template <typename T>
class Expected {
 public:
  Expected(T value) : value_(std::move(value)) {}          // NOLINT: implicit by design
  Expected(Status status) : status_(std::move(status)) {}  // NOLINT

  bool ok() const { return value_.has_value(); }
  const Status& status() const { return status_; }
  const T& value() const& { return *value_; }
  T& value() & { return *value_; }
  T&& value() && { return std::move(*value_); }
  const T& operator*() const& { return *value_; }
  T& operator*() & { return *value_; }
  const T* operator->() const { return &*value_; }
  T* operator->() { return &*value_; }

 private:
  std::optional<T> value_;
  Status status_;
};

}  // namespace abical

#endif  // ABICAL_STATUS_H_
