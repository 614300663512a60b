// Strict parsers of numbers, RFC 3339 times and SOURCE_DATE_EPOCH
// (declared in status.h).
#include "abical/status.h"

#include <charconv>
#include <cmath>
#include <cstdlib>

namespace abical {
namespace {

bool Digit(char c) { return c >= '0' && c <= '9'; }

size_t Digits(std::string_view s, size_t at) {
  size_t n = 0;
  while (at + n < s.size() && Digit(s[at + n])) ++n;
  return n;
}

// Exactly `n` digits at `at` as a number, else -1.
int Fixed(std::string_view s, size_t at, size_t n) {
  if (at + n > s.size()) return -1;
  int v = 0;
  for (size_t i = 0; i < n; ++i) {
    if (!Digit(s[at + i])) return -1;
    v = v * 10 + (s[at + i] - '0');
  }
  return v;
}

// Days since 1970-01-01 of a proleptic Gregorian date (Howard Hinnant's
// days_from_civil).
int64_t DaysFromCivil(int64_t y, int m, int d) {
  y -= m <= 2;
  const int64_t era = (y >= 0 ? y : y - 399) / 400;
  const int64_t yoe = y - era * 400;
  const int64_t doy = (153 * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const int64_t doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + doe - 719468;
}

int DaysInMonth(int y, int m) {
  static const int kDays[] = {31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  const bool leap = (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
  return m == 2 && leap ? 29 : kDays[m - 1];
}

}  // namespace

size_t DecimalPrefix(std::string_view s) {
  size_t i = 0;
  if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
  const size_t whole = Digits(s, i);
  i += whole;
  size_t frac = 0;
  if (i < s.size() && s[i] == '.') {
    frac = Digits(s, i + 1);
    if (whole == 0 && frac == 0) return 0;
    i += 1 + frac;
  }
  if (whole == 0 && frac == 0) return 0;
  if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
    size_t j = i + 1;
    if (j < s.size() && (s[j] == '+' || s[j] == '-')) ++j;
    const size_t exp = Digits(s, j);
    if (exp > 0) i = j + exp;
  }
  return i;
}

bool ParseDecimal(std::string_view s, double* v) {
  if (s.empty() || DecimalPrefix(s) != s.size()) return false;
  const char* b = s.data() + (s[0] == '+');  // from_chars takes no '+'
  const auto r = std::from_chars(b, s.data() + s.size(), *v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size() && std::isfinite(*v);
}

Expected<int64_t> ParseRfc3339(const std::string& text, const std::string& what) {
  const std::string_view s = text;
  auto bad = [&](const std::string& why) {
    return InvalidInput(what + ": '" + text + "' is not an RFC 3339 time YYYY-MM-DDTHH:MM:SSZ (" +
                        why + ")");
  };
  const int y = Fixed(s, 0, 4), mo = Fixed(s, 5, 2), d = Fixed(s, 8, 2);
  if (s.size() < 10 || y < 0 || mo < 0 || d < 0 || s[4] != '-' || s[7] != '-')
    return bad("the date is not YYYY-MM-DD in digits");
  if (y < 1970 || mo < 1 || mo > 12 || d < 1 || d > DaysInMonth(y, mo))
    return bad("not a date of the calendar from 1970 on");
  int64_t t = DaysFromCivil(y, mo, d) * 86400;
  if (s.size() == 10) return t;
  if (s[10] != 'T' && s[10] != 't') return bad("a T must follow the date");
  const int h = Fixed(s, 11, 2), mi = Fixed(s, 14, 2), sec = Fixed(s, 17, 2);
  if (s.size() < 19 || h < 0 || mi < 0 || sec < 0 || s[13] != ':' || s[16] != ':')
    return bad("the time is not HH:MM:SS in digits");
  if (h > 23 || mi > 59 || sec > 60) return bad("not a time of the day");
  t += h * 3600 + mi * 60 + sec;
  size_t at = 19;
  if (at < s.size() && s[at] == '.') {
    const size_t n = Digits(s, at + 1);
    if (n == 0 || n > 9) return bad("a fraction of a second has 1 to 9 digits");
    at += 1 + n;
  }
  if (at == s.size()) {  // no offset: UTC, abical's older form
  } else if ((s[at] == 'Z' || s[at] == 'z') && at + 1 == s.size()) {
  } else if ((s[at] == '+' || s[at] == '-') && at + 6 == s.size() && s[at + 3] == ':') {
    const int oh = Fixed(s, at + 1, 2), om = Fixed(s, at + 4, 2);
    if (oh < 0 || om < 0 || oh > 23 || om > 59) return bad("the offset is not +HH:MM");
    t -= (s[at] == '+' ? 1 : -1) * static_cast<int64_t>(oh * 3600 + om * 60);
  } else {
    return bad("after the seconds: Z, +HH:MM or -HH:MM and nothing more");
  }
  if (t < 0 || t > kMaxEpochSeconds) return bad("outside 1970..9999 in UTC");
  return t;
}

Expected<std::optional<int64_t>> SourceDateEpoch() {
  const char* e = std::getenv("SOURCE_DATE_EPOCH");
  if (e == nullptr || *e == '\0') return std::optional<int64_t>();
  const std::string_view s = e;
  int64_t v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (Digits(s, 0) != s.size() || r.ec != std::errc() || v > kMaxEpochSeconds) {
    std::string shown;
    for (unsigned char c : s.substr(0, 40))
      shown += c >= 32 && c < 127 ? static_cast<char>(c) : '?';
    return InvalidInput("SOURCE_DATE_EPOCH: '" + shown + (s.size() > 40 ? "...'" : "'") +
                        " is not a whole number of seconds in 0.." +
                        std::to_string(kMaxEpochSeconds) +
                        " (9999-12-31T23:59:59Z); unset it to use the clock");
  }
  return std::optional<int64_t>(v);
}

}  // namespace abical
