// Provenance hashes the bytes the readers parse, in the same read (issue 26
// class 10): a file replaced after it was read is recorded with the digest of
// what was parsed, two reads that disagree are refused, and every reader
// (CSV, imu_tk text, whole-file YAML) goes through the one hashing path.
#include <string>

#include <gtest/gtest.h>

#include "abical/config.h"
#include "abical/ingest.h"
#include "abical/result.h"
#include "estimation/gravity_fit.h"
#include "test_support.h"
#include "util/io_util.h"
#include "util/sha256.h"

namespace abical {
namespace {

std::string Repo(const std::string& rel) { return test::SourceDir() + "/" + rel; }

// The data file is replaced (new bytes, same name) after the fit read it and
// before provenance is recorded: the record is the parsed file's, not the new one's.
TEST(ProvenanceDigest, AFileReplacedAfterItsReadIsRecordedAsParsed) {
  test::TempDir dir;
  const std::string cfg = dir.File("c.yaml"), data = dir.File("d.csv");
  const std::string cfg_bytes = test::ReadText(Repo("configs/eight_position.yaml"));
  const std::string parsed = test::ReadText(Repo("datasets/abi_eight.csv"));
  test::WriteText(cfg, cfg_bytes);
  test::WriteText(data, parsed);
  const InputDigestScope scope;
  auto config = LoadConfigFile(cfg);
  ASSERT_TRUE(config.ok()) << config.status().message();
  auto obs = LoadObservations(data, config->ingest);
  ASSERT_TRUE(obs.ok()) << obs.status().message();
  test::WriteText(data, test::ReadText(Repo("datasets/abi_twelve.csv")));  // replaced
  test::WriteText(cfg, cfg_bytes + "# edited\n");
  auto p = RecordProvenance("abical calibrate", {{"config", cfg}, {"data", data}}, cfg, {});
  ASSERT_TRUE(p.ok()) << p.status().message();
  ASSERT_EQ(p->inputs.size(), 2u);
  EXPECT_EQ(p->inputs[0].sha256, Sha256Hex(cfg_bytes));
  EXPECT_EQ(p->inputs[0].size, static_cast<long long>(cfg_bytes.size()));
  EXPECT_EQ(p->config_sha256, Sha256Hex(cfg_bytes));
  EXPECT_EQ(p->inputs[1].sha256, Sha256Hex(parsed));
  EXPECT_EQ(p->inputs[1].size, static_cast<long long>(parsed.size()));
  EXPECT_NE(p->inputs[1].sha256, Sha256Hex(test::ReadText(data)));
}

// A file read whole twice with different bytes in between (written during the
// run): the result would mix two files, so provenance refuses, naming it.
TEST(ProvenanceDigest, TwoReadsThatDisagreeAreRefused) {
  test::TempDir dir;
  const std::string cfg = dir.File("c.yaml");
  const std::string bytes = test::ReadText(Repo("configs/eight_position.yaml"));
  test::WriteText(cfg, bytes);
  const InputDigestScope scope;
  ASSERT_TRUE(LoadConfigFile(cfg).ok());
  ASSERT_TRUE(LoadConfigFile(cfg).ok());  // the same bytes twice: fine
  ASSERT_TRUE(scope.Find(cfg).ok());
  test::WriteText(cfg, bytes + "# edited\n");
  ASSERT_TRUE(LoadConfigFile(cfg).ok());
  auto p = RecordProvenance("abical calibrate", {{"config", cfg}}, cfg, {});
  ASSERT_FALSE(p.ok());
  EXPECT_EQ(p.status().code(), StatusCode::kInvalidInput);
  EXPECT_NE(p.status().message().find(cfg + ": changed while abical was reading it"),
            std::string::npos)
      << p.status().message();
}

// The imu_tk text reader and a partial read: the whole read records the
// digest of its bytes; a sniff of the first line records nothing.
TEST(ProvenanceDigest, ImuTkReaderHashesWhatItParsesAndASniffNothing) {
  test::TempDir dir;
  const std::string log = dir.File("a.txt");
  std::string text = "# imu_tk\n";
  for (int i = 0; i < 5000; ++i)
    text += std::to_string(i * 0.01) + " 0.001 -0.002 " + std::to_string(1.0 + i * 1e-7) + "\n";
  test::WriteText(log, text);
  {
    const InputDigestScope scope;
    ASSERT_TRUE(SniffLogFormat(log).ok());
    EXPECT_FALSE(scope.Find(log).ok());
    long rows = 0;
    ASSERT_TRUE(ReadImuTkText(log, [&](const CsvRow&) { return ++rows, Status::Ok(); }).ok());
    EXPECT_EQ(rows, 5000);
    auto d = scope.Find(log);
    ASSERT_TRUE(d.ok()) << d.status().message();
    EXPECT_EQ(d->sha256, Sha256Hex(text));
    EXPECT_EQ(d->size, static_cast<long long>(text.size()));
  }
  EXPECT_EQ(InputDigestScope::Current(), nullptr);
}

// Through the command: the recorded digests are those of the inputs' bytes.
TEST(ProvenanceDigest, CalibrateRecordsTheDigestsOfItsInputs) {
  test::TempDir dir;
  const std::string out = dir.File("r.yaml");
  auto run = test::RunCli("calibrate '" + Repo("configs/eight_position.yaml") + "' '" +
                          Repo("datasets/abi_eight.csv") + "' -o '" + out + "'");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  auto r = LoadResultFile(out);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->provenance.inputs.size(), 2u);
  for (const InputFile& in : r->provenance.inputs)
    EXPECT_EQ(in.sha256, Sha256Hex(test::ReadText(in.path))) << in.path;
}

}  // namespace
}  // namespace abical
