// Running the calibration on the table (docs/lab.md): the config's table:,
// stream: and run: sections, `abical run` (drive a turntable through the
// plan and record the triad into a log that calibrate reads and a crash
// cannot corrupt) and `abical instruments` (a simulated table and triad).
#ifndef ABICAL_LAB_H_
#define ABICAL_LAB_H_

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "abical/allan.h"
#include "abical/model.h"
#include "abical/scheme.h"
#include "abical/status.h"

namespace abical {

struct Config;

// table: the turntable's remote language as a line-protocol template
// (docs/formats.md). Commands come only from here; nothing a reply says is
// ever executed.
struct TableOptions {
  std::string connect;              // tcp://HOST:PORT | serial:///dev/X?baud=..; "" = no table:
  std::string eol = "\r\n";         // written after every command; replies end with it or "\n"
  double timeout_s = 5.0;           // for each reply (and the connection)
  std::vector<std::string> init;    // sent once after connecting, each acked
  std::vector<std::string> move;    // templates with {tilt} {rotary} (degrees), each acked
  std::string ack;                  // PCRE2 pattern every command's reply must match; "": none
  std::string error;                // PCRE2 pattern of an error reply, group (?P<message>) optional
  std::string position_query;       // position.query: the table's own angles; "": not asked
  std::string position_reply;       // position.reply: groups (?P<tilt>) and (?P<rotary>)
  std::string in_position_query;    // in_position.query; "": the move's ack means arrived
  std::string in_position_reply;    // in_position.reply: the pattern of "arrived"
  double in_position_poll_s = 0.2;  // in_position.poll_s
  double in_position_timeout_s = 120.0;  // in_position.timeout_s: at most this per move
  std::string stop;                      // sent on SIGINT, SIGTERM, any error while moving, at exit
  double tilt_min_deg = -400.0, tilt_max_deg = 400.0;      // limits.tilt_deg
  double rotary_min_deg = -400.0, rotary_max_deg = 400.0;  // limits.rotary_deg
  bool present() const { return !connect.empty(); }
  // Every bad key, one line each (patterns compiled, templates checked).
  Status Validate() const;
};

// stream: the triad's lines.
struct StreamOptions {
  std::string connect;            // tcp://, udp://, serial://; "" with exec; "" and no exec = none
  std::vector<std::string> exec;  // exec: [prog, arg...]: the program's standard output
  // Positional fields of a header-less line: vx vy vz (required), temp_c,
  // time_s, "-" (ignored). Empty with header: true.
  std::vector<std::string> fields;
  bool header = false;     // the first line names the fields (columns: applies)
  std::string separator;   // "," ";" "\t" " "; "" = sniffed from the first line
  double rate_hz = 0.0;    // nominal sample rate (> 0): time-outs and the progress
  int skip_invalid = 10;   // unparsable lines skipped per hold before it is an error
  double timeout_s = 2.0;  // no line for this long is a stopped stream
  bool present() const { return !connect.empty() || !exec.empty(); }
  Status Validate() const;
};

// run: what is done at each position.
struct RunOptions {
  double settle_s = 2.0;                 // after in_position, before the still check
  double settle_timeout_s = 30.0;        // still not still after this long: an error
  double still_window_s = 0.5;           // the still check compares two windows this long
  double still_factor = 5.0;             // still: window means within this many sigma of each other
  double dwell_s = 30.0;                 // recorded per position (seconds of samples)
  double direction_tolerance_deg = 5.0;  // a hold's gravity direction against the plan's
  Status Validate() const;
};

// What a run reports while it runs (for a progress line).
struct RunProgress {
  int position = 0;  // 1-based, in run order
  int total = 0;
  std::string phase;                        // moving | settling | recording
  double tilt_deg = 0.0, rotary_deg = 0.0;  // commanded
  double recorded_s = 0.0, dwell_s = 0.0;
  double sigma = 0.0;  // the hold's running per-sample sigma, largest axis, output units
  double eta_s = 0.0;  // the run's remaining time, estimated
};

struct LabRunRequest {
  std::string config_path;                  // its SHA-256 goes into the log's header
  std::string log_path;                     // LOG.csv
  bool resume = false;                      // continue LOG.csv at its first incomplete position
  bool dry_run = false;                     // connect, check the limits, describe, move nothing
  const std::atomic<bool>* stop = nullptr;  // set (by SIGINT/SIGTERM): stop the table, return
  std::function<void(const RunProgress&)> progress;  // may be empty
  std::function<void(const std::string&)> note;      // one line for people; may be empty
};

struct LabRunSummary {
  int positions = 0;                  // in the plan
  int recorded = 0;                   // recorded by this call
  int resumed_at = 0;                 // 1-based position the call started at (1: a new log)
  long samples = 0;                   // rows written by this call
  long skipped_lines = 0;             // stream lines that did not parse (within skip_invalid)
  std::vector<std::string> sequence;  // dry run: the moves, one line each
};

// The config's plan on its table: every failure is a Status whose message
// names the position and the command, and says whether the log resumes
// (kInstrument: exit 1; bad config or log: kInvalidInput).
Expected<LabRunSummary> RunLab(const Config& config, const Scheme& plan,
                               const LabRunRequest& request);

// abical instruments: the simulated table and triad.
struct InstrumentsOptions {
  Calibration truth;           // the triad and the table errors (a truth file)
  NoiseModel noise;            // white, flicker, random walk per axis (none: white only)
  bool noise_model = false;    // `noise` was given
  double sigma = 1e-5;         // white noise per sample, output units (no noise model)
  double rate_hz = 200.0;      // the triad's sample rate (also the dialect's stream.rate_hz)
  double slew_deg_s = 90.0;    // the table's speed on each axis
  double settle_s = 0.2;       // the platform rings this long after arriving
  double temp_c = 25.0;        // the triad's temperature
  double temp_noise_c = 0.01;  // its noise, 1 sigma
  uint64_t seed = 1;
  std::string table = "tcp://127.0.0.1:0";   // where the table listens
  std::string stream = "tcp://127.0.0.1:0";  // where the triad listens (udp://: sends to it)
  bool pty = false;                          // the table on a pseudo-terminal instead
  std::string dialect_path;                  // "" = configs/lab_sim.yaml's dialect, built in
  // Faults for tests (docs/lab.md): NAME:K at the K-th move (1-based), e.g.
  // no-reply:3, error:2, garbage:2, overlong:2, close:3, close-always:3,
  // stream-stop:3, stream-garbage:3, stream-partial.
  std::vector<std::string> faults;
  std::string command_log;  // every command received, one line each (tests)
  // The noise restarts at every arrival from a seed of the commanded angles,
  // so that a position recorded again sees the same noise (tests comparing a
  // resumed run with an uninterrupted one); off: one noise sequence.
  bool hold_seeded = false;
  Status Validate() const;
};

// Serves until `stop` is set; `bound` gets one line per endpoint
// ("table tcp://127.0.0.1:40123", "stream tcp://...") once listening.
Status ServeInstruments(const InstrumentsOptions& options,
                        const std::function<void(const std::string&)>& bound,
                        const std::atomic<bool>* stop);

// The built-in dialect (configs/lab_sim.yaml's), as a dialect YAML.
std::string DefaultInstrumentsDialect();

}  // namespace abical

#endif  // ABICAL_LAB_H_
