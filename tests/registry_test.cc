// The calibration registry's library (registry.h) against a real SQLite file
// and a real PostgreSQL server (the pg_cluster ctest fixture): round trips,
// the duplicate refused by content hash, a writer killed mid-transaction, and
// the trend statistics on simulated histories of known drift.
#include "abical/registry.h"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "abical/model.h"
#include "registry/backend.h"
#include "registry_fixture.h"
#include "test_support.h"
#include "util/stats.h"

namespace abical {
namespace {

constexpr double kYear = 365.25 * 86400.0;

Calibration Truth() { return test::QuartzFlexTruth(); }

std::map<ParamId, double> Sigmas() {
  std::map<ParamId, double> s;
  for (ParamId id : TriadLinearParams()) {
    s[id] = IsAngle(id) ? 1.0 * kArcsecToRad : BlockOf(id) == Block::kBias ? 5e-6 : 4e-6;
  }
  return s;
}

// SQLite in a temporary folder, or a fresh PostgreSQL database.
std::string UrlFor(bool postgres, const test::TempDir& dir, const std::string& db_name) {
  if (!postgres) return dir.File("reg.sqlite");
  std::string why;
  if (test::PgSocketDir(&why).empty()) return "skip:" + why;
  const std::string url = test::FreshPgDatabase(db_name, &why);
  if (url.empty()) ADD_FAILURE() << "the PostgreSQL test server is running but: " << why;
  return url;
}

#define OPEN_OR_SKIP(url)                                            \
  if ((url).rfind("skip:", 0) == 0) GTEST_SKIP() << (url).substr(5); \
  if ((url).empty()) return

void RoundTrip(const std::string& url) {
  auto reg = Registry::Open(url, RegistryAccess::kWrite);
  ASSERT_TRUE(reg.ok()) << reg.status().message();
  EXPECT_EQ(reg->SchemaVersion(), 1);
  Calibration c = Truth();
  std::vector<std::string> texts;
  for (int k = 0; k < 3; ++k) {
    c.bias[0] = 2.1e-3 + 1e-5 * k;
    c.mis[0] = (25 + k) * kArcsecToRad;
    texts.push_back(test::SyntheticResult(
        "SN-A", "202" + std::to_string(4 + k) + "-03-01T10:00:00Z", c, Sigmas()));
  }
  // Added out of order: History and List sort by calibration time.
  for (int k : {2, 0, 1}) {
    RegistryAddOptions o;
    o.source = "a" + std::to_string(k) + ".yaml";
    auto rec = reg->Add(texts[k], o);
    ASSERT_TRUE(rec.ok()) << rec.status().message();
    EXPECT_EQ(rec->serial, "SN-A");
    EXPECT_EQ(rec->qa_verdict, "pass") << rec->qa_summary;
    EXPECT_EQ(rec->content_sha256, Sha256Hex(texts[k]));
  }
  RegistryAddOptions b;
  b.serial = "SN-B";  // overrides the result's serial
  auto rb = reg->Add(test::SyntheticResult("SN-A", "2025-06-01T00:00:00Z", Truth(), Sigmas()), b);
  ASSERT_TRUE(rb.ok()) << rb.status().message();
  EXPECT_EQ(rb->serial, "SN-B");

  // The same text again is refused by its content hash, naming the stored entry.
  auto dup = reg->Add(texts[1], {});
  ASSERT_FALSE(dup.ok());
  EXPECT_EQ(dup.status().code(), StatusCode::kInvalidInput);
  EXPECT_NE(dup.status().message().find("already in the registry"), std::string::npos);
  EXPECT_NE(dup.status().message().find(Sha256Hex(texts[1])), std::string::npos);
  // No serial and no override; no time and no override.
  EXPECT_FALSE(
      reg->Add(test::SyntheticResult("", "2025-01-01T00:00:00Z", Truth(), Sigmas()), {}).ok());
  EXPECT_FALSE(reg->Add(test::SyntheticResult("SN-C", "", Truth(), Sigmas()), {}).ok());
  EXPECT_FALSE(reg->Add("abical_result: 1\nparameters: {}\n", {}).ok());

  auto all = reg->List();
  ASSERT_TRUE(all.ok()) << all.status().message();
  ASSERT_EQ(all->size(), 4u);
  auto h = reg->History("SN-A");
  ASSERT_TRUE(h.ok()) << h.status().message();
  ASSERT_EQ(h->size(), 3u);
  for (int k = 0; k < 3; ++k) {
    const RegistryRecord& r = (*h)[k];
    EXPECT_EQ(r.run_utc, "202" + std::to_string(4 + k) + "-03-01T10:00:00Z");
    EXPECT_TRUE(r.result_yaml.empty());  // checked against the row, not kept
    ASSERT_EQ(r.parameters.size(), 12u);
    const RegistryParam* bx = r.Find(ParamId::kBiasX);
    ASSERT_NE(bx, nullptr);
    EXPECT_EQ(bx->value, 2.1e-3 + 1e-5 * k);  // exact: stored as a double, not text
    EXPECT_EQ(bx->sigma, 5e-6);
    EXPECT_EQ(r.Find(ParamId::kMisXY)->value, (25 + k) * kArcsecToRad);
    EXPECT_EQ(r.input_hashes, "data:" + Sha256Hex("SN-A" + r.run_utc));
  }
  auto prev = reg->Previous("SN-A", (*h)[2].run_epoch, (*h)[2].content_sha256);
  ASSERT_TRUE(prev.ok() && prev->has_value());
  EXPECT_EQ((**prev).id, (*h)[1].id);
  EXPECT_EQ((**prev).result_yaml, texts[1]);  // the full text, byte for byte
  const std::string csv = HistoryCsv(*h);
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "id,serial,run_utc,model,qa_verdict,content_sha256,bias_x,bias_x_sigma,bias_y,"
            "bias_y_sigma,bias_z,bias_z_sigma,scale_x,scale_x_sigma,scale_y,scale_y_sigma,scale_z,"
            "scale_z_sigma,mis_xy,mis_xy_sigma,mis_xz,mis_xz_sigma,mis_yx,mis_yx_sigma,mis_yz,"
            "mis_yz_sigma,mis_zx,mis_zx_sigma,mis_zy,mis_zy_sigma");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 4);
  // Opened again (migrations already applied), the same rows.
  auto again = Registry::Open(url, RegistryAccess::kWrite);
  ASSERT_TRUE(again.ok()) << again.status().message();
  EXPECT_EQ(again->List("SN-B")->size(), 1u);
}

