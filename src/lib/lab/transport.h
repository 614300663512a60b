// Byte streams to instruments: TCP, UDP, a serial port (termios), a pseudo-
// terminal and a program's standard output, read as bounded lines with
// timeouts (poll). POSIX only: no extra dependency, and one poll() gives every
// kind its timeout.
#ifndef ABICAL_LAB_TRANSPORT_H_
#define ABICAL_LAB_TRANSPORT_H_

#include <sys/types.h>

#include <memory>
#include <string>
#include <vector>

#include "abical/status.h"

namespace abical::lab {

// No line (reply or sample) is longer than this: a peer that sends more
// without an end of line is an error, never unbounded memory.
constexpr size_t kMaxLineBytes = 64 * 1024;

// Which bytes end a line: '\n' always, and the last byte of `eol` (e.g. '\r'
// for "\r", ';' for ";"). A trailing '\r' and the rest of `eol` are stripped;
// empty lines are skipped.
struct LineEnding {
  std::string eol = "\n";
};

enum class ReadResult { kLine, kTimeout, kClosed, kTooLong, kError };

class Transport {
 public:
  virtual ~Transport();
  // Writes all of `bytes` within `timeout_s`.
  Status Write(const std::string& bytes, double timeout_s);
  // The next line within `timeout_s` (<= 0: only what is already there).
  ReadResult ReadLine(double timeout_s, std::string* line);
  // Drops what is buffered (stale replies before a command).
  void Discard();
  const std::string& name() const { return name_; }
  int fd() const { return fd_; }
  std::string last_error() const { return error_; }

  // Opens `url`: tcp://HOST:PORT, udp://HOST:PORT (bound here: the instrument
  // sends datagrams to it), serial:///dev/X?baud=115200&parity=none|even|odd&stop=1|2
  // (raw termios), or exec with `argv` (the program's standard output).
  static Expected<std::unique_ptr<Transport>> Open(const std::string& url,
                                                   const std::vector<std::string>& argv,
                                                   const LineEnding& ending, double timeout_s);
  // A transport over a file descriptor it then owns (the simulator's clients).
  static std::unique_ptr<Transport> FromFd(int fd, const std::string& name, const LineEnding& e,
                                           pid_t child = -1);

 protected:
  Transport(int fd, std::string name, LineEnding ending, pid_t child);

 private:
  bool TakeLine(std::string* line);
  int fd_ = -1;
  std::string name_;
  LineEnding ending_;
  pid_t child_ = -1;
  std::string buffer_;
  std::string error_;
  bool datagram_ = false;
  friend struct TransportAccess;
};

// The checks of a connect URL (scheme, host:port, serial options), no I/O.
Status CheckConnectUrl(const std::string& url);

// A listening TCP socket on host:port (port 0: any free one); `bound` is
// the URL it got.
Expected<int> ListenTcp(const std::string& url, std::string* bound);

// Seconds of the monotonic clock.
double MonotonicSeconds();

}  // namespace abical::lab

#endif  // ABICAL_LAB_TRANSPORT_H_
