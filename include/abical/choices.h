// The words each enumerated option accepts: one list per option, read both by
// the config's validation (options.h, ingest.h) and by the command line, which
// checks a flag's word at parse time and blames the flag.
#ifndef ABICAL_CHOICES_H_
#define ABICAL_CHOICES_H_

#include <array>
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace abical::choices {

inline constexpr std::array<const char*, 2> kModelType = {"full", "linear"};      // model.type
inline constexpr std::array<const char*, 3> kLoss = {"none", "huber", "cauchy"};  // robust.loss
inline constexpr std::array<const char*, 2> kGravityUnit = {"g", "m/s2"};         // gravity.unit
inline constexpr std::array<const char*, 2> kOrientation = {"known",
                                                            "unknown"};  // ingest.orientation
inline constexpr std::array<const char*, 3> kLogFormat = {"auto", "csv",
                                                          "imu_tk"};         // ingest.format
inline constexpr std::array<const char*, 2> kRowSigma = {"mean", "sample"};  // ingest.row_sigma
inline constexpr std::array<const char*, 3> kMisfit = {"estimate", "scale",
                                                       "none"};  // noise.misfit

template <std::size_t N>
bool IsOneOf(std::string_view v, const std::array<const char*, N>& words) {
  for (const char* w : words)
    if (v == w) return true;
  return false;
}

// "none, huber or cauchy"
template <std::size_t N>
std::string OrList(const std::array<const char*, N>& words) {
  std::string s;
  for (std::size_t i = 0; i < N; ++i) {
    if (i > 0) s += i + 1 == N ? " or " : ", ";
    s += words[i];
  }
  return s;
}

template <std::size_t N>
std::vector<std::string> ToVector(const std::array<const char*, N>& words) {
  return std::vector<std::string>(words.begin(), words.end());
}

}  // namespace abical::choices

#endif  // ABICAL_CHOICES_H_