TEST(RegistryTest, SqliteRoundTrip) {
  test::TempDir d;
  RoundTrip(d.File("reg.sqlite"));
  // sqlite:///ABSOLUTE is the same file.
  auto reg = Registry::Open("sqlite://" + d.File("reg.sqlite"), RegistryAccess::kWrite);
  ASSERT_TRUE(reg.ok());
  EXPECT_EQ(reg->List()->size(), 4u);
}

TEST(RegistryTest, PostgresRoundTrip) {
  test::TempDir d;
  const std::string url = UrlFor(true, d, "abical_roundtrip");
  OPEN_OR_SKIP(url);
  RoundTrip(url);
}

TEST(RegistryTest, RefusesBadUrlsAndTimes) {
  EXPECT_FALSE(Registry::Open("mysql://x/y", RegistryAccess::kWrite).ok());
  EXPECT_FALSE(Registry::Open("/no/such/folder/reg.sqlite", RegistryAccess::kWrite).ok());
  EXPECT_FALSE(ParseUtc("2026-02-30T00:00:00Z", "t").ok());
  EXPECT_FALSE(ParseUtc("yesterday", "t").ok());
  EXPECT_FALSE(ParseUtc("2026-12-17T04:30:00+01", "t").ok());
  EXPECT_EQ(*ParseUtc("1970-01-02", "t"), 86400);
  EXPECT_EQ(FormatUtc(*ParseUtc("2026-12-17T04:30:00Z", "t")), "2026-12-17T04:30:00Z");
}

