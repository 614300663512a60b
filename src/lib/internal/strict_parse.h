// Strict parsers for text that comes from a flag or the environment: decimal
// numbers (no hex floats, no inf or nan, no spaces, no locale), RFC 3339
// times, and SOURCE_DATE_EPOCH. Each accepts exactly its grammar or refuses.
#ifndef ABICAL_STRICT_PARSE_H_
#define ABICAL_STRICT_PARSE_H_

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "abical/status.h"

namespace abical {

// The length of the longest prefix of `s` that is a decimal number:
// [+-]? (digits [. digits?] | . digits) ([eE] [+-]? digits)?; 0 when none.
size_t DecimalPrefix(std::string_view s);

// All of `s` as a finite decimal number (DecimalPrefix's grammar; 1e999,
// 0x1p-2, inf, nan, " 1" are refused). False when it is not.
bool ParseDecimal(std::string_view s, double* v);

// The latest time abical writes or reads: 9999-12-31T23:59:59Z.
constexpr int64_t kMaxEpochSeconds = 253402300799;

// An RFC 3339 time -> seconds since 1970 UTC: YYYY-MM-DDTHH:MM:SS with an
// optional fraction (dropped) and Z or +HH:MM / -HH:MM (T and Z also in
// lower case); also the date alone (midnight UTC) and the time without an
// offset (UTC), abical's older forms. Every field has its exact number of
// digits (no sign, no space), the date is a date of the calendar, and the
// result lies in 1970..9999. Refusals name `what`.
Expected<int64_t> ParseRfc3339(const std::string& text, const std::string& what);

// SOURCE_DATE_EPOCH (reproducible-builds.org): nullopt when unset or empty,
// else a whole number of seconds in 0..kMaxEpochSeconds (digits only), or an
// error naming the variable.
Expected<std::optional<int64_t>> SourceDateEpoch();

}  // namespace abical

#endif  // ABICAL_STRICT_PARSE_H_
