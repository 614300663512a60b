// What every reader must do with any bytes, shared by the libFuzzer targets
// (tests/fuzz/*_fuzz.cc) and the regression test that replays the seeds and
// every crash ever found (tests/fuzz_regression_test.cc). Each check returns
// "" when the reader behaved, or what went wrong.
#ifndef ABICAL_TESTS_FUZZ_FUZZ_CHECKS_H_
#define ABICAL_TESTS_FUZZ_FUZZ_CHECKS_H_

#include <cmath>
#include <string>

#include "abical/config.h"
#include "abical/dataset.h"
#include "abical/result.h"
#include "abical/scheme.h"
#include "abical/simulate.h"

namespace abical::fuzz {

inline bool NamesSource(const Status& s, const std::string& source) {
  return s.message().rfind(source, 0) == 0;
}

// A Dataset, or an error naming the source; a Dataset holds only finite
// statistics and consistent counts.
inline std::string CheckCsv(const std::string& bytes) {
  auto d = ParseDatasetCsv(bytes, "fuzz.csv");
  if (!d.ok()) return NamesSource(d.status(), "fuzz.csv") ? "" : "error without the source";
  long total = 0;
  for (const auto& p : d->positions) {
    if (p.count < 1 || p.label.empty()) return "a position without samples or label";
    total += p.count;
    if (!p.mean.allFinite() || !p.stddev.allFinite()) return "non-finite statistics";
  }
  return total == d->total_samples ? "" : "total_samples disagrees with the positions";
}

// A valid Config, or an error naming the source.
inline std::string CheckConfig(const std::string& bytes) {
  auto c = ParseConfigYaml(bytes, "fuzz.yaml");
  if (!c.ok()) return NamesSource(c.status(), "fuzz.yaml") ? "" : "error without the source";
  return c->Validate().ok() ? "" : "accepted a config that does not validate";
}

// A result it accepts survives a round trip through ResultToYaml.
inline std::string CheckResult(const std::string& bytes) {
  auto r = ParseResultYaml(bytes, "fuzz.yaml");
  if (!r.ok()) return NamesSource(r.status(), "fuzz.yaml") ? "" : "error without the source";
  const std::string again = ResultToYaml(*r);
  auto r2 = ParseResultYaml(again, "again.yaml");
  if (!r2.ok()) return "its own output does not read back: " + r2.status().message();
  return ResultToYaml(*r2) == again ? "" : "the round trip changed the result";
}

// A scheme it accepts survives a round trip through SchemeToYaml.
inline std::string CheckScheme(const std::string& bytes) {
  auto s = ParseSchemeYaml(bytes, "fuzz.yaml");
  if (!s.ok()) return NamesSource(s.status(), "fuzz.yaml") ? "" : "error without the source";
  auto s2 = ParseSchemeYaml(SchemeToYaml(*s), "again.yaml");
  if (!s2.ok()) return "its own output does not read back: " + s2.status().message();
  if (s2->name != s->name) return "the round trip changed the name";
  if (s2->positions.size() != s->positions.size()) return "the round trip changed the positions";
  for (size_t i = 0; i < s->positions.size(); ++i) {
    if (s2->positions[i].tilt_deg != s->positions[i].tilt_deg ||
        s2->positions[i].rotary_deg != s->positions[i].rotary_deg) {
      return "the round trip changed an angle";
    }
  }
  return "";
}

// A truth it accepts is finite and survives a round trip through TruthToYaml.
inline std::string CheckTruth(const std::string& bytes) {
  auto t = ParseTruthYaml(bytes, "fuzz.yaml");
  if (!t.ok()) return NamesSource(t.status(), "fuzz.yaml") ? "" : "error without the source";
  auto t2 = ParseTruthYaml(TruthToYaml(*t), "again.yaml");
  if (!t2.ok()) return "its own output does not read back: " + t2.status().message();
  for (int id = 0; id < kNumParams; ++id) {
    if (!std::isfinite(t->Get(id))) return "a non-finite parameter";
    if (t2->Get(id) != t->Get(id)) return "the round trip changed a value";
  }
  return "";
}

}  // namespace abical::fuzz

#endif  // ABICAL_TESTS_FUZZ_FUZZ_CHECKS_H_
