// POSIX transports with poll() timeouts and bounded lines.
#include "lab/transport.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <map>

#include "util/io_util.h"

namespace abical::lab {

double MonotonicSeconds() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

namespace {

int TimeoutMs(double s) {
  if (!(s > 0)) return 0;
  return static_cast<int>(std::min(s, 1e6) * 1000.0 + 0.5);
}

std::string Errno(const std::string& what) { return what + ": " + std::strerror(errno); }

struct HostPort {
  std::string host, port;
};

Expected<HostPort> SplitHostPort(const std::string& url, const std::string& scheme) {
  const std::string rest = url.substr(scheme.size());
  const size_t colon = rest.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == rest.size())
    return InvalidInput("connect '" + Printable(url) + "': expected " + scheme + "HOST:PORT");
  HostPort hp{rest.substr(0, colon), rest.substr(colon + 1)};
  for (char c : hp.port) {
    if (c < '0' || c > '9')
      return InvalidInput("connect '" + Printable(url) + "': the port must be a number");
  }
  if (hp.port.size() > 5 || std::stol(hp.port) > 65535)
    return InvalidInput("connect '" + Printable(url) + "': the port must be 0..65535");
  if (hp.host.size() > 2 && hp.host.front() == '[' && hp.host.back() == ']')
    hp.host = hp.host.substr(1, hp.host.size() - 2);
  return hp;
}

struct SerialSpec {
  std::string device;
  long baud = 115200;
  std::string parity = "none";
  int stop = 1;
};

Expected<SerialSpec> ParseSerial(const std::string& url) {
  SerialSpec s;
  const std::string rest = url.substr(std::strlen("serial://"));
  const size_t q = rest.find('?');
  s.device = rest.substr(0, q);
  if (s.device.empty() || s.device[0] != '/')
    return InvalidInput("connect '" + Printable(url) +
                        "': expected serial:///dev/NAME[?baud=N&parity=none|even|odd&stop=1|2]");
  std::string query = q == std::string::npos ? "" : rest.substr(q + 1);
  size_t start = 0;
  while (start < query.size()) {
    size_t amp = query.find('&', start);
    if (amp == std::string::npos) amp = query.size();
    const std::string kv = query.substr(start, amp - start);
    start = amp + 1;
    const size_t eq = kv.find('=');
    const std::string k = kv.substr(0, eq), v = eq == std::string::npos ? "" : kv.substr(eq + 1);
    if (k == "baud") {
      char* end = nullptr;
      s.baud = std::strtol(v.c_str(), &end, 10);
      if (v.empty() || *end)
        return InvalidInput("connect '" + Printable(url) + "': baud '" + Printable(v) +
                            "' is not a number");
    } else if (k == "parity") {
      if (v != "none" && v != "even" && v != "odd")
        return InvalidInput("connect '" + Printable(url) + "': parity must be none, even or odd");
      s.parity = v;
    } else if (k == "stop") {
      if (v != "1" && v != "2")
        return InvalidInput("connect '" + Printable(url) + "': stop must be 1 or 2");
      s.stop = v == "1" ? 1 : 2;
    } else {
      return InvalidInput("connect '" + Printable(url) + "': unknown serial option '" +
                          Printable(k) + "' (baud, parity, stop)");
    }
  }
  return s;
}

Expected<speed_t> BaudConstant(long baud) {
  static const std::map<long, speed_t> kBauds = {
      {1200, B1200},     {2400, B2400},     {4800, B4800},    {9600, B9600},
      {19200, B19200},   {38400, B38400},   {57600, B57600},  {115200, B115200},
      {230400, B230400}, {460800, B460800}, {921600, B921600}};
  auto it = kBauds.find(baud);
  if (it == kBauds.end())
    return InvalidInput("serial: baud " + std::to_string(baud) +
                        " is not one termios knows (1200 .. 921600)");
  return it->second;
}

Expected<int> OpenSerial(const std::string& url) {
  auto spec = ParseSerial(url);
  if (!spec.ok()) return spec.status();
  auto speed = BaudConstant(spec->baud);
  if (!speed.ok()) return speed.status();
  const int fd = ::open(spec->device.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return IoError(Errno("serial " + spec->device));
  termios tio;
  if (tcgetattr(fd, &tio) != 0) {
    const Status s = IoError(Errno("serial " + spec->device + ": not a terminal"));
    ::close(fd);
    return s;
  }
  cfmakeraw(&tio);
  cfsetispeed(&tio, *speed);
  cfsetospeed(&tio, *speed);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cflag &= ~(PARENB | PARODD | CSTOPB);
  if (spec->parity != "none") tio.c_cflag |= PARENB;
  if (spec->parity == "odd") tio.c_cflag |= PARODD;
  if (spec->stop == 2) tio.c_cflag |= CSTOPB;
  if (tcsetattr(fd, TCSANOW, &tio) != 0) {
    const Status s = IoError(Errno("serial " + spec->device + ": tcsetattr"));
    ::close(fd);
    return s;
  }
  tcflush(fd, TCIOFLUSH);
  return fd;
}

Expected<int> OpenTcp(const std::string& url, double timeout_s) {
  auto hp = SplitHostPort(url, "tcp://");
  if (!hp.ok()) return hp.status();
  addrinfo hints{};
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* res = nullptr;
  if (int rc = getaddrinfo(hp->host.c_str(), hp->port.c_str(), &hints, &res); rc != 0)
    return IoError("connect " + url + ": " + gai_strerror(rc));
  Status last = IoError("connect " + url + ": no address");
  for (addrinfo* a = res; a; a = a->ai_next) {
    const int fd = ::socket(a->ai_family, a->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (fd < 0) continue;
    int rc = ::connect(fd, a->ai_addr, a->ai_addrlen);
    if (rc != 0 && errno == EINPROGRESS) {
      pollfd p{fd, POLLOUT, 0};
      rc = ::poll(&p, 1, TimeoutMs(timeout_s));
      int err = 0;
      socklen_t len = sizeof(err);
      if (rc == 1 && getsockopt(fd, SOL_SOCKET, SO_ERROR, &err, &len) == 0 && err == 0) {
        rc = 0;
      } else {
        errno = rc == 0 ? ETIMEDOUT : err;
        rc = -1;
      }
    }
    if (rc == 0) {
      int one = 1;
      setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one));
      freeaddrinfo(res);
      return fd;
    }
    last = IoError(Errno("connect " + url));
    ::close(fd);
  }
  freeaddrinfo(res);
  return last;
}

Expected<int> OpenUdp(const std::string& url) {
  auto hp = SplitHostPort(url, "udp://");
  if (!hp.ok()) return hp.status();
  addrinfo hints{};
  hints.ai_socktype = SOCK_DGRAM;
  hints.ai_flags = AI_PASSIVE;
  addrinfo* res = nullptr;
  if (int rc = getaddrinfo(hp->host.c_str(), hp->port.c_str(), &hints, &res); rc != 0)
    return IoError("udp " + url + ": " + gai_strerror(rc));
  const int fd = ::socket(res->ai_family, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0 || ::bind(fd, res->ai_addr, res->ai_addrlen) != 0) {
    const Status s = IoError(Errno("udp bind " + url));
    if (fd >= 0) ::close(fd);
    freeaddrinfo(res);
    return s;
  }
  freeaddrinfo(res);
  return fd;
}

struct Child {
  int fd = -1;
  pid_t pid = -1;
};

Expected<Child> OpenExec(const std::vector<std::string>& argv) {
  if (argv.empty()) return InvalidInput("exec: no program");
  int pipefd[2];
  if (::pipe2(pipefd, O_CLOEXEC) != 0) return IoError(Errno("exec: pipe"));
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(pipefd[0]);
    ::close(pipefd[1]);
    return IoError(Errno("exec: fork"));
  }
  if (pid == 0) {
    ::dup2(pipefd[1], STDOUT_FILENO);
    ::execvp(args[0], args.data());
    _exit(127);
  }
  ::close(pipefd[1]);
  fcntl(pipefd[0], F_SETFL, fcntl(pipefd[0], F_GETFL) | O_NONBLOCK);
  return Child{pipefd[0], pid};
}

}  // namespace

