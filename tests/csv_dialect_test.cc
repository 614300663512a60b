// CSV as users have it: the separator sniffed (',' ';' tab), header names
// case-insensitive with units in brackets, a unit that contradicts the
// config refused, a decimal comma refused (never guessed), and a column
// mapping (--columns, columns:) that reads another tool's names.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "abical/config.h"
#include "abical/ingest.h"
#include "test_support.h"

namespace abical {
namespace {

CsvSpec Spec() {
  CsvSpec s;
  s.required = {"vx", "vy", "vz"};
  s.optional = {"time_s"};
  s.text_column = "position";
  s.aliases = {{"ax", "acc_x"}, {"ay", "acc_y"}, {"az", "acc_z"}};
  return s;
}

struct Parsed {
  Status status;
  std::vector<std::vector<double>> rows;
  std::vector<std::string> labels;
  CsvHeaderInfo header;
};

Parsed Parse(const std::string& text, const CsvSpec& spec = Spec()) {
  Parsed p;
  p.status = ParseCsvText(
      text, "t.csv", spec,
      [&](const CsvRow& r) {
        p.rows.push_back({r.values[0], r.values[1], r.values[2], r.values[3]});
        p.labels.emplace_back(r.text);
        return Status::Ok();
      },
      &p.header);
  return p;
}

void ExpectSameRows(const Parsed& a, const Parsed& b) {
  ASSERT_TRUE(a.status.ok()) << a.status.message();
  ASSERT_TRUE(b.status.ok()) << b.status.message();
  ASSERT_EQ(a.rows.size(), b.rows.size());
  for (size_t i = 0; i < a.rows.size(); ++i) {
    for (size_t j = 0; j < 3; ++j) EXPECT_EQ(a.rows[i][j], b.rows[i][j]) << i << "," << j;
    EXPECT_EQ(std::isnan(a.rows[i][3]), std::isnan(b.rows[i][3]));
    if (!std::isnan(a.rows[i][3])) EXPECT_EQ(a.rows[i][3], b.rows[i][3]);
  }
  EXPECT_EQ(a.labels, b.labels);
}

const char kComma[] = "position,vx,vy,vz,time_s\np1,0.5,-1.25e-3,+2,0.01\np2, 1 ,2,3,4e-2\n";

TEST(CsvDialect, SemicolonAndTabSeparatorsAreSniffed) {
  const Parsed comma = Parse(kComma);
  EXPECT_EQ(comma.header.separator, ',');
  std::string semi = kComma, tab = kComma;
  for (char& c : semi)
    if (c == ',') c = ';';
  for (char& c : tab)
    if (c == ',') c = '\t';
  const Parsed s = Parse(semi), t = Parse(tab);
  EXPECT_EQ(s.header.separator, ';');
  EXPECT_EQ(t.header.separator, '\t');
  ExpectSameRows(comma, s);
  ExpectSameRows(comma, t);
  // An empty field between tabs is an empty field (a tab is not skipped as a
  // blank into the next field): refused as such, in its own column.
  const Parsed gap = Parse("position\tvx\tvy\tvz\np\t1\t\t3\n");
  ASSERT_FALSE(gap.status.ok());
  EXPECT_NE(gap.status.message().find("t.csv:2:3: column 'vy': expected a number, found ''"),
            std::string::npos)
      << gap.status.message();
}

TEST(CsvDialect, DecimalCommaIsRefusedNotGuessed) {
  const Parsed p = Parse("position;vx;vy;vz\np1;0,5;1;2\n");
  ASSERT_FALSE(p.status.ok());
  EXPECT_NE(p.status.message().find("t.csv:2:2: column 'vx': expected a number, found '0,5'"),
            std::string::npos)
      << p.status.message();
  EXPECT_NE(p.status.message().find("decimal comma"), std::string::npos) << p.status.message();
}

TEST(CsvDialect, HeaderNamesAreCaseInsensitiveWithUnitsInBrackets) {
  const Parsed p = Parse("Position,VX [mA],Vy [mA], vz[mA] ,Time_S [s]\np1,1,2,3,4\n");
  ASSERT_TRUE(p.status.ok()) << p.status.message();
  EXPECT_EQ(p.rows[0], (std::vector<double>{1, 2, 3, 4}));
  EXPECT_EQ(p.labels[0], "p1");
  // No unit to check against: said in a note, once.
  int notes = 0;
  for (const auto& n : p.header.notes) notes += n.find("unit is 'mA'") != std::string::npos;
  EXPECT_EQ(notes, 1);
  EXPECT_EQ(NormalizeCsvHeaderName(" Acc_X [g] "), "acc_x");
  std::string unit;
  EXPECT_EQ(NormalizeCsvHeaderName("\"ax [m/s^2]\"", &unit), "ax");
  EXPECT_EQ(unit, "m/s^2");
}

TEST(CsvDialect, AUnitThatContradictsTheConfigIsRefused) {
  CsvSpec spec = Spec();
  spec.columns.output_unit = "g";
  const Parsed bad = Parse("position,vx [mA],vy [mA],vz [mA]\np1,1,2,3\n", spec);
  ASSERT_FALSE(bad.status.ok());
  EXPECT_NE(bad.status.message().find("t.csv:1:2: column 'vx [mA]' is in mA, but the config's "
                                      "sensor.output_unit is g"),
            std::string::npos)
      << bad.status.message();
  spec.columns.output_unit = "m/s2";
  EXPECT_TRUE(Parse("position,ax [m/s^2],ay [M/S2],az [m/s2]\np1,1,2,3\n", spec).status.ok());
  // A unit on a column that is not in output units is not compared.
  EXPECT_TRUE(Parse("position,vx,vy,vz,time_s [s]\np1,1,2,3,4\n", spec).status.ok());
}

TEST(CsvDialect, ColumnMapReadsAnotherToolsNames) {
  CsvSpec spec = Spec();
  auto map = ParseColumnMap("vx=X_acc, vy = Y_acc,vz=z_ACC,position=pose");
  ASSERT_TRUE(map.ok()) << map.status().message();
  spec.columns.map = *map;
  // vx is also a column of the file: the mapping wins, vx is not used.
  const Parsed p = Parse("pose,x_acc [g],y_acc,z_acc,vx\nA,1,2,3,99\n", spec);
  ASSERT_TRUE(p.status.ok()) << p.status.message();
  EXPECT_EQ(p.rows[0][0], 1);
  EXPECT_EQ(p.labels[0], "A");
  bool vx_ignored = false;
  for (const auto& n : p.header.notes)
    vx_ignored |= n.find("'vx' is not used") != std::string::npos;
  EXPECT_TRUE(vx_ignored);
  // A mapped source the header lacks: named, with where the mapping came from.
  const Parsed missing = Parse("pose,x_acc,y_acc\nA,1,2\n", spec);
  ASSERT_FALSE(missing.status.ok());
  EXPECT_NE(missing.status.message().find(
                "t.csv:1: column 'z_ACC' (--columns: read as 'vz') is not in the header"),
            std::string::npos)
      << missing.status.message();
}

TEST(CsvDialect, BadColumnMapsAreRefusedNamingTheEntry) {
  struct Case {
    std::string map, message;
  };
  for (const Case& c : std::vector<Case>{
           {"vq=acc_x", "--columns: unknown column 'vq' (expected one of position, tilt_deg"},
           {"vx=a,vx=b", "--columns: column 'vx' is mapped twice"},
           {"vx=a,vy=A", "--columns: header column 'A' is mapped to both 'vx' and 'vy'"},
           {"vx:acc_x", "--columns: expected TARGET=SOURCE (e.g. vx=acc_x), found 'vx:acc_x'"},
           {"vx=", "--columns: column 'vx' is mapped to an empty name"},
       }) {
    SCOPED_TRACE(c.map);
    auto m = ParseColumnMap(c.map);
    ASSERT_FALSE(m.ok());
    EXPECT_NE(m.status().message().find(c.message), std::string::npos) << m.status().message();
  }
}

TEST(CsvDialect, ConfigColumnsSectionMeansTheSame) {
  auto c = ParseConfigYaml("sensor:\n  output_unit: m/s2\ncolumns:\n  vx: acc_x\n  vy: acc_y\n",
                           "c.yaml");
  ASSERT_TRUE(c.ok()) << c.status().message();
  ASSERT_EQ(c->ingest.columns.map.size(), 2u);
  EXPECT_EQ(c->ingest.columns.map[1].target, "vy");
  EXPECT_EQ(c->ingest.columns.map[1].source, "acc_y");
  EXPECT_EQ(c->ingest.columns.output_unit, "m/s2");
  // Without sensor.output_unit in the config, a header unit is not checked.
  EXPECT_EQ(ParseConfigYaml("columns:\n  vx: a\n", "c.yaml")->ingest.columns.output_unit, "");
  auto bad = ParseConfigYaml("plan:\n  scheme: eight\ncolumns:\n  vw: acc_x\n", "c.yaml");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("c.yaml:4: columns: unknown column 'vw'"),
            std::string::npos)
      << bad.status().message();
  auto twice = ParseConfigYaml("columns:\n  vx: a\n  vy: A\n", "c.yaml");
  ASSERT_FALSE(twice.ok());
  EXPECT_NE(twice.status().message().find("mapped to both 'vx' and 'vy'"), std::string::npos)
      << twice.status().message();
}

// The bundled positions CSV, rewritten as a European spreadsheet would save
// it (';', upper-case names with units, a logger's channel names) and read
// through --columns: the same result as the original.
TEST(CsvDialect, CalibrateReadsARenamedSemicolonFileThroughColumns) {
  test::TempDir dir;
  const std::string src = test::ReadText(test::SourceDir() + "/datasets/abi_eight.csv");
  std::string header = src.substr(0, src.find('\n'));
  std::string body = src.substr(src.find('\n'));
  for (char& ch : body)
    if (ch == ',') ch = ';';
  std::string h2;
  size_t start = 0;
  while (true) {
    size_t comma = header.find(',', start);
    std::string f = header.substr(start, comma == std::string::npos ? comma : comma - start);
    if (f == "vx" || f == "vy" || f == "vz")
      f = "Ch" + std::to_string(f[1] - 'x' + 1) + " [mA]";  // no alias of vx, vy, vz
    else
      for (char& ch : f) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
    h2 += (h2.empty() ? "" : ";") + f;
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  test::WriteText(dir.File("eu.csv"), h2 + body);
  const std::string cfg = test::SourceDir() + "/configs/eight_position.yaml";
  const test::CliRun a = test::RunCli("calibrate " + cfg + " " + test::SourceDir() +
                                      "/datasets/abi_eight.csv -o " + dir.File("a.yaml"));
  ASSERT_EQ(a.exit_code, 0) << a.err;
  const test::CliRun b = test::RunCli("calibrate " + cfg + " " + dir.File("eu.csv") +
                                      " --columns vx=ch1,vy=ch2,vz=ch3 -o " + dir.File("b.yaml"));
  ASSERT_EQ(b.exit_code, 0) << b.err << "\n" << h2;
  EXPECT_EQ(a.out.substr(0, a.out.find("result written to")),
            b.out.substr(0, b.out.find("result written to")));
  // Without the map the names are not found: the message lists them.
  const test::CliRun c = test::RunCli("calibrate " + cfg + " " + dir.File("eu.csv"));
  EXPECT_EQ(c.exit_code, 2);
  EXPECT_NE(c.err.find("missing required column"), std::string::npos) << c.err;
}

// imucal's example session as imucal wrote it (n_samples, gyr_*, acc_* in
// m/s^2 at 102.4 Hz, the gyroscope rotations after the six holds), read
// through --columns without rewriting: a continuous log matched to the six
// holds of imucal's README (each axis up and down).
TEST(CsvDialect, ImucalSessionReadsThroughColumns) {
  const std::string path = test::SharedDir() + "/peers/imucal/example_ferraris_session.csv";
  if (!test::FileExists(path)) GTEST_SKIP() << path << " is absent";
  test::TempDir dir;
  test::WriteText(dir.File("six.yaml"),
                  "positions:\n  - [0, 90]\n  - [0, 270]\n  - [0, 0]\n"
                  "  - [0, 180]\n  - [270, 0]\n  - [90, 0]\n");
  test::WriteText(dir.File("imucal.yaml"), "plan:\n  scheme: " + dir.File("six.yaml") +
                                               "\nsensor:\n  output_unit: m/s2\n  "
                                               "nominal_scale: 9.81\n  rate_hz: 102.4\n");
  const test::CliRun r =
      test::RunCli("calibrate " + dir.File("imucal.yaml") + " " + path +
                   " --columns vx=acc_x,vy=acc_y,vz=acc_z -o " + dir.File("r.yaml"));
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  EXPECT_NE(r.err.find("column 'gyr_x' is not used"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("6 still intervals"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("6 positions"), std::string::npos) << r.out;
  // The columns named by the config's columns: section instead: the same fit.
  test::WriteText(dir.File("imucal_columns.yaml"),
                  test::ReadText(dir.File("imucal.yaml")) +
                      "columns:\n  vx: ACC_X\n  vy: acc_y\n  vz: acc_z\n");
  const test::CliRun c = test::RunCli("calibrate " + dir.File("imucal_columns.yaml") + " " + path);
  ASSERT_EQ(c.exit_code, 0) << c.err;
  EXPECT_EQ(c.out, r.out.substr(0, r.out.find("result written to")));
}

}  // namespace
}  // namespace abical
