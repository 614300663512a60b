// abical run against abical instruments on the loopback (docs/lab.md): an
// eight-position run calibrated within 4 sigma of the truth, another dialect
// through the same keys, kill -9 and --resume, the faults of issue 30 (each a
// clear message, exit 1 and a log that resumes), SIGINT sends stop, the serial
// path through a pseudo-terminal. Every wait is bounded in time.
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "abical/calibrate.h"
#include "abical/result.h"
#include "abical/simulate.h"
#include "test_support.h"

namespace abical {
namespace {

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// A child process: argv, stdout and stderr into files.
class Child {
 public:
  Child(const std::vector<std::string>& argv, const std::string& out, const std::string& err) {
    pid_ = ::fork();
    if (pid_ == 0) {
      const int o = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(o, 1);
      ::dup2(e, 2);
      std::vector<char*> a;
      for (const auto& s : argv) a.push_back(const_cast<char*>(s.c_str()));
      a.push_back(nullptr);
      ::execv(a[0], a.data());
      _exit(127);
    }
  }
  ~Child() {
    if (pid_ > 0 && code_ == kRunning) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  void Signal(int sig) { ::kill(pid_, sig); }
  // The exit code (128 + signal when killed), or kRunning after `timeout_s`.
  int Wait(double timeout_s) {
    const double end = Now() + timeout_s;
    while (code_ == kRunning && Now() < end) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return code_;
  }
  static constexpr int kRunning = -1000;

 private:
  pid_t pid_ = -1;
  int code_ = kRunning;
};

// Waits (bounded) until `path` contains `text`.
bool WaitForText(const std::string& path, const std::string& text, double timeout_s) {
  const double end = Now() + timeout_s;
  while (Now() < end) {
    if (test::FileExists(path) && test::ReadText(path).find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

std::string Line(const std::string& text, const std::string& head) {
  const size_t at = text.find(head);
  if (at == std::string::npos) return "";
  return text.substr(at + head.size(), text.find('\n', at) - at - head.size());
}

// abical instruments on ports it chose itself (:0), until the object goes.
class Instruments {
 public:
  Instruments(const test::TempDir& dir, const std::vector<std::string>& extra,
              const std::string& tag = "sim") {
    out_ = dir.File(tag + ".out");
    err_ = dir.File(tag + ".err");
    std::vector<std::string> argv = {
        ABICAL_CLI, "instruments", "--truth", test::SourceDir() + "/datasets/abi_truth.yaml",
        "--rate",   "500",         "--slew",  "3000",
        "--settle", "0.05",        "--sigma", "2e-5",
        "--seed",   "11"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    child_ = std::make_unique<Child>(argv, out_, err_);
    ok_ = WaitForText(out_, "stream ", 10.0);
    const std::string text = test::ReadText(out_);
    table_ = Line(text, "table ");
    stream_ = Line(text, "stream ");
  }
  bool ok() const { return ok_ && !table_.empty() && !stream_.empty(); }
  std::string table() const { return table_; }
  std::string stream() const { return stream_; }
  std::string err() const { return test::ReadText(err_); }
  ~Instruments() {
    child_->Signal(SIGTERM);
    child_->Wait(5.0);
  }

 private:
  std::unique_ptr<Child> child_;
  std::string out_, err_, table_, stream_;
  bool ok_ = false;
};

// configs/lab_sim.yaml's dialect, timings shortened for a test.
std::string SimConfig(const std::string& extra_run = "") {
  return R"cfg(plan: {scheme: eight, tilt_deg: 35.264389682754654}
sensor: {output_unit: mA, nominal_scale: 1.25}
table:
  connect: tcp://127.0.0.1:9
  eol: "\r\n"
  timeout_s: 2
  init: ["REMOTE ON"]
  move: ["MOVE:TILT {tilt:.6f}", "MOVE:ROT {rotary:.6f}"]
  ack: "^OK$"
  error: "^ERROR,(?P<message>.*)"
  position: {query: "POS?", reply: "^(?P<tilt>[-+0-9.eE]+),(?P<rotary>[-+0-9.eE]+)$"}
  in_position: {query: "STATE?", reply: "^IDLE", poll_s: 0.02, timeout_s: 20}
  stop: "ABORT"
  limits: {tilt_deg: [-400, 400], rotary_deg: [-400, 400]}
stream:
  connect: tcp://127.0.0.1:9
  fields: ["-", vx, vy, vz, temp_c]
  separator: ","
  rate_hz: 500
  skip_invalid: 10
  timeout_s: 2
run:
  settle_s: 0.05
  still_window_s: 0.1
  dwell_s: 0.3
  direction_tolerance_deg: 5
)cfg" + extra_run;
}

// Another dialect: one move command, "\r" ends every line, ACK, BUSY? 0/1,
// a stream of time_s;vz;vy;vx with semicolons.
const char kOtherDialect[] = R"cfg(abical_instruments: 1
table:
  eol: "\r"
  rules:
    - {match: '^GOTO T(?P<tilt>[-+0-9.]+) R(?P<rotary>[-+0-9.]+)$', reply: 'ACK'}
    - {match: '^WHERE$', reply: 'T={tilt:+.4f};R={rotary:+.4f}'}
    - {match: '^BUSY\?$', reply: '{state}'}
    - {match: '^HALT$', reply: 'ACK', stop: true}
  moving: '1'
  idle: '0'
  unknown: 'NAK unknown'
  error: 'NAK {message}'
stream:
  eol: "\r\n"
  line: '{time_s:.5f};{vz:.10e};{vy:.10e};{vx:.10e}'
)cfg";

const char kOtherConfig[] = R"cfg(plan: {scheme: eight, tilt_deg: 35.264389682754654}
sensor: {output_unit: mA, nominal_scale: 1.25}
table:
  connect: tcp://127.0.0.1:9
  eol: "\r"
  timeout_s: 2
  move: ["GOTO T{tilt:+.4f} R{rotary:+.4f}"]
  ack: "^ACK$"
  error: "^NAK (?P<message>.*)"
  position: {query: "WHERE", reply: "^T=(?P<tilt>[-+0-9.]+);R=(?P<rotary>[-+0-9.]+)$"}
  in_position: {query: "BUSY?", reply: "^0$", poll_s: 0.02, timeout_s: 20}
  stop: "HALT"
stream:
  connect: tcp://127.0.0.1:9
  fields: [time_s, vz, vy, vx]
  separator: ";"
  rate_hz: 500
  timeout_s: 2
run: {settle_s: 0.05, still_window_s: 0.1, dwell_s: 0.3}
)cfg";

// The built-in dialect (configs/lab_sim.yaml's), as abical instruments has it.
std::string DefaultDialectForTest() { return DefaultInstrumentsDialect(); }

struct RunResult {
  int code = 0;
  std::string err;
};

RunResult RunCmd(const std::string& config, const Instruments& sim, const std::string& log,
                 const std::string& extra = "") {
  const test::CliRun r = test::RunCli("run '" + config + "' -o '" + log + "' --table '" +
                                      sim.table() + "' --stream '" + sim.stream() + "' " + extra);
  return {r.exit_code, r.err + r.out};
}

// Every parameter of the result within `k` sigma (its own) of `truth`.
void ExpectWithin(const CalibrationResult& r, const Calibration& truth, double k,
                  const char* what) {
  ASSERT_EQ(r.estimated.size(), 12u) << what;
  for (ParamId id : r.estimated) {
    const double s = r.Sigma(id);
    EXPECT_GT(s, 0.0) << what << " " << ParamName(id);
    EXPECT_LE(std::abs(r.calibration.Get(id) - truth.Get(id)), k * s)
        << what << " " << ParamName(id) << ": " << r.calibration.Get(id) << " vs " << truth.Get(id)
        << " (sigma " << s << ")";
  }
}

Calibration Truth() { return *LoadTruthFile(test::SourceDir() + "/datasets/abi_truth.yaml"); }

// The log's hold lines and rows per position.
struct LogCount {
  std::vector<int> holds;  // the K of each "# hold K of 8 complete", in order
  std::vector<long> rows;  // rows per position 1..8
  std::vector<int> order;  // position of each block of rows, in file order
};

LogCount CountLog(const std::string& path) {
  LogCount c;
  c.rows.assign(9, 0);
  const std::string t = test::ReadText(path);
  size_t pos = 0;
  int last = -1;
  while (pos < t.size()) {
    const size_t end = t.find('\n', pos);
    const std::string line = t.substr(pos, end - pos);
    pos = end == std::string::npos ? t.size() : end + 1;
    int k = 0, n = 0;
    if (std::sscanf(line.c_str(), "# hold %d of %d complete", &k, &n) == 2) c.holds.push_back(k);
    if (line.empty() || line[0] == '#' || line[0] == 'p') continue;
    const int p = std::atoi(line.c_str());
    if (p >= 1 && p <= 8) ++c.rows[p];
    if (p != last) c.order.push_back(p);
    last = p;
  }
  return c;
}

TEST(LabRun, EightPositionsCalibrateWithin4SigmaOfTheTruth) {
  test::TempDir dir;
  Instruments sim(dir, {"--command-log", dir.File("commands.txt")});
  ASSERT_TRUE(sim.ok()) << sim.err();
  test::WriteText(dir.File("lab.yaml"), SimConfig());
  const RunResult r = RunCmd(dir.File("lab.yaml"), sim, dir.File("lab.csv"),
                             "--result '" + dir.File("lab_result.yaml") + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("recorded 8 of 8 positions"), std::string::npos) << r.err;
  const LogCount c = CountLog(dir.File("lab.csv"));
  EXPECT_EQ(c.holds, (std::vector<int>{1, 2, 3, 4, 5, 6, 7, 8}));
  for (int p = 1; p <= 8; ++p) EXPECT_EQ(c.rows[p], 150) << p;  // 0.3 s at 500 Hz
  auto result = LoadResultFile(dir.File("lab_result.yaml"));
  ASSERT_TRUE(result.ok()) << result.status().message();
  ExpectWithin(*result, Truth(), 4.0, "lab run");
  // --result is exactly abical calibrate CONFIG LOG.csv -o.
  const test::CliRun cal =
      test::RunCli("calibrate '" + dir.File("lab.yaml") + "' '" + dir.File("lab.csv") + "' -o '" +
                   dir.File("cal.yaml") + "'");
  ASSERT_EQ(cal.exit_code, 0) << cal.err;
  auto again = LoadResultFile(dir.File("cal.yaml"));
  ASSERT_TRUE(again.ok());
  for (ParamId id : result->estimated)
    EXPECT_EQ(again->calibration.Get(id), result->calibration.Get(id)) << ParamName(id);
  // The table got its commands from the config only, and stop at the end.
  const std::string cmds = test::ReadText(dir.File("commands.txt"));
  EXPECT_EQ(cmds.rfind("REMOTE ON\n", 0), 0u) << cmds;
  EXPECT_NE(cmds.find("MOVE:TILT 215.264390\nMOVE:ROT 270.000000\n"), std::string::npos) << cmds;
  EXPECT_EQ(cmds.substr(cmds.size() - 6), "ABORT\n") << cmds;
}

TEST(LabRun, AnotherDialectThroughTheSameKeys) {
  test::TempDir dir;
  test::WriteText(dir.File("dialect.yaml"), kOtherDialect);
  Instruments sim(
      dir, {"--dialect", dir.File("dialect.yaml"), "--command-log", dir.File("commands.txt")});
  ASSERT_TRUE(sim.ok()) << sim.err();
  test::WriteText(dir.File("lab.yaml"), kOtherConfig);
  const RunResult r = RunCmd(dir.File("lab.yaml"), sim, dir.File("lab.csv"),
                             "--result '" + dir.File("res.yaml") + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  auto result = LoadResultFile(dir.File("res.yaml"));
  ASSERT_TRUE(result.ok()) << result.status().message();
  ExpectWithin(*result, Truth(), 4.0, "other dialect");
  const std::string cmds = test::ReadText(dir.File("commands.txt"));
  EXPECT_NE(cmds.find("GOTO T+215.2644 R+270.0000\nBUSY?\n"), std::string::npos) << cmds;
  EXPECT_EQ(cmds.substr(cmds.size() - 5), "HALT\n") << cmds;
  // The log's time_s is the stream's own (its time_s field), in order.
  const std::string log = test::ReadText(dir.File("lab.csv"));
  EXPECT_NE(log.find("\n1,35.26438968,0,"), std::string::npos) << log.substr(0, 400);
}

// stream.header: true: the first line names the fields, read through the
// config's columns: map; the log's columns carry the same names, so that
// calibrate with that config reads it.
TEST(LabRun, AStreamWithAHeaderLineReadThroughTheColumnsMap) {
  test::TempDir dir;
  std::string dialect = DefaultDialectForTest();
  dialect.replace(dialect.find("stream:\n"), 8,
                  "stream:\n  header: 'counter;temp;acc_z [mA];acc_y [mA];acc_x [mA]'\n");
  dialect.replace(dialect.find("  line: "), std::string::npos,
                  "  line: '{n};{temp_c:.3f};{vz:.9e};{vy:.9e};{vx:.9e}'\n");
  test::WriteText(dir.File("dialect.yaml"), dialect);
  Instruments sim(dir, {"--dialect", dir.File("dialect.yaml")});
  ASSERT_TRUE(sim.ok()) << sim.err();
  std::string cfg = SimConfig("columns: {vx: acc_x, vy: acc_y, vz: acc_z, temp_c: temp}\n");
  cfg.replace(cfg.find("  fields: [\"-\", vx, vy, vz, temp_c]\n  separator: \",\"\n"), 53,
              "  header: true\n");
  test::WriteText(dir.File("lab.yaml"), cfg);
  const RunResult r = RunCmd(dir.File("lab.yaml"), sim, dir.File("lab.csv"),
                             "--result '" + dir.File("res.yaml") + "'");
  ASSERT_EQ(r.code, 0) << r.err << cfg;
  const std::string log = test::ReadText(dir.File("lab.csv"));
  EXPECT_NE(log.find("\nposition,tilt_deg,rotary_deg,time_s,acc_x,acc_y,acc_z,temp,"),
            std::string::npos)
      << log.substr(0, 300);
  auto result = LoadResultFile(dir.File("res.yaml"));
  ASSERT_TRUE(result.ok()) << result.status().message();
  ExpectWithin(*result, Truth(), 4.0, "header stream");
}

// --hold-seeded: every arrival at a position starts the same noise sequence
// of period 50 samples, and a hold is 150: both runs record the same hold
// means wherever they started recording, so the two calibrations differ only
// if a hold was lost, duplicated or mixed up by the resume.
TEST(LabRun, KilledAfterThreePositionsResumesToTheSameCalibration) {
  test::TempDir dir;
  Instruments sim(dir, {"--hold-seeded"});
  ASSERT_TRUE(sim.ok()) << sim.err();
  test::WriteText(dir.File("lab.yaml"), SimConfig());
  const RunResult whole = RunCmd(dir.File("lab.yaml"), sim, dir.File("whole.csv"),
                                 "--result '" + dir.File("whole.yaml") + "'");
  ASSERT_EQ(whole.code, 0) << whole.err;
  const std::string log = dir.File("killed.csv");
  {
    Child run({ABICAL_CLI, "run", dir.File("lab.yaml"), "-o", log, "--table", sim.table(),
               "--stream", sim.stream()},
              dir.File("run.out"), dir.File("run.err"));
    ASSERT_TRUE(WaitForText(log, "# hold 3 of 8 complete", 30.0))
        << test::ReadText(dir.File("run.err"));
    run.Signal(SIGKILL);
    EXPECT_EQ(run.Wait(5.0), 128 + SIGKILL);
  }
  EXPECT_LE(CountLog(log).holds.size(), 4u);
  // A power cut in the middle of a hold's write leaves a torn tail: cut off.
  {
    FILE* f = std::fopen(log.c_str(), "a");
    std::fputs("4,35.26438968,90,12.5,0.0015,0.70", f);
    std::fclose(f);
  }
  const RunResult resumed = RunCmd(dir.File("lab.yaml"), sim, log,
                                   "--resume --result '" + dir.File("resumed.yaml") + "'");
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  const LogCount c = CountLog(log);
  EXPECT_EQ(c.holds, (std::vector<int>{1, 2, 3, 4, 5, 6, 7, 8}));
  EXPECT_EQ(c.order, (std::vector<int>{1, 2, 3, 4, 5, 6, 7, 8}));  // each position once
  for (int p = 1; p <= 8; ++p) EXPECT_EQ(c.rows[p], 150) << p;
  auto a = LoadResultFile(dir.File("whole.yaml"));
  auto b = LoadResultFile(dir.File("resumed.yaml"));
  ASSERT_TRUE(a.ok() && b.ok());
  for (ParamId id : a->estimated) {
    EXPECT_LE(std::abs(a->calibration.Get(id) - b->calibration.Get(id)), a->Sigma(id))
        << ParamName(id);
  }
  // A complete log resumes to nothing more.
  const RunResult done = RunCmd(dir.File("lab.yaml"), sim, log, "--resume");
  EXPECT_EQ(done.code, 0) << done.err;
  EXPECT_EQ(CountLog(log).holds.size(), 8u);
}

// A fault: the message it must give; then the log resumes against healthy
// instruments to all eight holds.
struct Fault {
  std::string fault, message;
};

class LabFault : public ::testing::TestWithParam<Fault> {};

TEST_P(LabFault, EndsInAClearMessageAndAResumableLog) {
  const Fault f = GetParam();
  test::TempDir dir;
  test::WriteText(dir.File("lab.yaml"), SimConfig());
  const std::string log = dir.File("lab.csv");
  {
    Instruments bad(dir, {"--fault", f.fault, "--command-log", dir.File("commands.txt")}, "bad");
    ASSERT_TRUE(bad.ok()) << bad.err();
    const RunResult r = RunCmd(dir.File("lab.yaml"), bad, log);
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_NE(r.err.find(f.message), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("--resume"), std::string::npos) << r.err;
    EXPECT_LT(CountLog(log).holds.size(), 8u);
  }
  Instruments good(dir, {}, "good");
  ASSERT_TRUE(good.ok()) << good.err();
  const RunResult r =
      RunCmd(dir.File("lab.yaml"), good, log, "--resume --result '" + dir.File("res.yaml") + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  const LogCount c = CountLog(log);
  EXPECT_EQ(c.order, (std::vector<int>{1, 2, 3, 4, 5, 6, 7, 8}));
  EXPECT_EQ(c.holds.size(), 8u);
}

// K counts move commands: two per position in this dialect (tilt, rotary).
INSTANTIATE_TEST_SUITE_P(
    Faults, LabFault,
    ::testing::Values(Fault{"no-reply:5", "no reply to 'MOVE:TILT 35.264390' within 2 s"},
                      Fault{"error:5", "error reply to 'MOVE:TILT 35.264390': axis fault"},
                      Fault{"garbage:5", "is not an ack (table.ack ^OK$)"},
                      Fault{"overlong:5", "a line longer than 65536 bytes"},
                      Fault{"close-always:5", "the connection was closed"},
                      Fault{"stream-stop:5", "stream: no sample for 2 s"},
                      Fault{"stream-garbage:5", "lines that do not parse at position 3 of 8"}));

TEST(LabRun, OneDroppedConnectionIsReconnectedAndPartialLinesAreSkipped) {
  test::TempDir dir;
  Instruments sim(dir, {"--fault", "close:5,stream-partial"});
  ASSERT_TRUE(sim.ok()) << sim.err();
  test::WriteText(dir.File("lab.yaml"), SimConfig());
  const RunResult r = RunCmd(dir.File("lab.yaml"), sim, dir.File("lab.csv"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("table connection lost"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("stream lines skipped"), std::string::npos) << r.err;
  EXPECT_EQ(CountLog(dir.File("lab.csv")).holds.size(), 8u);
}

TEST(LabRun, AClockJumpInTheStreamsTimeStopsTheRun) {
  test::TempDir dir;
  test::WriteText(dir.File("dialect.yaml"), kOtherDialect);
  Instruments sim(dir, {"--dialect", dir.File("dialect.yaml"), "--fault", "clock-jump:3"});
  ASSERT_TRUE(sim.ok()) << sim.err();
  test::WriteText(dir.File("lab.yaml"), kOtherConfig);
  const RunResult r = RunCmd(dir.File("lab.yaml"), sim, dir.File("lab.csv"));
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("a clock jump"), std::string::npos) << r.err;
  EXPECT_EQ(CountLog(dir.File("lab.csv")).holds.size(), 2u);
}

TEST(LabRun, SigintSendsStopAndLeavesAResumableLog) {
  test::TempDir dir;
  Instruments sim(dir, {"--command-log", dir.File("commands.txt")});
  ASSERT_TRUE(sim.ok()) << sim.err();
  test::WriteText(dir.File("lab.yaml"), SimConfig());
  const std::string log = dir.File("lab.csv");
  Child run({ABICAL_CLI, "run", dir.File("lab.yaml"), "-o", log, "--table", sim.table(), "--stream",
             sim.stream()},
            dir.File("run.out"), dir.File("run.err"));
  ASSERT_TRUE(WaitForText(log, "# hold 2 of 8 complete", 30.0));
  run.Signal(SIGINT);
  EXPECT_EQ(run.Wait(10.0), 1);
  const std::string err = test::ReadText(dir.File("run.err"));
  EXPECT_NE(err.find("interrupted at position"), std::string::npos) << err;
  EXPECT_NE(err.find("--resume"), std::string::npos) << err;
  const std::string cmds = test::ReadText(dir.File("commands.txt"));
  EXPECT_EQ(cmds.substr(cmds.size() - 6), "ABORT\n") << cmds;
  const RunResult r = RunCmd(dir.File("lab.yaml"), sim, log, "--resume");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(CountLog(log).order, (std::vector<int>{1, 2, 3, 4, 5, 6, 7, 8}));
}

TEST(LabRun, TheSerialPathThroughAPseudoTerminal) {
  test::TempDir dir;
  Instruments sim(dir, {"--pty"});
  if (!sim.ok() && sim.err().find("pseudo-terminal") != std::string::npos)
    GTEST_SKIP() << "no pseudo-terminal can be made here: " << sim.err();
  ASSERT_TRUE(sim.ok()) << sim.err();
  ASSERT_EQ(sim.table().rfind("serial:///dev/", 0), 0u) << sim.table();
  test::WriteText(dir.File("lab.yaml"), SimConfig());
  const RunResult r = RunCmd(dir.File("lab.yaml"), sim, dir.File("lab.csv"),
                             "--result '" + dir.File("res.yaml") + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  auto result = LoadResultFile(dir.File("res.yaml"));
  ASSERT_TRUE(result.ok());
  ExpectWithin(*result, Truth(), 4.0, "serial");
}

// A free UDP port on the loopback (bound to :0, then released for the run).
int FreeUdpPort() {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof(a);
  ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a));
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  ::close(fd);
  return ntohs(a.sin_port);
}

TEST(LabRun, TheStreamOverUdpAndFromAProgramsOutput) {
  test::TempDir dir;
  const std::string udp = "udp://127.0.0.1:" + std::to_string(FreeUdpPort());
  {
    Instruments sim(dir, {"--stream", udp}, "udp");
    ASSERT_TRUE(sim.ok()) << sim.err();
    EXPECT_EQ(sim.stream(), udp);
    test::WriteText(dir.File("lab.yaml"), SimConfig());
    const RunResult r = RunCmd(dir.File("lab.yaml"), sim, dir.File("udp.csv"));
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(CountLog(dir.File("udp.csv")).holds.size(), 8u);
  }
  if (!test::FileExists("/usr/bin/python3")) GTEST_SKIP() << "no /usr/bin/python3 for exec:";
  Instruments sim(dir, {}, "exec");
  ASSERT_TRUE(sim.ok()) << sim.err();
  const std::string port = sim.stream().substr(sim.stream().rfind(':') + 1);
  // exec: a program that copies the triad's TCP stream to its standard output.
  std::string cfg = SimConfig();
  cfg.replace(cfg.find("stream:\n  connect: tcp://127.0.0.1:9"), 36,
              "stream:\n  exec: [/usr/bin/python3, -u, -c, \"import socket, sys\\n"
              "f = socket.create_connection(('127.0.0.1', " +
                  port +
                  ")).makefile('rb')\\n"
                  "for line in f: sys.stdout.buffer.write(line)\"]");
  test::WriteText(dir.File("exec.yaml"), cfg);
  const test::CliRun r = test::RunCli("run '" + dir.File("exec.yaml") + "' -o '" +
                                      dir.File("exec.csv") + "' --table '" + sim.table() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err << cfg;
  EXPECT_EQ(CountLog(dir.File("exec.csv")).holds.size(), 8u);
}

TEST(LabRun, RefusalsBeforeAnythingMoves) {
  test::TempDir dir;
  Instruments sim(dir, {"--command-log", dir.File("commands.txt")});
  ASSERT_TRUE(sim.ok()) << sim.err();
  // A plan outside the limits: exit 2, nothing sent.
  std::string cfg = SimConfig();
  cfg.replace(cfg.find("tilt_deg: [-400, 400]"), 21, "tilt_deg: [-90, 90]");
  test::WriteText(dir.File("limits.yaml"), cfg);
  RunResult r = RunCmd(dir.File("limits.yaml"), sim, dir.File("a.csv"));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("position 5 of 8 (tilt 215.3, rotary 0) is outside table.limits"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(test::FileExists(dir.File("a.csv")));
  // Unknown keys and a bad pattern are named with their line.
  test::WriteText(dir.File("bad.yaml"), SimConfig() + "  wobble: 3\n");
  r = RunCmd(dir.File("bad.yaml"), sim, dir.File("b.csv"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("unknown key 'run.wobble'"), std::string::npos) << r.err;
  cfg = SimConfig();
  cfg.replace(cfg.find("ack: \"^OK$\""), 11, "ack: \"^(OK\"");
  test::WriteText(dir.File("regex.yaml"), cfg);
  r = RunCmd(dir.File("regex.yaml"), sim, dir.File("c.csv"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("table.ack: pattern '^(OK'"), std::string::npos) << r.err;
  // Dry run: the sequence, no move.
  test::WriteText(dir.File("lab.yaml"), SimConfig());
  const test::CliRun dry = test::RunCli("run '" + dir.File("lab.yaml") + "' --dry-run --table '" +
                                        sim.table() + "' --stream '" + sim.stream() + "'");
  EXPECT_EQ(dry.exit_code, 0) << dry.err;
  EXPECT_NE(dry.out.find("position 8 of 8 (tilt 215.3, rotary 270): 'MOVE:TILT 215.264390' "
                         "'MOVE:ROT 270.000000'"),
            std::string::npos)
      << dry.out;
  EXPECT_EQ(test::ReadText(dir.File("commands.txt")).find("MOVE"), std::string::npos);
  // An existing log is not overwritten; --resume of another config's log is refused.
  test::WriteText(dir.File("other.csv"), "x\n");
  r = RunCmd(dir.File("lab.yaml"), sim, dir.File("other.csv"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("exists: continue it with --resume"), std::string::npos) << r.err;
  EXPECT_EQ(test::ReadText(dir.File("other.csv")), "x\n");
  test::WriteText(dir.File("lab2.yaml"), SimConfig() + "# another config\n");
  test::WriteText(dir.File("d.csv"),
                  "# abical run log: config_sha256=00 plan_sha256=00 positions=8\n");
  r = RunCmd(dir.File("lab2.yaml"), sim, dir.File("d.csv"), "--resume");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("the log was made with another config"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace abical
