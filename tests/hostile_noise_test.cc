// Hostile logs and noise models for this round's commands (abical noise, the
// noise model in design and calibrate, apply's carried columns): each is
// refused with exit 2 and a message naming the file, writes no output file,
// and never echoes raw binary bytes to the terminal.
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "abical/noise.h"
#include "test_support.h"

namespace abical {
namespace {

bool HasRawHighBytes(const std::string& s) {
  for (unsigned char c : s)
    if (c >= 0x80 || (c < 32 && c != '\n' && c != '\t')) return true;
  return false;
}

std::string Rows(const std::string& header, int n, const std::string& row) {
  std::string s = header + "\n";
  for (int i = 0; i < n; ++i) s += row + "\n";
  return s;
}

TEST(HostileNoise, BadLogsAreRefusedNamingTheFileWithNoOutput) {
  test::TempDir dir;
  std::string alternating = "vx,vy,vz\n";
  for (int i = 0; i < 200; ++i)
    alternating += (i % 2 ? "1.7e308" : "-1.7e308") + std::string(",0.1,1\n");
  std::string binary =
      "\x7f"
      "ELF\x02\x01\x01";
  for (int i = 0; i < 600; ++i) binary += static_cast<char>((i * 37 + 11) & 0xff);
  std::string backwards = "time_s,vx,vy,vz\n";
  for (int i = 0; i < 40; ++i)
    backwards += std::to_string(i == 20 ? 1.0 : 0.01 * i) + ",0.1,0.2,1\n";
  const struct {
    const char* name;
    std::string text;
    const char* says;
  } cases[] = {
      {"empty", "", "empty"},
      {"header_only", "vx,vy,vz\n", "no data rows"},
      {"too_short", Rows("vx,vy,vz", 10, "0.1,0.2,1"), "at least 16"},
      {"nan", Rows("vx,vy,vz", 20, "nan,0.2,1"), "finite"},
      {"overflow", alternating, "overflow"},
      {"binary", binary, ""},
      {"backwards", backwards, "backwards"},
      {"no_time_no_rate", Rows("vx,vy,vz", 40, "0.1,0.2,1"), "--rate"},
  };
  for (const auto& c : cases) {
    const std::string log = dir.File(std::string(c.name) + ".csv");
    const std::string out = dir.File(std::string(c.name) + ".yaml");
    test::WriteText(log, c.text);
    const std::string rate = std::string(c.name) == "no_time_no_rate" ? "" : " --rate 100";
    auto r = test::RunCli("noise " + log + rate + " -o " + out + " --report " +
                          dir.File(std::string(c.name) + ".html"));
    EXPECT_EQ(r.exit_code, 2) << c.name << ": " << r.out << r.err;
    EXPECT_NE(r.err.find(log), std::string::npos) << c.name << ": " << r.err;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << c.name << ": " << r.err;
    EXPECT_FALSE(HasRawHighBytes(r.err)) << c.name << ": " << r.err;
    EXPECT_FALSE(test::FileExists(out)) << c.name;
    EXPECT_FALSE(test::FileExists(dir.File(std::string(c.name) + ".html"))) << c.name;
  }
}

TEST(HostileNoise, BadNoiseModelsAreRefusedByDesignAndCalibrate) {
  test::TempDir dir;
  const std::string config = test::SourceDir() + "/configs/eight_position.yaml";
  const std::string data = test::SourceDir() + "/datasets/abi_eight.csv";
  const std::string term = "{white: {value: 1.0e-5, sigma: 0}}";
  const struct {
    const char* name;
    std::string text;
    const char* says;
  } cases[] = {
      {"not_a_block", "noise: 5\n", "noise: block"},
      {"missing_axis", "noise: {x: " + term + ", y: " + term + "}\n", "x, y and z"},
      {"negative", "noise: {x: {white: {value: -1, sigma: 0}}, y: " + term + ", z: " + term + "}\n",
       ">= 0"},
      {"nan", "noise: {x: {white: {value: .nan, sigma: 0}}, y: " + term + ", z: " + term + "}\n",
       "finite"},
      {"no_term", "noise: {x: " + term + ", y: {}, z: " + term + "}\n", "no noise term"},
      {"not_yaml", "noise: {x: [\n", ""},
  };
  for (const auto& c : cases) {
    const std::string model = dir.File(std::string(c.name) + ".yaml");
    test::WriteText(model, c.text);
    const std::string out = dir.File(std::string(c.name) + "_out.yaml");
    auto d = test::RunCli("design --scheme eight --noise " + model +
                          " --target bias:5ug --move-s 10 -o " + out);
    EXPECT_EQ(d.exit_code, 2) << c.name << ": " << d.out << d.err;
    EXPECT_NE(d.err.find(model), std::string::npos) << c.name << ": " << d.err;
    EXPECT_NE(d.err.find(c.says), std::string::npos) << c.name << ": " << d.err;
    EXPECT_FALSE(test::FileExists(out)) << c.name;
    auto k = test::RunCli("calibrate " + config + " " + data + " --noise " + model + " -o " + out);
    EXPECT_EQ(k.exit_code, 2) << c.name << ": " << k.out << k.err;
    EXPECT_NE(k.err.find(model), std::string::npos) << c.name << ": " << k.err;
    EXPECT_FALSE(test::FileExists(out)) << c.name;
  }
}

TEST(HostileNoise, BadTargetsAreRefusedNamingTheFlag) {
  test::TempDir dir;
  const std::string model = dir.File("n.yaml");
  const std::string term = "{white: {value: 1.0e-5, sigma: 0}}";
  test::WriteText(model, "noise: {x: " + term + ", y: " + term + ", z: " + term + "}\n");
  for (const std::string t : {"bias", "bias:5", "bias:5ppm", "bias:-5ug", "bias:nanug", "bogus:5ug",
                              "bias:1e999ug", "scale:5ug"}) {
    auto r = test::RunCli("design --scheme eight --noise " + model + " --target '" + t + "'");
    EXPECT_EQ(r.exit_code, 2) << t << ": " << r.out << r.err;
    EXPECT_NE(r.err.find("--target"), std::string::npos) << t << ": " << r.err;
  }
}

}  // namespace
}  // namespace abical
