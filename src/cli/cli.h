// Shared plumbing of the subcommands: flag parsing and reporting. No
// algorithm lives in src/cli.
#ifndef ABICAL_CLI_CLI_H_
#define ABICAL_CLI_CLI_H_

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "abical/ingest.h"
#include "abical/status.h"

namespace abical {
struct CalibrationResult;
struct DesignModel;
struct Scheme;
}  // namespace abical

namespace abical::cli {

// One flag of a command. The first three fields are all a flag needs; the
// others (optional, in this order) make --help and the parser say more.
// Parsing is CLI11's (libcli11-dev), behind this interface.
struct FlagSpec {
  std::string name;  // "--model" or "-o"
  bool takes_value;
  std::string help;  // one line; "VALUE: what it does"
  // --help's name for the value: "N", "FILE", "S" ("VALUE" when empty; the
  // choices joined by '|' when there are choices).
  std::string placeholder = {};
  // The value used when the flag is absent, shown in --help as "=default"
  // (shown only: the command still passes its fallback to Get*).
  std::string default_value = {};
  // The words the value may be (e.g. choices::ToVector(choices::kLoss)):
  // any other word is refused by Parse as "flag '--loss': expected one of
  // none, huber or cauchy; found 'foo'". Empty: any value.
  std::vector<std::string> choices = {};
};

class Flags {
 public:
  // Parses argv after the subcommand name. Unknown flags and missing values
  // are errors.
  static Expected<Flags> Parse(const std::vector<std::string>& args,
                               const std::vector<FlagSpec>& specs);
  bool Has(const std::string& name) const { return values_.count(name) > 0; }
  std::string Get(const std::string& name, const std::string& fallback = "") const;
  Expected<double> GetDouble(const std::string& name, double fallback) const;
  // A number in [min, max] (status.h's limits), else "flag '--sigma':
  // 1e308 is out of range (0..1e6)"; the fallback (a config's value) too.
  Expected<double> GetDoubleIn(const std::string& name, double fallback, double min,
                               double max) const;
  // A count in the type it is used in: an integer (also written as 1e6) in
  // [min, max], else "flag '--samples': 4294967297 is out of range (1..N)".
  // There is no unchecked integer accessor: every count flag has its limits.
  Expected<int> GetCount(const std::string& name, int fallback, int min, int max) const;
  // A random seed: an integer in [0, 2^64 - 1].
  Expected<uint64_t> GetSeed(const std::string& name, uint64_t fallback) const;
  const std::vector<std::string>& positional() const { return positional_; }

 private:
  std::map<std::string, std::string> values_;
  std::vector<std::string> positional_;
};

// The command's --help: usage, about, the flags (typed placeholders,
// defaults, choices) and the command's examples (kept in cli.cc, by the
// command named in `usage`, "abical NAME ...").
std::string HelpText(const std::string& usage, const std::string& about,
                     const std::vector<FlagSpec>& specs);

// "flag '--to': expected imu_tk or imucal, found 'x'" (two words) or "flag
// '--loss': expected one of none, huber or cauchy; found 'x'".
std::string ChoiceError(const std::string& flag, const std::vector<std::string>& choices,
                        const std::string& found);

// Prints a failed status to stderr as "abical COMMAND: message" and returns
// its exit code.
int Fail(const std::string& command, const Status& s);
int UsageError(const std::string& command, const std::string& message, const std::string& usage);

// --out-format yaml|json: the format of the file -o writes (a -o path ending
// in .json is JSON too). The same flag in every command that writes a result,
// design, Monte Carlo or split-check file.
// (A function, not a global: the commands' flag tables are globals of other
// files, initialised in no fixed order.)
inline FlagSpec OutFormatFlag() {
  return {"--out-format",
          true,
          "the format of the file -o writes (json also when -o ends in .json)",
          "",
          "yaml",
          {"yaml", "json"}};
}
// --columns vx=acc_x,vy=acc_y,vz=acc_z: the header's names of the columns,
// in every command that reads a log (over the config's columns: section).
inline FlagSpec ColumnsFlag() {
  return {"--columns", true,
          "read the header column SOURCE as TARGET (vx, vy, vz, time_s, temp_c, position, "
          "tilt_deg, rotary_deg, sx, sy, sz, n), e.g. vx=acc_x,vy=acc_y,vz=acc_z: overrides the "
          "config's columns section",
          "TARGET=SOURCE,..."};
}
// --columns into `columns` (when given); a bad map names the entry.
Status ApplyColumnsFlag(const Flags& f, CsvColumns* columns);

// "flag '--out-format': expected yaml or json, found 'x'" for a bad value:
// checked right after parsing, before any work.
Status CheckOutFormat(const Flags& f);
// What -o gets: `yaml_text` itself, or the same content as JSON
// (result.h's JSON) when --out-format json or -o ends in .json.
Expected<std::string> OutputText(const Flags& f, const std::string& yaml_text);
bool WantsJson(const Flags& f);

int RunCalibrate(const std::vector<std::string>& args);
int RunDesign(const std::vector<std::string>& args);
int RunSimulate(const std::vector<std::string>& args);
int RunMonteCarlo(const std::vector<std::string>& args);
int RunReport(const std::vector<std::string>& args);
int RunCompare(const std::vector<std::string>& args);
int RunApply(const std::vector<std::string>& args);
int RunExport(const std::vector<std::string>& args);
int RunCheckSplit(const std::vector<std::string>& args);
int RunRegistry(const std::vector<std::string>& args);

// The registry a command uses (registry.h): --registry, else the registry.path
// of --config's file, else abical-registry.sqlite in the working folder.
Expected<std::string> RegistryUrl(const Flags& f);
// The local files of that registry (RegistryFiles: the SQLite file and its
// -wal, -shm, -journal), for the output check: no output may be one of them.
Expected<std::vector<std::string>> RegistryInputFiles(const Flags& f);
// compare and report --against-registry: the latest calibration in the
// registry of NEW's serial (--serial, else its provenance.unit.serial) that
// ran before NEW and is not NEW itself; `old_name` names the entry. Stored
// rows that fail their check are named on stderr and skipped, and
// *rows_skipped set (the command then exits at least 1).
Expected<CalibrationResult> PreviousFromRegistry(const Flags& f, const std::string& new_path,
                                                 std::string* old_name, bool* rows_skipped);

// design's drift part (design_drift.cc): --dwell-s, --move-s, --drift,
// --order-for-drift. `emit` prints the table or writes the YAML as design does.
using DesignEmit = std::function<int(const std::string& table, const std::string& yaml)>;
bool DriftDesignRequested(const Flags& f);
int RunDesignDrift(const Flags& f, const DesignModel& model, const Scheme& scheme,
                   const std::string& head, const DesignEmit& emit);
int RunNoise(const std::vector<std::string>& args);
// abical run (run.cc) and abical instruments (instruments.cc): docs/lab.md.
int RunRun(const std::vector<std::string>& args);
int RunInstruments(const std::vector<std::string>& args);

}  // namespace abical::cli

#endif  // ABICAL_CLI_CLI_H_
