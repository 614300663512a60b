// The library's "calibrate this file" (LoadObservations + Calibrate +
// ResultFileText) against `abical calibrate -o`, on every input kind; the
// config's ingest and static keys, their flags and their validation.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include <sstream>

#include "abical/calibrate.h"
#include "abical/config.h"
#include "abical/ingest.h"
#include "abical/model.h"
#include "abical/simulate.h"
#include "estimation/gravity_fit.h"
#include "test_support.h"

namespace abical {
namespace {

// The truth a tumble can determine: the gauge's three misalignments at 0.
Calibration GaugeTruth() {
  Calibration c = test::QuartzFlexTruth();
  for (ParamId id : GravityNormHeld()) c.Set(id, 0.0);
  return c;
}

// 16 directions spread over the whole sphere (a Fibonacci lattice) as
// (tilt, rotary): f = (sin r cos t, cos r cos t, -sin t).
Scheme TumbleScheme() {
  constexpr int kOrientations = 16;
  const double golden_angle = M_PI * (3.0 - std::sqrt(5.0));
  Scheme s;
  s.name = "tumble";
  for (int k = 0; k < kOrientations; ++k) {
    const double z = 1.0 - 2.0 * (k + 0.5) / kOrientations;
    const double r = std::sqrt(1.0 - z * z);
    const double x = r * std::cos(golden_angle * k), y = r * std::sin(golden_angle * k);
    s.positions.push_back({-std::asin(z) / kDegToRad, std::atan2(x, y) / kDegToRad});
  }
  return s;
}

struct Files {
  test::TempDir dir;
  std::string config = dir.File("config.yaml");
  std::string data = dir.File("data.csv");
  std::string result = dir.File("result.yaml");
};

// The library's result file text for `data_path` with the config file at
// `config_path` (and, if given, other ingest options).
std::string LibraryResultText(const std::string& config_path, const std::string& data_path,
                              const IngestOptions* ingest_override = nullptr) {
  auto config = LoadConfigFile(config_path);
  EXPECT_TRUE(config.ok()) << config.status().message();
  if (!config.ok()) return "";
  const IngestOptions ingest = ingest_override ? *ingest_override : config->ingest;
  auto obs = LoadObservations(data_path, ingest);
  EXPECT_TRUE(obs.ok()) << obs.status().message();
  if (!obs.ok()) return "";
  auto result = Calibrate(*obs, *config);
  EXPECT_TRUE(result.ok()) << result.status().message();
  if (!result.ok()) return "";
  return ResultFileText(*result, *obs);
}

// `text` without its provenance: section (the command line, the time and the
// inputs' digests, which only the command line records).
std::string WithoutProvenance(const std::string& text) {
  std::istringstream in(text);
  std::string out;
  bool inside = false;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("provenance:", 0) == 0) {
      inside = true;
      continue;
    }
    if (inside && line.rfind("  ", 0) == 0) continue;
    inside = false;
    out += line + "\n";
  }
  return out;
}

// The CLI's result file, less its provenance (checked to be there).
std::string CliResultText(const Files& f, const std::string& flags = "") {
  auto run =
      test::RunCli("calibrate '" + f.config + "' '" + f.data + "' -o '" + f.result + "' " + flags);
  EXPECT_EQ(run.exit_code, 0) << run.err;
  if (!test::FileExists(f.result)) return "";
  const std::string text = test::ReadText(f.result);
  EXPECT_NE(text.find("\nprovenance:"), std::string::npos);
  return WithoutProvenance(text);
}

ContinuousSimulationOptions TurntableLog() {
  ContinuousSimulationOptions so;
  so.sigma = 2e-5;
  so.dwell_s = 8.0;
  so.dwell_jitter = 0.3;
  so.seed = 9;
  return so;
}

TEST(CalibrateApi, APositionsCsvGivesTheCliResultFileByteForByte) {
  Files f;
  ContinuousSimulationOptions so = TurntableLog();
  so.labelled = true;
  ASSERT_TRUE(WriteContinuousCsv(f.data, test::QuartzFlexTruth(), EightPositionScheme(), so).ok());
  test::WriteText(f.config, "sensor: {output_unit: mA, nominal_scale: 1.25}\n");
  auto obs = LoadObservations(f.data, IngestOptions());
  ASSERT_TRUE(obs.ok()) << obs.status().message();
  EXPECT_EQ(obs->kind, InputKind::kPositions);
  EXPECT_EQ(obs->data.positions.size(), 8u);
  EXPECT_TRUE(obs->intervals.empty());
  const std::string cli = CliResultText(f);
  ASSERT_FALSE(cli.empty());
  EXPECT_EQ(LibraryResultText(f.config, f.data), cli);
  EXPECT_EQ(cli.find("static_intervals:"), std::string::npos);
}

