// Hostile results and options, round 3 (issue 26, classes 6, 17, 21): the
// derived K / K_inv / bias blocks checked against the parameters, names that
// are not UTF-8 escaped as \xNN in YAML, JSON and exports, and the option
// checks that the CLI and the Python module share.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "abical/calibrate.h"
#include "abical/qa.h"
#include "abical/result.h"
#include "abical/simulate.h"
#include "test_support.h"
#include "util/io_util.h"

namespace abical {
namespace {

CalibrationResult Fitted() {
  SimulationOptions so;
  so.samples_per_position = 50;
  so.sigma = 2e-5;
  so.seed = 5;
  auto r =
      FitWithConfig(SimulateDataset(test::QuartzFlexTruth(), EightPositionScheme(), so), Config());
  EXPECT_TRUE(r.ok()) << r.status().message();
  return *r;
}

// `text` with the first "key: ..." line's value after `key` replaced up to the
// end of its line.
std::string Replace(const std::string& text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  std::string t = text;
  return at == std::string::npos ? t : t.replace(at, from.size(), to);
}

// The reproducer of class 21: mis_xy edited to pi/2, the K block left as it was.
TEST(HostileResult, AParameterEditedWithoutItsKBlockIsRefusedNamingTheBlock) {
  const CalibrationResult r = Fitted();
  const std::string text = ResultToYaml(r);
  ASSERT_TRUE(ParseResultYaml(text, "r.yaml").ok());
  const std::string mis = "mis_xy: {value: " + FormatDouble(r.calibration.Get(ParamId::kMisXY));
  auto edited = ParseResultYaml(Replace(text, mis, "mis_xy: {value: 1.5707963267948966"), "r.yaml");
  ASSERT_FALSE(edited.ok());
  EXPECT_NE(edited.status().message().find("r.yaml:"), std::string::npos);
  EXPECT_NE(edited.status().message().find(": K does not match the parameters: entry ("),
            std::string::npos)
      << edited.status().message();
}

TEST(HostileResult, EditedKKInvOrBiasBlocksAreRefusedNamingEach) {
  const CalibrationResult r = Fitted();
  const std::string text = ResultToYaml(r);
  const std::string k = "K:\n  - [" + FormatDouble(r.K(0, 0));
  auto ek = ParseResultYaml(Replace(text, k, "K:\n  - [" + FormatDouble(r.K(0, 0) * 1.001)), "r");
  ASSERT_FALSE(ek.ok());
  EXPECT_NE(ek.status().message().find(": K does not match the parameters: entry (1,1)"),
            std::string::npos)
      << ek.status().message();
  const std::string ki = "K_inv:\n  - [" + FormatDouble(r.K_inv(0, 0));
  auto eki =
      ParseResultYaml(Replace(text, ki, "K_inv:\n  - [" + FormatDouble(-r.K_inv(0, 0))), "r");
  ASSERT_FALSE(eki.ok());
  EXPECT_NE(eki.status().message().find(": K_inv does not match"), std::string::npos)
      << eki.status().message();
  const std::string b = "bias: [" + FormatDouble(r.calibration.bias[0]);
  auto eb = ParseResultYaml(Replace(text, b, "bias: [0.5"), "r");
  ASSERT_FALSE(eb.ok());
  EXPECT_NE(eb.status().message().find(": bias does not match"), std::string::npos)
      << eb.status().message();
  // Rounding is not a mismatch: K written with 12 digits reads.
  char k12[64];
  std::snprintf(k12, sizeof(k12), "%.12g", r.K(0, 0));
  EXPECT_TRUE(ParseResultYaml(Replace(text, k, "K:\n  - [" + std::string(k12)), "r").ok());
}

TEST(HostileResult, ValidateResultChecksKOfAResultInMemory) {
  CalibrationResult r = Fitted();
  EXPECT_TRUE(ValidateResult(r, "mem").ok());
  r.calibration.Set(ParamId::kMisXY, kPi / 2);  // K left as it was
  const Status s = ValidateResult(r, "mem");
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("mem: K does not match the parameters"), std::string::npos)
      << s.message();
}

// The reproducer of class 17: a data file named d\xe9.csv.
TEST(HostileResult, NamesThatAreNotUtf8AreEscapedInYamlJsonAndExports) {
  EXPECT_EQ(EscapeNonUtf8("d\xe9.csv"), "d\\xe9.csv");
  EXPECT_EQ(EscapeNonUtf8("donn\xc3\xa9"
                          "es.csv"),
            "donn\xc3\xa9"
            "es.csv");                                                   // UTF-8 kept
  EXPECT_EQ(EscapeNonUtf8("\xc0\xaf"), "\\xc0\\xaf");                    // overlong '/'
  EXPECT_EQ(EscapeNonUtf8("\xed\xa0\x80"), "\\xed\\xa0\\x80");           // a surrogate
  EXPECT_EQ(EscapeNonUtf8("\xe2\x82"), "\\xe2\\x82");                    // truncated
  EXPECT_EQ(EscapeNonUtf8("\xf4\x90\x80\x80"), "\\xf4\\x90\\x80\\x80");  // > U+10FFFF
  EXPECT_EQ(EscapeNonUtf8("\xf0\x9f\x98\x80"), "\xf0\x9f\x98\x80");      // an emoji
  CalibrationResult r = Fitted();
  r.provenance.present = true;
  r.provenance.command_line = "abical calibrate c.yaml d\xe9.csv";
  r.provenance.inputs.push_back({"data", "d\xe9.csv", 10, std::string(64, 'a')});
  r.output_unit = "m\xe9";
  const std::string yaml = ResultToYaml(r);
  EXPECT_EQ(yaml.find('\xe9'), std::string::npos);
  auto back = ParseResultYaml(yaml, "r.yaml");
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->provenance.inputs[0].path, "d\\xe9.csv");
  EXPECT_EQ(ResultToYaml(*back), yaml);  // the same name escapes the same way
  auto json = YamlToJson(yaml, "r.yaml");
  ASSERT_TRUE(json.ok()) << json.status().message();
  EXPECT_NE(json->find("d\\\\xe9.csv"), std::string::npos);
  // A hand-edited file with the raw byte: JSON still possible, the byte escaped.
  auto raw = YamlToJson("name: \"d\xe9.csv\"\nx: d\xe9\n", "h.yaml");
  ASSERT_TRUE(raw.ok()) << raw.status().message();
  EXPECT_NE(raw->find("\"d\\\\xe9.csv\""), std::string::npos) << *raw;
  auto imucal = ToImucalJson(r, 9.80665, "m/s\xb2");  // exited 3 "internal error"
  ASSERT_TRUE(imucal.ok()) << imucal.status().message();
  EXPECT_NE(imucal->find("m/s\\\\xb2"), std::string::npos) << *imucal;
}