// The schema's version is recorded; a registry written by a newer abical is refused.
TEST(RegistryTest, SchemaVersionIsRecordedAndANewerOneRefused) {
  test::TempDir d;
  const std::string path = d.File("reg.sqlite");
  ASSERT_TRUE(Registry::Open(path, RegistryAccess::kWrite).ok());
  {
    auto db = registry::OpenSqlite(path, true);
    ASSERT_TRUE(db.ok());
    auto v = (*db)->Query("SELECT version FROM schema_version", {});
    ASSERT_TRUE(v.ok());
    ASSERT_EQ(v->size(), 1u);
    EXPECT_EQ((*v)[0].Int(0), registry::SchemaVersion());
    ASSERT_TRUE((*db)->Query("UPDATE schema_version SET version = ?", {int64_t{99}}).ok());
  }
  auto reg = Registry::Open(path, RegistryAccess::kWrite);
  ASSERT_FALSE(reg.ok());
  EXPECT_NE(reg.status().message().find("newer than this abical knows"), std::string::npos)
      << reg.status().message();
}

// A child adds a result and is killed (SIGKILL) inside the transaction, its
// rows written but not committed: the registry stays consistent and usable,
// and the same result can then be added (nothing of it was kept).
void KilledWriter(const std::string& url, bool sqlite) {
  const std::string first =
      test::SyntheticResult("SN-K", "2025-01-01T00:00:00Z", Truth(), Sigmas());
  const std::string killed =
      test::SyntheticResult("SN-K", "2026-01-01T00:00:00Z", Truth(), Sigmas());
  {
    auto reg = Registry::Open(url, RegistryAccess::kWrite);
    ASSERT_TRUE(reg.ok()) << reg.status().message();
    ASSERT_TRUE(reg->Add(first, {}).ok());
  }
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    close(fds[0]);
    auto reg = Registry::Open(url, RegistryAccess::kWrite);
    RegistryAddOptions o;
    o.before_commit = [&] {
      const char c = 'x';
      (void)!write(fds[1], &c, 1);
      for (;;) pause();
    };
    if (reg.ok()) (void)reg->Add(killed, o);
    _exit(3);  // not reached when the hook ran
  }
  close(fds[1]);
  char c = 0;
  ASSERT_EQ(read(fds[0], &c, 1), 1) << "the writer did not reach its commit";
  close(fds[0]);
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));

  if (sqlite) {
    auto db = registry::OpenSqlite(url, true);
    ASSERT_TRUE(db.ok());
    auto check = (*db)->Query("PRAGMA integrity_check", {});
    ASSERT_TRUE(check.ok());
    EXPECT_EQ((*check)[0].Text(0), "ok");
    auto fk = (*db)->Query("PRAGMA foreign_key_check", {});
    ASSERT_TRUE(fk.ok());
    EXPECT_TRUE(fk->empty());
  }
  auto reg = Registry::Open(url, RegistryAccess::kWrite);
  ASSERT_TRUE(reg.ok()) << reg.status().message();
  auto h = reg->History("SN-K");
  ASSERT_TRUE(h.ok());
  ASSERT_EQ(h->size(), 1u);  // the killed transaction left nothing
  EXPECT_EQ((*h)[0].parameters.size(), 12u);
  auto added = reg->Add(killed, {});
  ASSERT_TRUE(added.ok()) << added.status().message();
  EXPECT_EQ(reg->History("SN-K")->size(), 2u);
}

TEST(RegistryTest, SqliteKilledWriterLeavesItConsistent) {
  test::TempDir d;
  KilledWriter(d.File("reg.sqlite"), true);
}

TEST(RegistryTest, PostgresKilledWriterLeavesItConsistent) {
  test::TempDir d;
  const std::string url = UrlFor(true, d, "abical_killed");
  OPEN_OR_SKIP(url);
  KilledWriter(url, false);
}

// ---- Trend statistics ----

