// The CSV reader's in-place number parsing must accept and refuse exactly
// what the careful per-field path does, with the same messages.
#include "abical/ingest.h"

#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

namespace abical {
namespace {

CsvSpec Spec() {
  CsvSpec s;
  s.required = {"a", "b"};
  s.optional = {"c"};
  s.text_column = "label";
  return s;
}

struct Parsed {
  Status status;
  std::vector<std::vector<double>> rows;
  std::vector<std::string> labels;
};

Parsed Parse(const std::string& text) {
  Parsed p;
  CsvHeaderInfo h;
  p.status = ParseCsvText(
      text, "t.csv", Spec(),
      [&](const CsvRow& r) {
        p.rows.push_back({r.values[0], r.values[1], r.values[2]});
        p.labels.emplace_back(r.text);
        return Status::Ok();
      },
      &h);
  return p;
}

TEST(CsvFastPath, AcceptsSpacesSignsQuotesAndExponents) {
  Parsed p = Parse("label,a,b,c\r\nx, +1.5 ,\"-2e-3\",3\r\n\"y z\",  7,8 , 9\t\n");
  ASSERT_TRUE(p.status.ok()) << p.status.message();
  ASSERT_EQ(p.rows.size(), 2u);
  EXPECT_EQ(p.rows[0][0], 1.5);
  EXPECT_EQ(p.rows[0][1], -2e-3);
  EXPECT_EQ(p.rows[0][2], 3.0);
  EXPECT_EQ(p.labels[1], "y z");
  EXPECT_EQ(p.rows[1][0], 7.0);
  EXPECT_EQ(p.rows[1][1], 8.0);
  EXPECT_EQ(p.rows[1][2], 9.0);
}

TEST(CsvFastPath, OptionalColumnResetsBetweenRowsOfTheSameShape) {
  Parsed p = Parse("label,a,b\nx,1,2\nx,3,4\n");
  ASSERT_TRUE(p.status.ok()) << p.status.message();
  EXPECT_TRUE(std::isnan(p.rows[1][2]));
}

TEST(CsvFastPath, RefusesWhatTheCarefulPathRefuses) {
  struct Case {
    const char* row;
    const char* message;
  };
  const Case cases[] = {
      {"x,1.5.2,3", "t.csv:2:2: column 'a': expected a number, found '1.5.2'"},
      {"x,1 2,3", "t.csv:2:2: column 'a': expected a number, found '1 2'"},
      {"x,,3,4", "t.csv:2:2: column 'a': expected a number, found ''"},
      {"x,1,2,", "t.csv:2:4: column 'c': expected a number, found ''"},
      {"x,nan,3", "t.csv:2:2: column 'a': expected a finite number"},
      {"x,inf,3", "t.csv:2:2: column 'a': expected a finite number"},
      {"x,1e999,3", "t.csv:2:2: column 'a': expected a finite number"},
      {"x,1,0x10", "t.csv:2:3: column 'b': expected a number, found '0x10'"},
      {"x,1,2,3,4", "t.csv:2: 5 fields where the header (line 1) has 4"},
      {"x,1", "t.csv:2: 2 fields where the header (line 1) has 4 (a truncated line?)"},
      {",1,2,3", "t.csv:2:1: column 'label'"},
  };
  for (const Case& c : cases) {
    Parsed p = Parse(std::string("label,a,b,c\n") + c.row + "\n");
    ASSERT_FALSE(p.status.ok()) << c.row;
    EXPECT_NE(p.status.message().find(c.message), std::string::npos)
        << c.row << " -> " << p.status.message();
  }
}

TEST(CsvFastPath, DatasetRunsOfOneLabelAndReturnsToAnEarlierOne) {
  auto d = ParseDatasetCsv(
      "position,tilt_deg,rotary_deg,vx,vy,vz\n"
      "p1,0,0,1,2,3\np1,0,0,3,2,1\np2,90,0,0,0,1\np1,0,0,2,2,2\n",
      "d.csv");
  ASSERT_TRUE(d.ok()) << d.status().message();
  ASSERT_EQ(d->positions.size(), 2u);
  EXPECT_EQ(d->positions[0].count, 3);
  EXPECT_EQ(d->positions[0].mean[0], 2.0);
  EXPECT_EQ(d->positions[0].last_line, 5);
  EXPECT_EQ(d->positions[1].count, 1);
}

// The reader's own decimal parser (a plain decimal of up to 19 digits and a
// power of ten within 10^+-22, else std::from_chars) gives from_chars' value to
// the bit: random numbers in the forms logs use (fixed, many digits, exponents,
// negative zero, leading dot, the 2^53 edge), 3 per row.
TEST(CsvFastPath, NumbersEqualFromCharsToTheBit) {
  std::vector<std::string> fields = {"-0.0",
                                     ".5",
                                     "5.",
                                     "9007199254740992",
                                     "9007199254740993",
                                     "1e22",
                                     "1e23",
                                     "4.9e-324",
                                     "1.7976931348623157e308",
                                     "0.1",
                                     "-123456789012345678",
                                     "1234567890123456789012",
                                     "2.2250738585072014e-308",
                                     "1E-5",
                                     "1e+05",
                                     "0.30000000000000004"};
  uint64_t state = 12345;
  auto next = [&]() {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return state >> 11;
  };
  char buf[64];
  for (int i = 0; i < 6000; ++i) {
    const double mant = static_cast<double>(next()) / 9007199254740992.0 - 0.5;
    const int digits = 1 + static_cast<int>(next() % 18);
    const int exp = static_cast<int>(next() % 60) - 30;
    switch (i % 3) {
      case 0:
        std::snprintf(buf, sizeof buf, "%.*f", digits, mant * std::pow(10.0, exp % 8));
        break;
      case 1:
        std::snprintf(buf, sizeof buf, "%.*e", digits, mant * std::pow(10.0, exp));
        break;
      default:
        std::snprintf(buf, sizeof buf, "%.*g", digits + 1, mant * std::pow(10.0, exp));
        break;
    }
    fields.push_back(buf);
  }
  while (fields.size() % 3 != 0) fields.push_back("1");
  std::string text = "label,a,b,c\n";
  for (size_t i = 0; i < fields.size(); i += 3)
    text += "x," + fields[i] + "," + fields[i + 1] + "," + fields[i + 2] + "\n";
  Parsed p = Parse(text);
  ASSERT_TRUE(p.status.ok()) << p.status.message();
  ASSERT_EQ(p.rows.size(), fields.size() / 3);
  for (size_t i = 0; i < fields.size(); ++i) {
    double want = 0.0;
    const std::string& f = fields[i];
    std::from_chars(f.data(), f.data() + f.size(), want);
    const double got = p.rows[i / 3][i % 3];
    EXPECT_EQ(std::memcmp(&got, &want, sizeof got), 0) << f << ": " << got << " vs " << want;
  }
}

}  // namespace
}  // namespace abical
