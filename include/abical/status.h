/// \file
/// Errors as values: every library call that can fail on user input returns a
/// Status or an Expected<T>; the library never prints and never exits.
#ifndef ABICAL_STATUS_H_
#define ABICAL_STATUS_H_

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

namespace abical {

/// What kind of failure a Status reports; ExitCode() maps each to the CLI's exit code.
enum class StatusCode {
  kOk = 0,        ///< success: exit code 0
  kInvalidInput,  ///< bad file, bad value, bad flag: exit code 2
  kUnobservable,  ///< the positions cannot separate what was asked: exit code 2
  kNotConverged,  ///< the solver failed: exit code 1
  kIoError,       ///< cannot read or write a file: exit code 2
  kCheckFailed,   ///< a QA check failed: exit code 1
  kInstrument,    ///< a table or stream failed during a run: exit code 1
};

/// The outcome of a library call: kOk, or a code and a message for people
/// (naming the file, line and problem where there is one).
class Status {
 public:
  Status() = default;  ///< OK, with no message
  /// A status of `code` with `message` (a failure when `code` is not kOk).
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}

  /// The OK status (the same as Status()).
  static Status Ok() { return Status(); }
  bool ok() const { return code_ == StatusCode::kOk; }     ///< true when the code is kOk
  StatusCode code() const { return code_; }                ///< the kind of failure (kOk: none)
  const std::string& message() const { return message_; }  ///< for people; "" when OK

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

/// A kInvalidInput status: bad file content, value or flag.
inline Status InvalidInput(std::string message) {
  return Status(StatusCode::kInvalidInput, std::move(message));
}
/// A kUnobservable status: the positions cannot separate what was asked.
inline Status Unobservable(std::string message) {
  return Status(StatusCode::kUnobservable, std::move(message));
}
/// A kIoError status: a file cannot be read or written.
inline Status IoError(std::string message) {
  return Status(StatusCode::kIoError, std::move(message));
}

/// CLI exit code for a status: 0 ok, 1 a check or the solver failed, 2 bad input.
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

/// A value or the Status that explains why there is none.
///
/// value(), operator* and operator-> require ok(): on an Expected holding a
/// Status they are undefined behaviour (std::optional's dereference).
template <typename T>
class Expected {
 public:
  /// Holds `value` (ok() is true); implicit, so a function returns a T directly.
  Expected(T value) : value_(std::move(value)) {}  // NOLINT: implicit by design
  /// Holds no value and `status`, which should not be OK; implicit, so a
  /// function returns a Status directly.
  Expected(Status status) : status_(std::move(status)) {}  // NOLINT

  bool ok() const { return value_.has_value(); }    ///< true when a value is held
  const Status& status() const { return status_; }  ///< why there is no value; OK when ok()
  const T& value() const& { return *value_; }       ///< the value; requires ok()
  T& value() & { return *value_; }                  ///< the value; requires ok()
  T&& value() && { return std::move(*value_); }     ///< the value, moved out; requires ok()
  const T& operator*() const& { return *value_; }   ///< the value; requires ok()
  T& operator*() & { return *value_; }              ///< the value; requires ok()
  const T* operator->() const { return &*value_; }  ///< the value's members; requires ok()
  T* operator->() { return &*value_; }              ///< the value's members; requires ok()

 private:
  std::optional<T> value_;
  Status status_;
};

/// Files: what every command reads and writes by the same rules. Inputs are
/// regular files; outputs are written to a temporary beside the target
/// (mkstemp, O_EXCL) and renamed over it, never over an input, a link or
/// anything that is not a regular file.

Expected<std::string> ReadWholeFile(const std::string& path);

/// Stored or foreign text for a terminal, a tab-separated line or a message,
/// whole: valid UTF-8 printable characters as they are; C0 controls (tab and
/// newline too), DEL, C1 controls, the bidirectional overrides and isolates
/// (U+202A..U+202E, U+2066..U+2069), U+2028/U+2029 and every byte that is not
/// part of valid shortest-form UTF-8 as \\xNN per byte. A string that needs no
/// escape comes back unchanged, so escaping twice changes nothing more.
std::string EscapeText(std::string_view s);

/// The inputs' digests for provenance. While a scope is
/// alive, every file read through OpenInputFile or ReadWholeFile is hashed
/// (SHA-256) over exactly the bytes the reader is given, in the same read, and
/// recorded when the read reaches the end of the file (a sniff of the first
/// lines records nothing). The recorded digest is then that of the data the
/// numbers came from, whatever happens to the file afterwards; two whole reads
/// of one file that disagree (it was written meanwhile) are refused by Find.
/// Outside a scope nothing is hashed. One scope at a time (the innermost wins).
class InputDigestScope {
 public:
  InputDigestScope();
  ~InputDigestScope();
  InputDigestScope(const InputDigestScope&) = delete;
  InputDigestScope& operator=(const InputDigestScope&) = delete;
  /// One input's digest as its reader saw it.
  struct Digest {
    long long size = 0;  ///< bytes read
    std::string sha256;  ///< their SHA-256, 64 lowercase hex digits
  };
  /// The digest of `path` (compared by canonical path) as read in this scope:
  /// kInternal when it was not read whole, kInvalidInput when two reads differed.
  Expected<Digest> Find(const std::string& path) const;
  /// The live scope, or nullptr.
  static InputDigestScope* Current();
  /// Called by the readers (the canonical path).
  void Record(const std::string& canonical, long long size, const std::string& sha256);

