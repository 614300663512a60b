// Replays the fuzz seeds and every input a fuzzer ever crashed on
// (tests/fuzz/{seeds,regressions}/TARGET/) through the same checks as the
// libFuzzer targets, so that a fixed crash stays fixed in the normal suite
// (and under the sanitizers of the second CI build).
#include <gtest/gtest.h>

#include <string>

#include "fuzz/fuzz_checks.h"
#include "test_support.h"

namespace abical {
namespace {

struct Target {
  const char* name;
  std::string (*check)(const std::string&);
};

const Target kTargets[] = {{"csv", fuzz::CheckCsv},       {"config", fuzz::CheckConfig},
                           {"result", fuzz::CheckResult}, {"scheme", fuzz::CheckScheme},
                           {"truth", fuzz::CheckTruth},   {"svg", fuzz::CheckSvgPlot}};

TEST(FuzzRegression, SeedsAndFoundCrashesBehave) {
  int replayed = 0;
  for (const Target& t : kTargets) {
    for (const char* kind : {"seeds", "regressions"}) {
      const std::string dir = test::SourceDir() + "/tests/fuzz/" + kind + "/" + t.name;
      for (const std::string& f : test::ListDir(dir)) {
        if (f == ".gitkeep") continue;
        SCOPED_TRACE(dir + "/" + f);
        EXPECT_EQ(t.check(test::ReadText(dir + "/" + f)), "");
        ++replayed;
      }
    }
  }
  EXPECT_GE(replayed, 9);  // the committed seeds at least
}

// The seeds are meant to be accepted: a seed that fails to parse covers
// only the error path.
TEST(FuzzRegression, SeedsAreValidInputs) {
  const std::string seeds = test::SourceDir() + "/tests/fuzz/seeds/";
  for (const auto& f : test::ListDir(seeds + "csv")) {
    SCOPED_TRACE(f);
    auto d = ParseDatasetCsv(test::ReadText(seeds + "csv/" + f), f);
    EXPECT_TRUE(d.ok()) << d.status().message();
  }
  for (const auto& f : test::ListDir(seeds + "config")) {
    auto c = ParseConfigYaml(test::ReadText(seeds + "config/" + f), f);
    EXPECT_TRUE(c.ok()) << c.status().message();
  }
  for (const auto& f : test::ListDir(seeds + "result")) {
    auto r = ParseResultYaml(test::ReadText(seeds + "result/" + f), f);
    EXPECT_TRUE(r.ok()) << r.status().message();
  }
  for (const auto& f : test::ListDir(seeds + "scheme")) {
    auto s = ParseSchemeYaml(test::ReadText(seeds + "scheme/" + f), f);
    EXPECT_TRUE(s.ok()) << s.status().message();
  }
}

}  // namespace
}  // namespace abical
