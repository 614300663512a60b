// The pieces of abical run below the public RunLab (lab.h): the table client
// (commands, acks, error replies, one reconnect) and the stream reader (a
// thread that parses the triad's lines into timed samples).
#ifndef ABICAL_LAB_LAB_RUN_H_
#define ABICAL_LAB_LAB_RUN_H_

#include <atomic>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "abical/calibrate.h"
#include "abical/ingest.h"
#include "lab/line_protocol.h"
#include "lab/transport.h"

namespace abical::lab {

// A failure of the instruments (exit 1, the log resumes).
Status InstrumentError(const std::string& message);

class TableClient {
 public:
  explicit TableClient(const TableOptions& o) : o_(o) {}
  Status Connect();  // opens, compiles the patterns, sends init
  // Sends `command`; with an ack pattern, its reply must match it. An error
  // reply, a wrong one, none within timeout_s or a closed connection are
  // errors naming the command; connection_lost() tells the last apart.
  Status Command(const std::string& command);
  Expected<std::string> Query(const std::string& command);
  // Best effort: stop is sent and its reply (if any) read briefly.
  void Stop();
  bool connection_lost() const { return lost_; }
  bool connected() const { return t_ != nullptr; }

 private:
  Status Send(const std::string& command);
  Expected<std::string> Reply(const std::string& command);
  const TableOptions& o_;
  std::unique_ptr<Transport> t_;
  Pattern ack_, error_;
  bool lost_ = false;
};

struct Sample {
  double host_s = 0.0;  // monotonic clock at arrival
  double v[3] = {0.0, 0.0, 0.0};
  double temp_c = 0.0;
  bool has_temp = false;
  double time_s = 0.0;  // the stream's own time_s, when it has one
  bool has_time = false;
};

// Reads the stream in a thread of its own (so that it is drained while the
// table moves) into a queue of samples.
class StreamReader {
 public:
  StreamReader(const StreamOptions& o, const CsvColumns& columns) : o_(o), columns_(columns) {}
  ~StreamReader();
  Status Start();  // connects and starts the thread
  void Halt();     // stops the thread, closes the connection
  // Samples that arrived at or after `since_s`, appended to `out`; the
  // queue is dropped up to them.
  void Take(double since_s, std::vector<Sample>* out);
  long invalid() const { return invalid_.load(); }
  std::string first_invalid() const;
  bool failed(std::string* why) const;  // closed, over-long line, read error
  double last_arrival() const;
  bool has_temp() const;

 private:
  void Loop();
  bool Parse(const std::string& line, Sample* s);
  bool Header(const std::string& line);
  const StreamOptions& o_;
  const CsvColumns& columns_;
  std::unique_ptr<Transport> t_;
  std::thread thread_;
  std::atomic<bool> quit_{false};
  mutable std::mutex mu_;
  std::deque<Sample> queue_;
  std::atomic<long> invalid_{0};
  std::string first_invalid_;
  std::string failure_;
  double last_arrival_ = 0.0;
  std::vector<int> field_of_;  // per value: vx vy vz temp_c time_s -> field index (-1: none)
  char sep_ = 0;
  bool header_seen_ = false;
};

}  // namespace abical::lab

#endif  // ABICAL_LAB_LAB_RUN_H_
