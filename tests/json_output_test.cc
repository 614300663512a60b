// --out-format json (abical/result.h): every file abical writes, as JSON with
// the same content as its YAML. The JSON is derived from the YAML text, so
// these tests are the guard that no key is lost and no number changes on
// the way: the same keys in the same order, at every level, and every
// number the same double.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cstdlib>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "abical/result.h"
#include "test_support.h"

namespace abical {
namespace {

using Json = nlohmann::ordered_json;

std::string Src(const std::string& rel) { return test::SourceDir() + "/" + rel; }

// Walks the YAML and the JSON together; adds "PATH: problem" to *errors.
void Same(const YAML::Node& y, const Json& j, const std::string& path,
          std::vector<std::string>* errors) {
  if (y.IsMap()) {
    if (!j.is_object()) return errors->push_back(path + ": not an object");
    if (y.size() != j.size()) errors->push_back(path + ": key count differs");
    auto it = j.begin();
    for (const auto& kv : y) {
      const std::string key = kv.first.Scalar();
      if (it == j.end() || it.key() != key) {
        errors->push_back(path + "/" + key + ": missing or out of order in the JSON");
        return;
      }
      Same(kv.second, it.value(), path + "/" + key, errors);
      ++it;
    }
  } else if (y.IsSequence()) {
    if (!j.is_array() || j.size() != y.size()) return errors->push_back(path + ": array differs");
    for (size_t i = 0; i < y.size(); ++i) Same(y[i], j[i], path + "/" + std::to_string(i), errors);
  } else if (y.IsScalar()) {
    const std::string s = y.Scalar();
    if (j.is_number()) {
      // The same double: strtod of the YAML text against the JSON's value.
      if (std::strtod(s.c_str(), nullptr) != j.get<double>()) {
        errors->push_back(path + ": " + s + " became " + j.dump());
      }
    } else if (j.is_string()) {
      if (j.get<std::string>() != s) errors->push_back(path + ": string differs");
    } else if (j.is_boolean()) {
      if ((s == "true") != j.get<bool>()) errors->push_back(path + ": boolean differs");
    } else if (!j.is_null()) {
      errors->push_back(path + ": scalar became " + j.dump());
    }
  }
}

std::vector<std::string> Compare(const std::string& yaml_text, const std::string& json_text) {
  std::vector<std::string> errors;
  Same(YAML::Load(yaml_text), Json::parse(json_text), "", &errors);
  return errors;
}

TEST(JsonOutput, ScalarsKeepTheirTypesAndEveryDigit) {
  const std::string yaml =
      "a: 1\nb: -2.5e-07\nc: 0.1000000000000000055511151231257827\nd: true\ne: \"1.5\"\n"
      "f: ~\ng: .nan\nh: [1, x, \"y\"]\ni: 18446744073709551615\nj: {k: [[1, 2], [3, 4]]}\n";
  auto json = YamlToJson(yaml, "t.yaml");
  ASSERT_TRUE(json.ok()) << json.status().message();
  const Json j = Json::parse(*json);
  EXPECT_EQ(j["a"], 1);
  EXPECT_EQ(j["b"].get<double>(), -2.5e-07);
  EXPECT_EQ(j["c"].get<double>(), 0.1);
  EXPECT_EQ(j["d"], true);
  EXPECT_EQ(j["e"], "1.5");  // quoted in the YAML: a string
  EXPECT_TRUE(j["f"].is_null());
  EXPECT_TRUE(j["g"].is_null());  // JSON has no NaN
  EXPECT_EQ(j["h"][1], "x");
  EXPECT_EQ(j["i"].get<unsigned long long>(), 18446744073709551615ULL);
  EXPECT_EQ(j["j"]["k"][1][0], 3);
  EXPECT_TRUE(Compare(yaml, *json).empty());
}

TEST(JsonOutput, BadYamlIsRefusedWithTheSource) {
  auto json = YamlToJson("a: [1, 2\n", "broken.yaml");
  ASSERT_FALSE(json.ok());
  EXPECT_NE(json.status().message().find("broken.yaml"), std::string::npos);
}

// The guard: one calibration written as YAML and as JSON carries the same
// keys and numbers, whatever keys the result file gains.
// The provenance's command line names the output file, so it differs
// between the runs; everything else (run_utc fixed by SOURCE_DATE_EPOCH) is
// compared.
std::string WithoutCommandLine(const std::string& text, bool json) {
  if (json) {
    Json j = Json::parse(text);
    if (j.contains("provenance")) j["provenance"].erase("command_line");
    return j.dump(2);
  }
  std::string out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (line.rfind("  command_line:", 0) != 0) out += line + "\n";
  return out;
}

TEST(JsonOutput, CalibrateResultJsonHasTheYamlsKeysAndNumbers) {
  test::TempDir dir;
  setenv("SOURCE_DATE_EPOCH", "1765000000", 1);
  const std::string cfg = Src("configs/eight_position.yaml");
  const std::string csv = Src("datasets/abi_eight.csv");
  ASSERT_EQ(test::RunCli("calibrate " + cfg + " " + csv + " -o " + dir.File("r.yaml")).exit_code,
            0);
  ASSERT_EQ(test::RunCli("calibrate " + cfg + " " + csv + " -o " + dir.File("r.json")).exit_code,
            0);
  ASSERT_EQ(
      test::RunCli("calibrate " + cfg + " " + csv + " --out-format json -o " + dir.File("r2.out"))
          .exit_code,
      0);
  unsetenv("SOURCE_DATE_EPOCH");
  const std::string yaml = WithoutCommandLine(test::ReadText(dir.File("r.yaml")), false);
  const std::string json_file = test::ReadText(dir.File("r.json"));
  ASSERT_EQ(json_file.front(), '{');
  const std::string json = WithoutCommandLine(json_file, true);
  EXPECT_EQ(json, WithoutCommandLine(test::ReadText(dir.File("r2.out")), true));
  const auto errors = Compare(yaml, json);
  EXPECT_TRUE(errors.empty()) << errors.front();
  const Json j = Json::parse(json);
  for (const char* key : {"K", "K_inv", "bias", "parameters", "covariance", "fit"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
}

TEST(JsonOutput, DesignAndMonteCarloWriteJson) {
  test::TempDir dir;
  const std::string cfg = Src("configs/eight_position.yaml");
  test::CliRun r = test::RunCli("design " + cfg + " --format yaml");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  test::CliRun rj = test::RunCli("design " + cfg + " --format json -o " + dir.File("d.json"));
  ASSERT_EQ(rj.exit_code, 0) << rj.err;
  EXPECT_EQ(rj.out, test::ReadText(dir.File("d.json")));
  auto errors = Compare(r.out, rj.out);
  EXPECT_TRUE(errors.empty()) << errors.front();

  const std::string truth = Src("datasets/abi_truth.yaml");
  ASSERT_EQ(test::RunCli("montecarlo " + cfg + " " + truth + " --trials 20 --seed 3 -o " +
                         dir.File("mc.yaml"))
                .exit_code,
            0);
  ASSERT_EQ(test::RunCli("montecarlo " + cfg + " " + truth + " --trials 20 --seed 3 -o " +
                         dir.File("mc.json"))
                .exit_code,
            0);
  errors = Compare(test::ReadText(dir.File("mc.yaml")), test::ReadText(dir.File("mc.json")));
  EXPECT_TRUE(errors.empty()) << errors.front();
}

TEST(JsonOutput, ABadOutFormatIsBlamedOnTheFlag) {
  test::TempDir dir;
  test::CliRun r =
      test::RunCli("calibrate " + Src("configs/eight_position.yaml") + " " +
                   Src("datasets/abi_eight.csv") + " --out-format xml -o " + dir.File("r.yaml"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("flag '--out-format': expected yaml or json, found 'xml'"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(test::FileExists(dir.File("r.yaml")));
  r = test::RunCli("design --format csv");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("flag '--format': expected one of text, yaml or json; found"),
            std::string::npos)
      << r.err;
}

}  // namespace
}  // namespace abical