// The reproducer of class 6, the library side: the checks Python now calls.
TEST(HostileResult, OptionChecksSharedByTheCliAndPythonRefuseNanAndInf) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (double z : {nan, inf, -inf, 0.0, -1.0}) {
    DriftOptions o;
    o.z_threshold = z;
    EXPECT_FALSE(o.Validate().ok()) << z;
    const CalibrationResult r = Fitted();
    auto d = CompareResults(r, r, o);
    ASSERT_FALSE(d.ok()) << z;
    EXPECT_NE(d.status().message().find("--z"), std::string::npos) << d.status().message();
  }
  EXPECT_TRUE(DriftOptions().Validate().ok());
  for (double s : {nan, inf, -1.0}) {
    SimulationOptions o;
    o.sigma = s;
    const Status v = o.Validate();
    ASSERT_FALSE(v.ok()) << s;
    EXPECT_NE(v.message().find("--sigma"), std::string::npos) << v.message();
    o = SimulationOptions();
    o.angle_sigma_arcsec = s;
    EXPECT_FALSE(o.Validate().ok()) << s;
    o = SimulationOptions();
    o.sample_rate_hz = s;
    EXPECT_FALSE(o.Validate().ok()) << s;
  }
  SimulationOptions o;
  o.samples_per_position = 0;
  EXPECT_FALSE(o.Validate().ok());
  EXPECT_TRUE(SimulationOptions().Validate().ok());
  // The CLI refuses too (exit 2, the flag named): its range check on the flag
  // (status.h's limits) comes first, SimulationOptions::Validate after it.
  const test::CliRun run =
      test::RunCli("simulate --truth " + test::SourceDir() +
                   "/datasets/abi_truth.yaml --samples 5 --seed 1 --rate 0 -o /dev/null");
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.err.find("flag '--rate': 0 is out of range"), std::string::npos) << run.err;
}

}  // namespace
}  // namespace abical
