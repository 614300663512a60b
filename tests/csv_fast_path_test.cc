// The CSV reader's in-place number parsing must accept and refuse exactly
// what the careful per-field path does, with the same messages.
#include "abical/csv.h"

#include <gtest/gtest.h>

#include <cmath>

#include "abical/dataset.h"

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

}  // namespace
}  // namespace abical