 private:
  struct Entry {
    Digest digest;
    std::string other;  ///< a second read's differing digest
  };
  std::vector<std::pair<std::string, Entry>> files_;
  InputDigestScope* outer_;
};

/// Writes `contents` to `path` atomically: a temporary file beside it, then
/// rename. Refuses to write over any of `inputs` (compared as canonical paths)
/// and over anything that is not a regular file.
Status WriteFileAtomic(const std::string& path, const std::string& contents,
                       const std::vector<std::string>& inputs = {});

/// The same for output produced piece by piece (too large to hold in memory):
/// `produce` is given a sink that appends to the temporary file.
Status WriteFileAtomicStreamed(
    const std::string& path,
    const std::function<void(const std::function<void(std::string_view)>&)>& produce,
    const std::vector<std::string>& inputs = {});

/// The same for a producer that can fail part way (a bad input row): on an
/// error status the temporary file is removed, nothing appears at `path`, and
/// the status is returned.
Status WriteFileAtomicChecked(
    const std::string& path,
    const std::function<Status(const std::function<void(std::string_view)>&)>& produce,
    const std::vector<std::string>& inputs = {});

/// Checks a command's outputs before any work: each output (empty ones are
/// skipped) must differ from every input and from every other output (by
/// canonical path, existing or not) and be writable as a regular file
/// (absent or a regular file; its folder exists). `flags` names each output's
/// flag for the message ("-o", "--report"); same length as `outputs`.
Status CheckOutputs(const std::vector<std::string>& outputs, const std::vector<std::string>& flags,
                    const std::vector<std::string>& inputs);

/// The SHA-256 of `bytes` as 64 lowercase hex digits: the digest provenance
/// records for every input (OpenSSL's EVP SHA-256).
std::string Sha256Hex(const std::string& bytes);

/// Shortest round-trip text of a double ("%.17g", trimmed).
std::string FormatDouble(double v);

/// Strict text: the one grammar of numbers and times every flag and file field takes.

/// The length of the longest prefix of `s` that is a decimal number:
/// [+-]? (digits [. digits?] | . digits) ([eE] [+-]? digits)?; 0 when none.
size_t DecimalPrefix(std::string_view s);

/// All of `s` as a finite decimal number (DecimalPrefix's grammar; 1e999,
/// 0x1p-2, inf, nan, " 1" are refused). False when it is not.
bool ParseDecimal(std::string_view s, double* v);

/// The latest time abical writes or reads: 9999-12-31T23:59:59Z.
constexpr int64_t kMaxEpochSeconds = 253402300799;

/// An RFC 3339 time -> seconds since 1970 UTC: YYYY-MM-DDTHH:MM:SS with an
/// optional fraction (dropped) and Z or +HH:MM / -HH:MM (T and Z also in
/// lower case); also the date alone (midnight UTC) and the time without an
/// offset (UTC), abical's older forms. Every field has its exact number of
/// digits (no sign, no space), the date is a date of the calendar, and the
/// result lies in 1970..9999. Refusals name `what`.
Expected<int64_t> ParseRfc3339(const std::string& text, const std::string& what);

/// SOURCE_DATE_EPOCH (reproducible-builds.org): nullopt when unset or empty,
/// else a whole number of seconds in 0..kMaxEpochSeconds (digits only), or an
/// error naming the variable.
Expected<std::optional<int64_t>> SourceDateEpoch();

}  // namespace abical