Transport::Transport(int fd, std::string name, LineEnding ending, pid_t child)
    : fd_(fd), name_(std::move(name)), ending_(std::move(ending)), child_(child) {}

Transport::~Transport() {
  if (fd_ >= 0) ::close(fd_);
  if (child_ > 0) {
    ::kill(child_, SIGTERM);
    ::waitpid(child_, nullptr, 0);
  }
}

std::unique_ptr<Transport> Transport::FromFd(int fd, const std::string& name, const LineEnding& e,
                                             pid_t child) {
  fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK);
  return std::unique_ptr<Transport>(new Transport(fd, name, e, child));
}

Expected<std::unique_ptr<Transport>> Transport::Open(const std::string& url,
                                                     const std::vector<std::string>& argv,
                                                     const LineEnding& ending, double timeout_s) {
  if (!argv.empty()) {
    auto c = OpenExec(argv);
    if (!c.ok()) return c.status();
    return FromFd(c->fd, "exec " + argv[0], ending, c->pid);
  }
  Expected<int> fd =
      InvalidInput("connect '" + Printable(url) + "': expected tcp://, udp:// or serial://");
  bool datagram = false;
  if (url.rfind("tcp://", 0) == 0) {
    fd = OpenTcp(url, timeout_s);
  } else if (url.rfind("udp://", 0) == 0) {
    fd = OpenUdp(url);
    datagram = true;
  } else if (url.rfind("serial://", 0) == 0) {
    fd = OpenSerial(url);
  }
  if (!fd.ok()) return fd.status();
  auto t = FromFd(*fd, url, ending);
  t->datagram_ = datagram;
  return t;
}