// A history of `n` calibrations, every `step_years`, from 2020-01-01: bias_x
// drifts at `rate_ug` ug/year from `bias0` (file units, mA), scale_x at
// `rate_ppm` ppm/year, everything else constant; each value drawn with its
// sigma. Added to `reg` under `serial`.
void SimulateHistory(Registry* reg, const std::string& serial, uint64_t seed, int n,
                     double step_years, double bias0, double rate_ug, double rate_ppm) {
  NormalRng rng(seed);
  const auto sig = Sigmas();
  const int64_t start = *ParseUtc("2020-01-01T00:00:00Z", "t");
  for (int k = 0; k < n; ++k) {
    const double t = k * step_years;
    Calibration c = Truth();
    const double scale_x = c.scale[0];
    c.bias[0] = bias0 + rate_ug * 1e-6 * scale_x * t;
    c.scale[0] = scale_x + 1.25 * rate_ppm * 1e-6 * t;  // ppm of the nominal 1.25 mA/g
    for (ParamId id : TriadLinearParams()) c.Set(id, c.Get(id) + sig.at(id) * rng.Normal());
    const std::string when = FormatUtc(start + static_cast<int64_t>(std::llround(t * kYear)));
    auto rec = reg->Add(test::SyntheticResult(serial, when, c, sig), {});
    ASSERT_TRUE(rec.ok()) << rec.status().message();
  }
}

double Sd(const std::vector<double>& z) {
  double m = 0.0, v = 0.0;
  for (double x : z) m += x / z.size();
  for (double x : z) v += (x - m) * (x - m) / (z.size() - 1);
  return std::sqrt(v);
}

// 20 seeds of 8 calibrations half a year apart: the drift rate of bias_x
// (40 ug/year) and scale_x (-15 ppm/year) is recovered within its sigma
// (each |z| < 3, the z spread near 1), and so is the date bias_x crosses
// its QA max; a parameter without drift passes the no-drift chi2 test.
TEST(RegistryTest, TrendRecoversKnownDriftOver20Seeds) {
  test::TempDir d;
  auto reg = Registry::Open(d.File("reg.sqlite"), RegistryAccess::kWrite);
  ASSERT_TRUE(reg.ok()) << reg.status().message();
  const double scale_x = Truth().scale[0];
  const double bias0 = 3700e-6 * scale_x, rate_ug = 40.0, rate_ppm = -15.0;
  const double limit = 5.0e-3;  // mA, qa.bias_x.max
  TrendOptions o;
  o.limits[ParamId::kBiasX] = QaLimit{-5.0e-3, limit, 0.0};
  const int64_t start = *ParseUtc("2020-01-01T00:00:00Z", "t");
  const double true_cross = start + (limit - bias0) / (rate_ug * 1e-6 * scale_x) * kYear;
  std::vector<double> z_bias, z_scale, z_cross, p_flat;
  int low_p = 0;
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    const std::string serial = "SIM-" + std::to_string(seed);
    SimulateHistory(&*reg, serial, seed, 8, 0.5, bias0, rate_ug, rate_ppm);
    auto h = reg->History(serial);
    ASSERT_TRUE(h.ok());
    auto t = ComputeTrend(serial, *h, o);
    ASSERT_TRUE(t.ok()) << t.status().message();
    ASSERT_EQ(t->params.size(), 12u);
    const ParamTrend& b = t->params[Index(ParamId::kBiasX)];
    const ParamTrend& s = t->params[Index(ParamId::kScaleX)];
    const ParamTrend& m = t->params[Index(ParamId::kMisXY)];
    EXPECT_STREQ(b.rate_people.unit, "ug");
    EXPECT_STREQ(s.rate_people.unit, "ppm");
    EXPECT_STREQ(m.rate_people.unit, "arcsec");
    z_bias.push_back((b.rate_people.value - rate_ug) / b.rate_people.sigma);
    z_scale.push_back((s.rate_people.value - rate_ppm) / s.rate_people.sigma);
    ASSERT_EQ(b.crossing, Crossing::kAhead);
    EXPECT_EQ(b.crossing_limit, "max");
    z_cross.push_back((b.crossing_epoch - true_cross) / (b.crossing_sigma_years * kYear));
    EXPECT_LT(b.p_no_drift, 1e-6);  // a 40 ug/year drift is plain
    p_flat.push_back(m.p_no_drift);
    if (m.p_no_drift < 0.05) ++low_p;
    // The advice keeps 2 sigma before the crossing.
    EXPECT_NEAR(t->interval_years,
                (b.crossing_epoch - t->latest_epoch) / kYear - 2.0 * b.crossing_sigma_years, 1e-9);
    EXPECT_EQ(t->interval_param, "bias_x");
  }
  for (const auto* z : {&z_bias, &z_scale, &z_cross}) {
    for (double v : *z) EXPECT_LT(std::abs(v), 3.0);
    EXPECT_GT(Sd(*z), 0.6);
    EXPECT_LT(Sd(*z), 1.5);
  }
  // No drift: the chi2 p-value is uniform; a small one is rare.
  EXPECT_LE(low_p, 4);
  EXPECT_GT(*std::min_element(p_flat.begin(), p_flat.end()), 1e-3);
}

