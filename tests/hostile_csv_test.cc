// Hostile CSV, round 3 (issue 26, classes 7, 8, 9, 15): spreadsheet formulas in
// every CSV writer's text cells, RFC 4180 doubled quotes read back, and units
// in brackets on the angle and time columns converted or refused.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "abical/apply.h"
#include "abical/ingest.h"
#include "abical/registry.h"
#include "abical/simulate.h"
#include "estimation/thermal.h"
#include "ingest/csv_text.h"
#include "test_support.h"

namespace abical {
namespace {

// The fields of the one line `line` as the reader (csv.h) reads them, with a
// position column first and vx, vy, vz after it.
struct Read {
  Status status;
  std::vector<std::string> labels;
  std::vector<std::vector<std::string>> extra;
  std::vector<std::vector<double>> values;  // vx vy vz tilt_deg time_s
};

Read ParseText(const std::string& text) {
  CsvSpec spec;
  spec.required = {"vx", "vy", "vz"};
  spec.optional = {"tilt_deg", "time_s"};
  spec.text_column = "position";
  spec.pass_extra = true;
  Read r;
  CsvHeaderInfo header;
  r.status = ParseCsvText(
      text, "t.csv", spec,
      [&](const CsvRow& row) {
        r.labels.emplace_back(row.text);
        std::vector<std::string> e;
        for (size_t k = 0; k < header.extra_names.size(); ++k)
          e.push_back(CsvUnquote(row.extra[k]));
        r.extra.push_back(e);
        r.values.push_back(
            {row.values[0], row.values[1], row.values[2], row.values[3], row.values[4]});
        return Status::Ok();
      },
      &header);
  return r;
}

// The strings an adversary puts in a cell (no CR/LF: the reader reads lines).
const std::vector<std::string>& HostileStrings() {
  static const std::vector<std::string> s = {"a\",b",
                                             "\"",
                                             "\"\"",
                                             "a\"\"b",
                                             "x;y",
                                             "x\ty",
                                             "#not a comment",
                                             " edge ",
                                             "=1+1",
                                             "\t=1+1",
                                             "+SUM(A1)",
                                             "-2+3",
                                             "@cmd",
                                             "SN-7;=cmd|' /C calc'!A0",
                                             "\xef\xbc\x9d"
                                             "1+1",
                                             "\xe2\x82\xac",
                                             "'quoted",
                                             "\"\"\"",
                                             "a,\"b\";c\td"};
  return s;
}

TEST(HostileCsv, FormulaLeadingCellsAreNeutralisedNumbersAreNot) {
  EXPECT_EQ(CsvTextCell("=1+1"), "'=1+1");
  EXPECT_EQ(CsvTextCell("@SUM(A1)"), "'@SUM(A1)");
  EXPECT_EQ(CsvTextCell("+cmd"), "'+cmd");
  EXPECT_EQ(CsvTextCell("-2+3"), "'-2+3");
  EXPECT_EQ(CsvTextCell("\t=1+1"), "\"'\t=1+1\"");  // tab kept, quoted: not "=1+1"
  EXPECT_EQ(CsvTextCell("\r=1+1"), "\"'\r=1+1\"");
  EXPECT_EQ(CsvTextCell("\xef\xbc\x9d"
                        "1"),
            "'\xef\xbc\x9d"
            "1");  // full-width '='
  EXPECT_EQ(CsvTextCell("-inf"), "'-inf");
  EXPECT_EQ(CsvTextCell("--1"), "'--1");
  // Numbers stay numbers (apply carries numeric columns through this).
  for (const char* n : {"-1.5", "+2", "-1.25e-3", "-0", "+.5", "12", "-7E+3"}) {
    EXPECT_EQ(CsvTextCell(n), n);
  }
  EXPECT_EQ(CsvTextCell(""), "");
  EXPECT_EQ(CsvTextCell("plain"), "plain");
}

TEST(HostileCsv, AnySeparatorOfACommonDialectIsQuoted) {
  // A ';' spreadsheet must see one cell, not "SN-7" and a formula.
  EXPECT_EQ(CsvTextCell("SN-7;=cmd|x"), "\"SN-7;=cmd|x\"");
  EXPECT_EQ(CsvQuote("a\tb"), "\"a\tb\"");
  EXPECT_EQ(CsvQuote("a,b"), "\"a,b\"");
  EXPECT_EQ(CsvQuote("a\"b"), "\"a\"\"b\"");
  EXPECT_EQ(CsvQuote("a\nb"), "\"a\nb\"");
}

TEST(HostileCsv, RegistryExportUsesTheOneGuard) {
  std::vector<RegistryRecord> h(1);
  h[0].serial = "SN-7;=cmd|' /C calc'!A0";
  h[0].model = "\t=1+1";
  h[0].run_utc = "2026-01-01T00:00:00Z";
  h[0].parameters = {{ParamId::kBiasX, 1e-3, 1e-5}};
  const std::string csv = HistoryCsv(h);
  EXPECT_NE(csv.find(",\"SN-7;=cmd|' /C calc'!A0\","), std::string::npos) << csv;
  EXPECT_NE(csv.find(",\"'\t=1+1\","), std::string::npos) << csv;
}

// The reproducer of class 7: apply carried `\t=1+1` as `=1+1` (its tab lost).
TEST(HostileCsv, ApplyNeutralisesCarriedFormulasAndKeepsNumbers) {
  test::TempDir dir;
  CalibrationResult r;
  r.calibration = test::QuartzFlexTruth();
  test::WriteText(dir.File("in.csv"),
                  "position,vx,vy,vz,note,gyro\n"
                  "=HYPERLINK(\"x\"),0,0,-1.25,\"\t=1+1\",-0.5\n"
                  "p2,0,0,-1.25,\"SN-7;=cmd|x\",+1e-3\n"
                  "p3,0,0,-1.25,@cmd,-2+3\n");
  auto out = ApplyCalibrationCsv(r, dir.File("in.csv"), ApplyOptions());
  ASSERT_TRUE(out.ok()) << out.status().message();
  const std::string& t = *out;
  EXPECT_NE(t.find("\n\"'=HYPERLINK(\"\"x\"\")\","), std::string::npos) << t;
  EXPECT_EQ(t.find("\n=HYPERLINK"), std::string::npos) << t;
  EXPECT_NE(t.find(",\"'\t=1+1\",-0.5\n"), std::string::npos) << t;
  EXPECT_NE(t.find(",\"SN-7;=cmd|x\",+1e-3\n"), std::string::npos) << t;
  EXPECT_NE(t.find(",'@cmd,'-2+3\n"), std::string::npos) << t;
  // No line of the output starts a cell with a formula character unquoted.
  size_t pos = 0;
  while ((pos = t.find_first_of(",\n", pos)) != std::string::npos) {
    ++pos;
    if (pos < t.size()) EXPECT_TRUE(t[pos] != '=' && t[pos] != '@') << t.substr(pos, 20);
  }
}

// The reproducer of class 8: "a"",b" was two fields.
TEST(HostileCsv, DoubledQuotesStayInOneField) {
  const Read r = ParseText("position,vx,vy,vz,note\n\"a\"\",b\",1,2,3,\"c\"\",d\"\"\"\n");
  ASSERT_TRUE(r.status.ok()) << r.status.message();
  ASSERT_EQ(r.labels.size(), 1u);
  EXPECT_EQ(r.labels[0], "a\",b");
  EXPECT_EQ(r.extra[0][0], "c\",d\"");
  EXPECT_EQ(r.values[0][2], 3.0);
}

// Writer to reader for every hostile string, as a label and as a carried cell.
TEST(HostileCsv, WhatTheWriterWritesTheReaderReadsBack) {
  std::string text = "position,vx,vy,vz,note\n";
  for (const std::string& s : HostileStrings()) {
    text += CsvQuote(s) + ",1,2,3," + CsvQuote(s) + "\n";
  }
  const Read r = ParseText(text);
  ASSERT_TRUE(r.status.ok()) << r.status.message() << "\n" << text;
  ASSERT_EQ(r.labels.size(), HostileStrings().size());
  for (size_t k = 0; k < r.labels.size(); ++k) {
    EXPECT_EQ(r.labels[k], HostileStrings()[k]);
    EXPECT_EQ(r.extra[k][0], HostileStrings()[k]);
    EXPECT_EQ(r.values[k][0], 1.0);
  }
  // Through the guard: the text with a "'" before it when it was formula-leading.
  text = "position,vx,vy,vz,note\n";
  for (const std::string& s : HostileStrings()) text += CsvTextCell(s) + ",1,2,3,x\n";
  const Read g = ParseText(text);
  ASSERT_TRUE(g.status.ok()) << g.status.message();
  for (size_t k = 0; k < g.labels.size(); ++k) {
    const std::string& s = HostileStrings()[k];
    EXPECT_EQ(g.labels[k], CsvLooksLikeFormula(s) ? "'" + s : s);
  }
}

// The reproducer of class 9: tilt_deg [rad] and time_s [ms] were read as deg and s.
TEST(HostileCsv, UnitsOnAngleAndTimeColumnsAreConverted) {
  const Read r = ParseText(
      "position,tilt_deg [rad],time_s [ms],vx,vy,vz\n"
      "a,1.5707963267948966,1500,1,2,3\n"
      "b,\"0.5\",2,1,2,3\n");
  ASSERT_TRUE(r.status.ok()) << r.status.message();
  EXPECT_NEAR(r.values[0][3], 90.0, 1e-12);
  EXPECT_NEAR(r.values[0][4], 1.5, 1e-15);
  EXPECT_NEAR(r.values[1][3], 0.5 * 180.0 / kPi, 1e-12);  // the slow path converts too
  EXPECT_NEAR(r.values[1][4], 2e-3, 1e-18);
  const Read a = ParseText("position,tilt_deg[arcsec],time_s [us],vx,vy,vz\na,3600,250,1,2,3\n");
  ASSERT_TRUE(a.status.ok()) << a.status.message();
  EXPECT_NEAR(a.values[0][3], 1.0, 1e-15);
  EXPECT_NEAR(a.values[0][4], 2.5e-4, 1e-18);
  const Read d = ParseText("position,tilt_deg [deg],time_s [s],vx,vy,vz\na,12.5,7,1,2,3\n");
  ASSERT_TRUE(d.status.ok()) << d.status.message();
  EXPECT_EQ(d.values[0][3], 12.5);  // its own unit: the very same number
  EXPECT_EQ(d.values[0][4], 7.0);
}

TEST(HostileCsv, AnUnknownUnitOnAnAngleOrTimeColumnIsRefusedNamingIt) {
  for (const char* header :
       {"position,tilt_deg [grad],vx,vy,vz", "position,time_s [min],vx,vy,vz"}) {
    const Read r = ParseText(std::string(header) + "\na,1,1,2,3\n");
    ASSERT_FALSE(r.status.ok()) << header;
    EXPECT_NE(r.status.message().find("t.csv:1:2: column '"), std::string::npos)
        << r.status.message();
    EXPECT_NE(r.status.message().find("does not convert"), std::string::npos) << r.status.message();
  }
  // A conversion that overflows is refused like any non-finite number.
  const Read big = ParseText("position,tilt_deg [rad],vx,vy,vz\na,1e307,1,2,3\n");
  ASSERT_FALSE(big.status.ok());
  EXPECT_NE(big.status.message().find("finite"), std::string::npos) << big.status.message();
}

TEST(HostileCsv, NegativeThermalPlateauLabelsReadBackAsWritten) {
  ThermalTruth truth;
  truth.base = test::QuartzFlexTruth();
  SimulationOptions o;
  o.samples_per_position = 2;
  const std::string csv = SimulateThermalCsv(truth, EightPositionScheme(), {-20.0}, o, 0.0);
  EXPECT_NE(csv.find("\n'-20C_1,"), std::string::npos) << csv.substr(0, 200);
  const Dataset d = SimulateThermalDataset(truth, EightPositionScheme(), {-20.0}, o, 0.0);
  EXPECT_EQ(d.positions[0].label, "'-20C_1");
}

}  // namespace
}  // namespace abical