Status CheckConnectUrl(const std::string& url) {
  if (url.rfind("tcp://", 0) == 0) return SplitHostPort(url, "tcp://").status();
  if (url.rfind("udp://", 0) == 0) return SplitHostPort(url, "udp://").status();
  if (url.rfind("serial://", 0) == 0) {
    auto s = ParseSerial(url);
    if (!s.ok()) return s.status();
    return BaudConstant(s->baud).status();
  }
  return InvalidInput("connect '" + Printable(url) +
                      "': expected tcp://HOST:PORT, udp://HOST:PORT or serial:///dev/NAME");
}

Status Transport::Write(const std::string& bytes, double timeout_s) {
  const double deadline = MonotonicSeconds() + timeout_s;
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::send(fd_, bytes.data() + done, bytes.size() - done, MSG_NOSIGNAL);
    ssize_t m = n;
    if (n < 0 && errno == ENOTSOCK) m = ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (m > 0) {
      done += static_cast<size_t>(m);
      continue;
    }
    if (m < 0 && (errno == EPIPE || errno == ECONNRESET || errno == EIO))
      return IoError(name_ + ": the connection was closed");
    if (m < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)
      return IoError(Errno(name_ + ": write"));
    const double left = deadline - MonotonicSeconds();
    if (left <= 0) return IoError(name_ + ": write timed out");
    pollfd p{fd_, POLLOUT, 0};
    ::poll(&p, 1, TimeoutMs(left));
  }
  return Status::Ok();
}