TEST(CalibrateApi, AContinuousLogMatchedToTheSchemeGivesTheCliResultFileByteForByte) {
  Files f;
  ASSERT_TRUE(
      WriteContinuousCsv(f.data, test::QuartzFlexTruth(), EightPositionScheme(), TurntableLog())
          .ok());
  test::WriteText(f.config,
                  "plan: {scheme: eight}\nsensor: {nominal_scale: 1.25}\n"
                  "model: {turntable: [tilt_axis_level]}\n");
  auto config = LoadConfigFile(f.config);
  ASSERT_TRUE(config.ok()) << config.status().message();
  auto obs = LoadObservations(f.data, config->ingest);
  ASSERT_TRUE(obs.ok()) << obs.status().message();
  EXPECT_EQ(obs->kind, InputKind::kContinuousLog);
  EXPECT_EQ(obs->intervals.size(), 8u);
  EXPECT_EQ(obs->scheme.positions.size(), 8u);
  const std::string cli = CliResultText(f);
  ASSERT_FALSE(cli.empty());
  EXPECT_NE(cli.find("static_intervals:"), std::string::npos);
  EXPECT_EQ(LibraryResultText(f.config, f.data), cli);
}

TEST(CalibrateApi, ATumbleLogGivesTheCliResultFileByteForByte) {
  Files f;
  ContinuousSimulationOptions so;
  so.sigma = 2e-4;
  so.dwell_s = 5.0;
  so.seed = 4;
  ASSERT_TRUE(WriteContinuousCsv(f.data, GaugeTruth(), TumbleScheme(), so).ok());
  // The orientation from the config here; the CLI test below gives it as a flag.
  test::WriteText(f.config,
                  "sensor: {output_unit: mA, nominal_scale: 1.25}\n"
                  "ingest: {orientation: unknown, format: csv}\n");
  auto config = LoadConfigFile(f.config);
  ASSERT_TRUE(config.ok()) << config.status().message();
  auto obs = LoadObservations(f.data, config->ingest);
  ASSERT_TRUE(obs.ok()) << obs.status().message();
  EXPECT_EQ(obs->kind, InputKind::kTumbleLog);
  EXPECT_FALSE(obs->OrientationKnown());
  EXPECT_EQ(obs->format, "csv");
  EXPECT_EQ(obs->intervals.size(), 16u);
  auto result = Calibrate(*obs, *config);
  ASSERT_TRUE(result.ok()) << result.status().message();
  EXPECT_EQ(result->model, "gravity_norm");
  const std::string cli = CliResultText(f);
  ASSERT_FALSE(cli.empty());
  EXPECT_EQ(ResultFileText(*result, *obs), cli);

  // The same file with the orientation as a flag, the config without it.
  test::WriteText(f.config, "sensor: {output_unit: mA, nominal_scale: 1.25}\n");
  EXPECT_EQ(CliResultText(f, "--orientation unknown --format csv"), cli);
}

TEST(CalibrateApi, StaticKeysOfTheConfigTakeEffectAndFlagsOverrideThem) {
  Files f;
  ASSERT_TRUE(
      WriteContinuousCsv(f.data, test::QuartzFlexTruth(), EightPositionScheme(), TurntableLog())
          .ok());
  // A settling cut of 1.5 s: every used part starts 1.5 s into its quiet run.
  test::WriteText(f.config,
                  "sensor: {nominal_scale: 1.25}\nstatic:\n  settle_s: 1.5\n"
                  "  min_dwell_s: 4\n");
  auto config = LoadConfigFile(f.config);
  ASSERT_TRUE(config.ok()) << config.status().message();
  EXPECT_EQ(config->ingest.static_detect.settle_s, 1.5);
  EXPECT_EQ(config->ingest.static_detect.min_dwell_s, 4.0);
  auto obs = LoadObservations(f.data, config->ingest);
  ASSERT_TRUE(obs.ok()) << obs.status().message();
  // Windows of 0.2 s: the cut is whole windows, at least settle_s.
  constexpr double kWindowS = 0.2;
  for (const auto& iv : obs->intervals) {
    EXPECT_GE(iv.used_start_s - iv.detected_start_s, 1.5 - 1e-9);
    EXPECT_LE(iv.used_start_s - iv.detected_start_s, 1.5 + kWindowS + 1e-9);
  }
  const std::string with_config = CliResultText(f);
  EXPECT_EQ(LibraryResultText(f.config, f.data), with_config);

  // --settle 0.5 overrides the config's 1.5: the library with 0.5 agrees, 1.5 does not.
  IngestOptions half = config->ingest;
  half.static_detect.settle_s = 0.5;
  const std::string with_flag = CliResultText(f, "--settle 0.5");
  EXPECT_NE(with_flag, with_config);
  EXPECT_EQ(LibraryResultText(f.config, f.data, &half), with_flag);

  // A minimum dwell longer than every dwell finds no position; --min-dwell 3 overrides it.
  test::WriteText(f.config, "static: {min_dwell_s: 30}\n");
  auto none = test::RunCli("calibrate '" + f.config + "' '" + f.data + "'");
  EXPECT_EQ(none.exit_code, 2);
  EXPECT_NE(none.err.find("static"), std::string::npos) << none.err;
  auto cfg30 = LoadConfigFile(f.config);
  ASSERT_TRUE(cfg30.ok());
  EXPECT_FALSE(LoadObservations(f.data, cfg30->ingest).ok());
  EXPECT_EQ(test::RunCli("calibrate '" + f.config + "' '" + f.data + "' --min-dwell 3").exit_code,
            0);
}