// =============================================================================
/// \file
/// \details Upper limits on the sizes an input can ask for: every count, grid and
/// search driven by a flag or a file is checked against one of these before
/// any work or allocation, and refused with a message that names the limit
/// (docs/reliability-sizes.md lists them with their reasons).
// =============================================================================
namespace abical::limits {

/// Samples per position (simulate, design, plan.samples_per_position): 1e7
/// samples at 100 Hz are 28 hours at one position.
constexpr int kMaxSamplesPerPosition = 10'000'000;
/// Rows of one simulated CSV (positions x plateaus x samples, or a continuous
/// log's duration x rate): about 80 GB of text.
constexpr double kMaxSimulatedRows = 1e9;
/// Temperature plateaus of simulate --temps.
constexpr int kMaxTemperaturePlateaus = 1'000;
/// Monte Carlo trials: each is a full fit (milliseconds) and keeps its
/// estimate (a few hundred bytes) for the statistics.
constexpr int kMaxTrials = 1'000'000;
/// Worker threads of montecarlo --threads.
constexpr int kMaxThreads = 1'024;

/// design --sweep-tilt: angles within +-360 deg ...
constexpr double kMaxSweepAbsDeg = 360.0;
constexpr int kMaxSweepPoints = 100'000;  ///< ... and at most this many rows.
/// design --optimize (and --smallest's --max-positions): positions of the design searched (the
/// exchange is linear in it per pass, the BFGS refinement quadratic; 200 positions take 12 s with
/// the default grid and starts).
constexpr int kMaxDesignPositions = 200;
constexpr int kMaxDesignCandidates = 20'000;  ///< design --optimize: candidates of the grid.
constexpr int kMaxDesignStarts = 1'000;       ///< design --optimize: random starts.
/// ... and their product starts x positions x candidates, which the exchange's
/// time follows (13 us a unit for the 12-parameter model measured: 8 starts x
/// 200 positions x 576 candidates took 12 s): 1e7 is about 2-5 minutes.
constexpr double kMaxDesignWork = 1e7;

/// Distinct positions of a dataset (each its own label): the full fit holds
/// about 3.3 KB a position at its peak (dense 3N x p Jacobians, their copies
/// and factorisations) and takes ~0.1-0.2 ms a position, so 1e6 positions are
/// ~3.3 GB and a couple of minutes; beyond that the read is refused.
constexpr int kMaxDatasetPositions = 1'000'000;

/// Columns of a CSV header.
constexpr int kMaxCsvColumns = 10'000;

/// report --pdf: the PDF Chromium may write (a certificate is ~100 KB), and
/// the longest --pdf-timeout.
constexpr long long kMaxPdfBytes = 256LL << 20;  ///< the largest PDF accepted
constexpr double kMaxPdfTimeoutS = 3600.0;       ///< the longest --pdf-timeout (s)

/// Values of flags that enter the arithmetic of simulate, design and noise:
/// ranges that keep every number written finite (simulate --sigma 1e308
/// overflowed to -inf, noise --rate 1e-308 gave NaN times). Generous for any
/// instrument: output units may be counts.
constexpr double kMaxNoiseSigma = 1e6;              ///< --sigma, --vibration (output units)
constexpr double kMaxAngleSigmaArcsec = 1'296'000;  ///< one turn
constexpr double kMinSampleRateHz = 1e-6;           ///< one sample in 11.6 days
constexpr double kMaxSampleRateHz = 1e9;            ///< --rate
constexpr double kMaxAbsTiltDeg = 360.0;            ///< --tilt, --overshoot
constexpr double kMaxAbsTemperatureC = 1000.0;      ///< --temps
constexpr double kMaxTemperatureNoiseC = 100.0;     ///< --temp-noise
constexpr double kMaxDurationS = 1e9;               ///< --dwell, --dwell-s, --move-s: 31 years
constexpr double kMinNominalScale = 1e-12;          ///< --nominal-scale (output units per g)
constexpr double kMaxNominalScale = 1e12;           ///< --nominal-scale

}  // namespace abical::limits

// =============================================================================
/// \file
/// \details Progress of a long computation, for a caller that wants to show it: the
/// library never prints; it calls this with how much of the work is done.
// =============================================================================
namespace abical {

/// `done` of `total` units (random starts, trials, bytes read, fits), done <=
/// total, called one call at a time (never concurrently), possibly from a
/// worker thread. Empty: no progress is reported. A progress callback must
/// not throw.
using ProgressFn = std::function<void(int64_t done, int64_t total)>;

}  // namespace abical

#endif  // ABICAL_STATUS_H_