bool Transport::TakeLine(std::string* line) {
  const char last = ending_.eol.empty() ? '\n' : ending_.eol.back();
  for (;;) {
    size_t end = buffer_.find('\n');
    if (last != '\n') end = std::min(end, buffer_.find(last));
    if (end == std::string::npos) return false;
    std::string l = buffer_.substr(0, end);
    buffer_.erase(0, end + 1);
    // The rest of a multi-byte eol ("\r\n": the '\r').
    const std::string head =
        ending_.eol.substr(0, ending_.eol.empty() ? 0 : ending_.eol.size() - 1);
    if (!head.empty() && l.size() >= head.size() &&
        l.compare(l.size() - head.size(), head.size(), head) == 0)
      l.erase(l.size() - head.size());
    while (!l.empty() && l.back() == '\r') l.pop_back();
    while (!l.empty() && (l.front() == '\r' || l.front() == '\n')) l.erase(0, 1);
    if (l.empty()) continue;
    *line = std::move(l);
    return true;
  }
}

ReadResult Transport::ReadLine(double timeout_s, std::string* line) {
  const double deadline = MonotonicSeconds() + std::max(0.0, timeout_s);
  for (;;) {
    if (TakeLine(line)) {
      if (line->size() <= kMaxLineBytes) return ReadResult::kLine;
      error_ = name_ + ": a line longer than " + std::to_string(kMaxLineBytes) + " bytes";
      return ReadResult::kTooLong;
    }
    if (buffer_.size() > kMaxLineBytes) {
      buffer_.clear();
      error_ = name_ + ": a line longer than " + std::to_string(kMaxLineBytes) + " bytes";
      return ReadResult::kTooLong;
    }
    char buf[8192];
    const ssize_t n = ::read(fd_, buf, sizeof(buf));
    if (n > 0) {
      buffer_.append(buf, static_cast<size_t>(n));
      if (datagram_ && buffer_.back() != '\n') buffer_ += '\n';  // a datagram ends its line
      continue;
    }
    if (n == 0 || (n < 0 && (errno == EIO || errno == ECONNRESET))) {
      error_ = name_ + ": the connection was closed";
      return ReadResult::kClosed;
    }
    if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
      error_ = Errno(name_ + ": read");
      return ReadResult::kError;
    }
    const double left = deadline - MonotonicSeconds();
    if (left <= 0) return ReadResult::kTimeout;
    pollfd p{fd_, POLLIN, 0};
    ::poll(&p, 1, std::min(TimeoutMs(left), 100));
  }
}

void Transport::Discard() {
  std::string l;
  while (ReadLine(0, &l) == ReadResult::kLine) {
  }
  buffer_.clear();
}

Expected<int> ListenTcp(const std::string& url, std::string* bound) {
  auto hp = SplitHostPort(url, "tcp://");
  if (!hp.ok()) return hp.status();
  addrinfo hints{};
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE;
  addrinfo* res = nullptr;
  if (int rc = getaddrinfo(hp->host.c_str(), hp->port.c_str(), &hints, &res); rc != 0)
    return IoError("listen " + url + ": " + gai_strerror(rc));
  const int fd = ::socket(res->ai_family, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  int one = 1;
  if (fd >= 0) setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
  if (fd < 0 || ::bind(fd, res->ai_addr, res->ai_addrlen) != 0 || ::listen(fd, 4) != 0) {
    const Status s = IoError(Errno("listen " + url));
    if (fd >= 0) ::close(fd);
    freeaddrinfo(res);
    return s;
  }
  freeaddrinfo(res);
  sockaddr_storage ss{};
  socklen_t len = sizeof(ss);
  getsockname(fd, reinterpret_cast<sockaddr*>(&ss), &len);
  int port = 0;
  if (ss.ss_family == AF_INET) port = ntohs(reinterpret_cast<sockaddr_in*>(&ss)->sin_port);
  if (ss.ss_family == AF_INET6) port = ntohs(reinterpret_cast<sockaddr_in6*>(&ss)->sin6_port);
  const std::string host =
      hp->host.find(':') != std::string::npos ? "[" + hp->host + "]" : hp->host;
  *bound = "tcp://" + host + ":" + std::to_string(port);
  return fd;
}

}  // namespace abical::lab
