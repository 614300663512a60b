// The line protocol of abical run (src/lib/lab/line_protocol.h): command
// templates with fmt-style specs, PCRE2 reply patterns with named groups, and
// their refusals.
#include <gtest/gtest.h>

#include "lab/line_protocol.h"

namespace abical::lab {
namespace {

std::string Fill(const std::string& t, double tilt, double rotary) {
  TemplateValues v;
  v.numbers = {{"tilt", tilt}, {"rotary", rotary}};
  auto s = FormatTemplate(t, v);
  EXPECT_TRUE(s.ok()) << s.status().message();
  return s.ok() ? *s : "";
}

TEST(LabProtocol, TemplatesFormatAsPythonWould) {
  EXPECT_EQ(Fill("MOVE:TILT {tilt:.6f}", 35.264389682754654, 0), "MOVE:TILT 35.264390");
  EXPECT_EQ(Fill("GOTO T{tilt:+.4f} R{rotary:+.4f}", 215.26438968, 0), "GOTO T+215.2644 R+0.0000");
  EXPECT_EQ(Fill("{tilt:08.3f}", -1.5, 0), "-001.500");
  EXPECT_EQ(Fill("{rotary:d}", 0, 270.4), "270");
  EXPECT_EQ(Fill("{tilt:.3e}", 1234.5, 0), "1.234e+03");
  EXPECT_EQ(Fill("{tilt}", 0.1, 0), "0.1");  // shortest round trip
  EXPECT_EQ(Fill("{{literal}} {rotary:.1f}", 0, 90), "{literal} 90.0");
}

TEST(LabProtocol, BadTemplatesAreRefusedWithTheField) {
  const std::vector<std::string> names = {"tilt", "rotary"};
  EXPECT_TRUE(CheckTemplate("MOVE {tilt:.6f},{rotary:.6f}", names).ok());
  EXPECT_NE(CheckTemplate("MOVE {tlt}", names).message().find("unknown field {tlt}"),
            std::string::npos);
  EXPECT_NE(CheckTemplate("MOVE {tilt:.6x}", names).message().find("type 'x'"), std::string::npos);
  EXPECT_NE(CheckTemplate("MOVE {tilt", names).message().find("without its '}'"),
            std::string::npos);
  EXPECT_NE(CheckTemplate("MOVE }", names).message().find("a single '}'"), std::string::npos);
  EXPECT_NE(CheckTemplate("{tilt:.}", names).message().find("without a precision"),
            std::string::npos);
}

TEST(LabProtocol, PatternsGiveTheirNamedGroups) {
  auto p = Pattern::Compile("^(?P<tilt>[-+0-9.eE]+),(?P<rotary>[-+0-9.eE]+)$");
  ASSERT_TRUE(p.ok());
  auto m = p->Match("35.264390,-90.5");
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ((*m)["tilt"], "35.264390");
  EXPECT_EQ((*m)["rotary"], "-90.5");
  EXPECT_FALSE(p->Match("35.2;90").has_value());
  EXPECT_TRUE(CheckPattern(p->text(), {"tilt", "rotary"}).ok());
  EXPECT_NE(CheckPattern("^(?P<t>.*)$", {"tilt"}).message().find("no named group (?P<tilt>"),
            std::string::npos);
  EXPECT_NE(CheckPattern("^(OK", {}).message().find("missing closing parenthesis"),
            std::string::npos);
  // A reply of 64 KiB against a pattern that backtracks catastrophically ends,
  // unmatched, by the match limit.
  auto evil = Pattern::Compile("^(a+)+$");
  ASSERT_TRUE(evil.ok());
  EXPECT_FALSE(evil->Match(std::string(65536, 'a') + "b").has_value());
}

TEST(LabProtocol, NumbersAreWholeFields) {
  double v = 0;
  EXPECT_TRUE(ParseNumber("-1.5e3", &v));
  EXPECT_EQ(v, -1500.0);
  for (const char* bad : {"", "1.5x", "nan", "inf", "1e999", " 1"}) {
    EXPECT_FALSE(ParseNumber(bad, &v)) << bad;
  }
}

}  // namespace
}  // namespace abical::lab