TEST(CalibrateApi, ValidationErrorsNameTheKey) {
  auto bad = ParseConfigYaml(
      "static:\n  settle_s: -1\n  noise_quantile: 2\n"
      "ingest:\n  orientation: sideways\n  format: xml\n",
      "c.yaml");
  ASSERT_FALSE(bad.ok());
  for (const char* key : {"c.yaml: static.settle_s", "c.yaml: static.noise_quantile",
                          "c.yaml: ingest.orientation", "c.yaml: ingest.format"})
    EXPECT_NE(bad.status().message().find(key), std::string::npos) << key << " in\n"
                                                                   << bad.status().message();
  auto unknown = ParseConfigYaml("static:\n  min_dwell: 3\ningest:\n  scheme: eight\n", "c.yaml");
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.status().message().find("unknown key 'static.min_dwell'"), std::string::npos)
      << unknown.status().message();
  EXPECT_NE(unknown.status().message().find("unknown key 'ingest.scheme'"), std::string::npos)
      << unknown.status().message();
  auto type = ParseConfigYaml("static: {min_dwell_s: long}\n", "c.yaml");
  ASSERT_FALSE(type.ok());
  EXPECT_NE(type.status().message().find("'static.min_dwell_s'"), std::string::npos);

  IngestOptions o;
  o.static_detect.settle_s = 0.5;
  o.static_detect.min_dwell_s = 0.8;  // not more than twice the 0.5 s settling cut
  Status s = o.Validate();
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("static.min_dwell_s"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("static.settle_s"), std::string::npos) << s.message();
  EXPECT_TRUE(IngestOptions().Validate().ok());

  // Every part validates itself; Config::Validate collects them all, with the source.
  NoiseOptions noise;
  noise.sigma = -1.0;
  EXPECT_NE(noise.Validate().message().find("noise.sigma must be >= 0"), std::string::npos);
  Config several;
  several.noise.sigma = -1.0;
  several.gravity.unit = "furlong";
  several.ingest.format = "xml";
  s = several.Validate();
  for (const char* line : {"config: noise.sigma", "config: gravity.unit", "config: ingest.format"})
    EXPECT_NE(s.message().find(line), std::string::npos) << line << " in\n" << s.message();

  // Config::Validate checks its ingest part, and the rule across parts.
  Config c;
  c.ingest.static_detect.window_s = 0.0;
  s = c.Validate();
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("config: static.window_s"), std::string::npos) << s.message();
  auto tumble_k2 =
      ParseConfigYaml("ingest: {orientation: unknown}\nmodel: {nonlinearity: true}\n", "c.yaml");
  ASSERT_FALSE(tumble_k2.ok());
  EXPECT_NE(tumble_k2.status().message().find("ingest.orientation unknown"), std::string::npos)
      << tumble_k2.status().message();
}

TEST(CalibrateApi, RefusesATumbleWithTermsItCannotEstimate) {
  Observations obs;
  obs.kind = InputKind::kTumbleLog;
  obs.data.source = "tumble.csv";
  Config c;
  c.model.nonlinearity = true;
  auto r = Calibrate(obs, c);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("tumble.csv"), std::string::npos) << r.status().message();
  EXPECT_NE(r.status().message().find("gravity_norm"), std::string::npos) << r.status().message();
}

TEST(CalibrateApi, RefusesAnInvalidConfig) {
  Observations obs;
  Config c;
  c.model.type = "quadratic";
  auto r = Calibrate(obs, c);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("model.type"), std::string::npos) << r.status().message();
}

}  // namespace
}  // namespace abical