// The trend's sigma is the fit's: a straight line through 3 points of known
// sigma gives the textbook slope and its sigma.
TEST(RegistryTest, TrendMatchesTheClosedFormSlope) {
  std::vector<RegistryRecord> h(3);
  const double ys[3] = {1.0e-3, 1.3e-3, 1.5e-3}, ss[3] = {1e-5, 2e-5, 1e-5};
  for (int k = 0; k < 3; ++k) {
    h[k].run_epoch = static_cast<int64_t>(k * kYear);
    h[k].nominal_scale = 1.0;
    h[k].parameters = {{ParamId::kBiasX, ys[k], ss[k]}, {ParamId::kScaleX, 1.0, 1e-6}};
  }
  auto t = ComputeTrend("S", h, {});
  ASSERT_TRUE(t.ok());
  const ParamTrend& b = t->params[0];
  double sw = 0, swt = 0, swy = 0, swtt = 0, swty = 0;
  for (int k = 0; k < 3; ++k) {
    const double w = 1 / (ss[k] * ss[k]);
    sw += w, swt += w * k, swy += w * ys[k], swtt += w * k * k, swty += w * k * ys[k];
  }
  const double det = sw * swtt - swt * swt;
  EXPECT_NEAR(b.rate, (sw * swty - swt * swy) / det, 1e-12);
  EXPECT_NEAR(b.rate_sigma, std::sqrt(sw / det), 1e-12);
  EXPECT_EQ(b.order, 1);  // 3 points: linear
  EXPECT_EQ(b.crossing, Crossing::kNoLimit);
  EXPECT_NE(t->advice.find("no QA limits"), std::string::npos);
  EXPECT_FALSE(ComputeTrend("S", {h[0]}, {}).ok());
}

// A strongly curved history with >= 5 points is fitted by the quadratic.
TEST(RegistryTest, TrendTurnsQuadraticWhenTheCurvatureIsSignificant) {
  std::vector<RegistryRecord> h(6);
  for (int k = 0; k < 6; ++k) {
    h[k].run_epoch = static_cast<int64_t>(k * kYear);
    h[k].parameters = {{ParamId::kBiasX, 1e-4 * k * k, 1e-6}, {ParamId::kScaleX, 1.0, 1e-6}};
  }
  auto t = ComputeTrend("S", h, {});
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->params[0].order, 2);
  EXPECT_NEAR(t->params[0].rate, 2 * 1e-4 * 5, 1e-9);  // d/dt at the latest point
  EXPECT_EQ(t->params[1].order, 1);                    // flat: linear
}

// Hostile serials and sources reach the page escaped, and the CSV quoted.
TEST(RegistryTest, HostileSerialIsEscaped) {
  const std::string hostile = "<script>alert(1)</script>\"'&,=cmd";
  std::vector<RegistryRecord> h(2);
  for (int k = 0; k < 2; ++k) {
    h[k].serial = hostile;
    h[k].source = hostile;
    h[k].run_utc = "<u>";
    h[k].run_epoch = static_cast<int64_t>(k * kYear);
    h[k].parameters = {{ParamId::kBiasX, 1e-3 * k, 1e-5}, {ParamId::kScaleX, 1.0, 1e-6}};
  }
  auto t = ComputeTrend(hostile, h, {});
  ASSERT_TRUE(t.ok());
  const std::string html = TrendReportHtml(*t, h, {});
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("<u>"), std::string::npos);
  EXPECT_NE(html.find("&lt;script&gt;"), std::string::npos);
  const std::string csv = HistoryCsv(h);
  EXPECT_NE(csv.find("\"<script>alert(1)</script>\"\"'&,=cmd\""), std::string::npos);
  h[0].serial = "=HYPERLINK(1)";
  EXPECT_NE(HistoryCsv(h).find(",'=HYPERLINK(1),"), std::string::npos);
}

}  // namespace
}  // namespace abical
