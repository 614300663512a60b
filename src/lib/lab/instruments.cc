// ServeInstruments (calibrate.h): the simulated table and triad in one poll loop.
#include "lab/instruments.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <poll.h>
#include <stdlib.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <set>

#include "abical/model.h"
#include "lab/transport.h"
#include "util/io_util.h"
#include "util/stats.h"

namespace abical::lab {
namespace {

// A fault of the options: NAME or NAME:K.
struct Faults {
  std::map<std::string, int> at;  // name -> K (0: always)
  bool Has(const std::string& n) const { return at.count(n) > 0; }
  bool Hits(const std::string& n, int move) const {
    auto it = at.find(n);
    return it != at.end() && (it->second == 0 || it->second == move);
  }
  bool From(const std::string& n, int move) const {
    auto it = at.find(n);
    return it != at.end() && move >= it->second;
  }
};

Expected<Faults> ParseFaults(const std::vector<std::string>& list) {
  static const std::set<std::string> kNames = {
      "no-reply",     "error",       "garbage",        "overlong",       "close",
      "close-always", "stream-stop", "stream-garbage", "stream-partial", "clock-jump"};
  Faults f;
  for (const std::string& item : list) {
    const size_t colon = item.find(':');
    const std::string name = item.substr(0, colon);
    if (!kNames.count(name)) {
      std::string known;
      for (const auto& n : kNames) known += (known.empty() ? "" : ", ") + n;
      return InvalidInput("--fault '" + Printable(item) + "': unknown fault (" + known + ")");
    }
    int k = 0;
    if (colon != std::string::npos) {
      double v = 0;
      if (!ParseNumber(item.substr(colon + 1), &v) || v < 1 || v > 1e6 || v != std::floor(v))
        return InvalidInput("--fault '" + Printable(item) + "': K must be a whole number >= 1");
      k = static_cast<int>(v);
    }
    f.at[name] = k;
  }
  return f;
}

// One axis of the table: the encoder's angle slews to the target; after
// arriving, the platform rings (a damped oscillation the encoder does not see).
struct Axis {
  double angle = 0.0, target = 0.0;
  double arrived_s = -1e9;
  void Step(double dt, double slew, double now) {
    const double d = target - angle;
    if (d == 0.0) return;
    const double step = slew * dt;
    if (std::abs(d) <= step) {
      angle = target;
      arrived_s = now;
    } else {
      angle += std::copysign(step, d);
    }
  }
  bool moving() const { return angle != target; }
  double Physical(double now, double settle_s) const {
    if (moving() || settle_s <= 0) return angle;
    const double t = now - arrived_s;
    return angle + 0.05 * std::exp(-3.0 * t / settle_s) * std::cos(2.0 * kPi * 3.0 * t);
  }
};

struct Client {
  int fd = -1;
  std::string in, out;
};

// --hold-seeded: the period of the noise after an arrival, in samples.
constexpr size_t kHoldPeriod = 50;

class Server {
 public:
  Server(const InstrumentsOptions& o, Dialect d, Faults f)
      : o_(o), d_(std::move(d)), f_(std::move(f)), rng_(o.seed ^ 0x5eed) {}
  ~Server();
  Status Bind(const std::function<void(const std::string&)>& bound);
  Status Loop(const std::atomic<bool>* stop);

 private:
  void Command(const std::string& line);
  void Reply(const std::string& text);
  void EmitSamples(double now);
  std::string SampleLine(double t, long n);
  void Flush(Client* c);
  void NoiseBlock();

  const InstrumentsOptions& o_;
  Dialect d_;
  Faults f_;
  NormalRng rng_;
  int table_listen_ = -1, stream_listen_ = -1, pty_master_ = -1, pty_slave_ = -1;
  int udp_ = -1;
  sockaddr_storage udp_to_{};
  socklen_t udp_len_ = 0;
  Client table_;
  std::vector<Client> streams_;
  Axis tilt_, rotary_;
  int moves_ = 0;
  bool closed_this_move_ = false;
  double close_at_ = -1.0, stream_stop_at_ = -1.0, t0_ = 0.0, last_step_ = 0.0;
  bool stream_garbage_ = false, clock_jumped_ = false;
  long n_ = 0;
  std::vector<double> noise_[3];
  size_t noise_at_ = 0;
  long noise_blocks_ = 0;
  std::ofstream command_log_;
};

Server::~Server() {
  for (int fd : {table_listen_, stream_listen_, pty_master_, pty_slave_, udp_, table_.fd})
    if (fd >= 0) ::close(fd);
  for (Client& c : streams_) ::close(c.fd);
}

Status Server::Bind(const std::function<void(const std::string&)>& bound) {
  if (!o_.command_log.empty()) command_log_.open(o_.command_log, std::ios::app);
  std::string url;
  if (o_.pty) {
    pty_master_ = ::posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC);
    if (pty_master_ < 0 || ::grantpt(pty_master_) != 0 || ::unlockpt(pty_master_) != 0)
      return IoError(std::string("--pty: no pseudo-terminal: ") + std::strerror(errno));
    const char* name = ::ptsname(pty_master_);
    if (!name) return IoError("--pty: ptsname failed");
    // Held open here so that the master never sees a hang-up between runs,
    // and raw so that the line discipline neither echoes nor edits.
    pty_slave_ = ::open(name, O_RDWR | O_NOCTTY | O_CLOEXEC);
    termios tio;
    if (pty_slave_ < 0 || tcgetattr(pty_slave_, &tio) != 0)
      return IoError(std::string("--pty: ") + name + ": " + std::strerror(errno));
    cfmakeraw(&tio);
    tcsetattr(pty_slave_, TCSANOW, &tio);
    fcntl(pty_master_, F_SETFL, fcntl(pty_master_, F_GETFL) | O_NONBLOCK);
    table_.fd = pty_master_;
    url = std::string("serial://") + name + "?baud=115200";
  } else {
    auto fd = ListenTcp(o_.table, &url);
    if (!fd.ok()) return fd.status();
    table_listen_ = *fd;
  }
  bound("table " + url);
  if (o_.stream.rfind("udp://", 0) == 0) {
    const std::string rest = o_.stream.substr(6);
    const size_t colon = rest.rfind(':');
    addrinfo hints{}, *res = nullptr;
    hints.ai_socktype = SOCK_DGRAM;
    if (colon == std::string::npos ||
        getaddrinfo(rest.substr(0, colon).c_str(), rest.substr(colon + 1).c_str(), &hints, &res) !=
            0)
      return InvalidInput("--stream '" + o_.stream + "': expected udp://HOST:PORT");
    std::memcpy(&udp_to_, res->ai_addr, res->ai_addrlen);
    udp_len_ = res->ai_addrlen;
    udp_ = ::socket(res->ai_family, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    freeaddrinfo(res);
    bound("stream " + o_.stream);
  } else {
    auto fd = ListenTcp(o_.stream, &url);
    if (!fd.ok()) return fd.status();
    stream_listen_ = *fd;
    bound("stream " + url);
  }
  return Status::Ok();
}

void Server::Reply(const std::string& text) { table_.out += text + d_.table_eol; }

void Server::Command(const std::string& line) {
  if (command_log_.is_open()) command_log_ << line << std::endl;
  for (const DialectRule& r : d_.rules) {
    auto m = r.match.Match(line);
    if (!m) continue;
    if (r.move) {
      ++moves_;
      if (f_.Hits("no-reply", moves_)) return;
      if (f_.Hits("error", moves_)) {
        TemplateValues v;
        v.words["message"] = "axis fault: limit switch";
        Reply(*FormatTemplate(d_.error, v));
        return;
      }
      if (f_.Hits("garbage", moves_)) {
        Reply("\x01\x7f#?~garbage\xff");
        return;
      }
      if (f_.Hits("overlong", moves_)) {
        Reply(std::string(100000, 'A'));
        return;
      }
      double v = 0;
      if (m->count("tilt") && ParseNumber((*m)["tilt"], &v)) tilt_.target = v;
      if (m->count("rotary") && ParseNumber((*m)["rotary"], &v)) rotary_.target = v;
      if ((f_.Hits("close", moves_) && !closed_this_move_) || f_.From("close-always", moves_)) {
        closed_this_move_ = f_.Has("close");
        close_at_ = MonotonicSeconds() + 0.1;
      }
      if (f_.Hits("stream-stop", moves_)) stream_stop_at_ = MonotonicSeconds() + 0.5;
      if (f_.Hits("stream-garbage", moves_)) stream_garbage_ = true;
      if (f_.Hits("clock-jump", moves_)) clock_jumped_ = true;
    }
    if (r.stop) {
      tilt_.target = tilt_.angle;
      rotary_.target = rotary_.angle;
    }
    if (!r.has_reply) return;
    TemplateValues v;
    v.numbers = {{"tilt", tilt_.angle}, {"rotary", rotary_.angle}};
    v.words["state"] = tilt_.moving() || rotary_.moving() ? d_.moving : d_.idle;
    auto text = FormatTemplate(r.reply, v);
    Reply(text.ok() ? *text : d_.unknown);
    return;
  }
  Reply(d_.unknown);
}

void Server::NoiseBlock() {
  const long kBlock = 1 << 14;
  for (int a = 0; a < 3; ++a) {
    if (o_.noise_model) {
      noise_[a] = SimulateNoise(o_.noise.axis[a], 1.0 / o_.rate_hz, kBlock,
                                o_.seed * 7919 + static_cast<uint64_t>(noise_blocks_ * 3 + a));
    } else {
      noise_[a].resize(kBlock);
      for (double& x : noise_[a]) x = o_.sigma * rng_.Normal();
    }
  }
  ++noise_blocks_;
  noise_at_ = 0;
  if (!o_.hold_seeded) return;
  // The first kHoldPeriod values, repeated: a hold of any multiple of
  // kHoldPeriod samples after an arrival has the same mean wherever it starts.
  for (int a = 0; a < 3; ++a) {
    for (size_t i = kHoldPeriod; i < noise_[a].size(); ++i)
      noise_[a][i] = noise_[a][i % kHoldPeriod];
  }
}

std::string Server::SampleLine(double t, long n) {
  if (noise_at_ >= noise_[0].size()) NoiseBlock();
  const double now = t0_ + t;
  const Eigen::Vector3d v =
      PredictOutput(o_.truth, tilt_.Physical(now, o_.settle_s), rotary_.Physical(now, o_.settle_s));
  TemplateValues vals;
  vals.numbers = {
      {"n", static_cast<double>(n)},       {"time_s", t + (clock_jumped_ ? 1000.0 : 0.0)},
      {"vx", v[0] + noise_[0][noise_at_]}, {"vy", v[1] + noise_[1][noise_at_]},
      {"vz", v[2] + noise_[2][noise_at_]}, {"temp_c", o_.temp_c + o_.temp_noise_c * rng_.Normal()}};
  ++noise_at_;
  std::string line = *FormatTemplate(d_.stream_line, vals);
  if (stream_garbage_) line = "#@!garbage " + std::to_string(n);
  if (f_.Has("stream-partial")) {
    if (n % 97 == 13) line = "garbage,,x";
    if (n % 50 == 7) return line.substr(0, line.size() / 2);  // no end of line: torn
  }
  return line + d_.stream_eol;
}

void Server::EmitSamples(double now) {
  const double dt = 1.0 / o_.rate_hz;
  while (t0_ + static_cast<double>(n_) * dt <= now) {
    const double t = static_cast<double>(n_) * dt;
    // The table moves in the simulated time of the sample.
    const bool was_moving = tilt_.moving() || rotary_.moving();
    tilt_.Step(t0_ + t - last_step_, o_.slew_deg_s, t0_ + t);
    rotary_.Step(t0_ + t - last_step_, o_.slew_deg_s, t0_ + t);
    last_step_ = t0_ + t;
    if (o_.hold_seeded && was_moving && !tilt_.moving() && !rotary_.moving()) {
      // The arrival's own noise: a function of the position and the sample's
      // index since arriving.
      const uint64_t h =
          std::hash<double>()(tilt_.target) * 31 + std::hash<double>()(rotary_.target);
      rng_ = NormalRng(o_.seed ^ h);
      noise_blocks_ = static_cast<long>(h % 1000003);
      NoiseBlock();
    }
    const std::string line = SampleLine(t, n_);
    ++n_;
    if (stream_stop_at_ > 0 && now > stream_stop_at_) continue;
    if (udp_ >= 0) {
      ::sendto(udp_, line.data(), line.size(), 0, reinterpret_cast<sockaddr*>(&udp_to_), udp_len_);
    }
    for (Client& c : streams_) {
      if (c.out.size() < (8u << 20)) c.out += line;
    }
  }
}

void Server::Flush(Client* c) {
  while (!c->out.empty() && c->fd >= 0) {
    ssize_t n = ::send(c->fd, c->out.data(), c->out.size(), MSG_NOSIGNAL);
    if (n < 0 && errno == ENOTSOCK) n = ::write(c->fd, c->out.data(), c->out.size());
    if (n > 0) {
      c->out.erase(0, static_cast<size_t>(n));
      continue;
    }
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) return;
    if (c->fd != pty_master_) ::close(c->fd);
    c->fd = -1;
    c->out.clear();
  }
}

}  // namespace
}  // namespace abical::lab

namespace abical::lab {
namespace {

// Complete lines of a table client's bytes (ended by '\n' or the dialect
// eol's last byte); false when a line grows past kMaxLineBytes.
bool TakeCommands(std::string* in, const std::string& eol, std::vector<std::string>* lines) {
  const char last = eol.back();
  for (;;) {
    size_t end = std::min(in->find('\n'), in->find(last));
    if (end == std::string::npos) return in->size() <= kMaxLineBytes;
    std::string l = in->substr(0, end);
    in->erase(0, end + 1);
    const std::string head = eol.substr(0, eol.size() - 1);
    if (!head.empty() && l.size() >= head.size() &&
        l.compare(l.size() - head.size(), head.size(), head) == 0)
      l.erase(l.size() - head.size());
    while (!l.empty() && (l.back() == '\r' || l.back() == '\n')) l.pop_back();
    while (!l.empty() && (l.front() == '\r' || l.front() == '\n')) l.erase(0, 1);
    if (!l.empty()) lines->push_back(l);
  }
}

int Accept(int listen_fd) {
  const int fd = ::accept4(listen_fd, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
  return fd;
}

}  // namespace

Status Server::Loop(const std::atomic<bool>* stop) {
  t0_ = last_step_ = MonotonicSeconds();
  NoiseBlock();
  while (!(stop && stop->load())) {
    std::vector<pollfd> fds;
    auto add = [&fds](int fd, short ev) {
      fds.push_back({fd, ev, 0});
      return fds.size() - 1;
    };
    const size_t tl = table_listen_ >= 0 ? add(table_listen_, POLLIN) : SIZE_MAX;
    const size_t tc =
        table_.fd >= 0 ? add(table_.fd, POLLIN | (table_.out.empty() ? 0 : POLLOUT)) : SIZE_MAX;
    const size_t sl = stream_listen_ >= 0 ? add(stream_listen_, POLLIN) : SIZE_MAX;
    const size_t s0 = fds.size();
    for (const Client& c : streams_) add(c.fd, POLLIN | (c.out.empty() ? 0 : POLLOUT));
    const double next = t0_ + static_cast<double>(n_) / o_.rate_hz - MonotonicSeconds();
    ::poll(fds.data(), fds.size(), std::clamp(static_cast<int>(next * 1000.0), 0, 10));
    if (tl != SIZE_MAX && (fds[tl].revents & POLLIN)) {
      const int fd = Accept(table_listen_);
      if (fd >= 0) {
        if (table_.fd >= 0) ::close(table_.fd);
        table_ = Client{fd, "", ""};
      }
    }
    if (tc != SIZE_MAX && (fds[tc].revents & (POLLIN | POLLHUP | POLLERR)) &&
        table_.fd == fds[tc].fd) {
      char buf[8192];
      const ssize_t n = ::read(table_.fd, buf, sizeof(buf));
      if (n > 0) {
        table_.in.append(buf, static_cast<size_t>(n));
        std::vector<std::string> lines;
        const bool ok = TakeCommands(&table_.in, d_.table_eol, &lines);
        for (const std::string& l : lines) Command(l);
        if (!ok) table_.in.clear();  // an over-long command: dropped, no reply
      } else if ((n == 0 || (errno != EAGAIN && errno != EINTR)) && table_.fd != pty_master_) {
        ::close(table_.fd);
        table_ = Client{};
      }
    }
    if (close_at_ > 0 && MonotonicSeconds() >= close_at_) {
      close_at_ = -1.0;
      if (table_.fd >= 0 && table_.fd != pty_master_) {
        ::close(table_.fd);
        table_ = Client{};
      }
    }
    if (sl != SIZE_MAX && (fds[sl].revents & POLLIN)) {
      const int fd = Accept(stream_listen_);
      if (fd >= 0)
        streams_.push_back(
            Client{fd, "", d_.stream_header.empty() ? "" : d_.stream_header + d_.stream_eol});
    }
    for (size_t i = 0; i < streams_.size() && s0 + i < fds.size(); ++i) {
      if (!(fds[s0 + i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      char buf[4096];
      const ssize_t n = ::read(streams_[i].fd, buf, sizeof(buf));
      if (n == 0 || (n < 0 && errno != EAGAIN && errno != EINTR)) {
        ::close(streams_[i].fd);
        streams_[i].fd = -1;
      }
    }
    EmitSamples(MonotonicSeconds());
    Flush(&table_);
    if (table_.fd < 0 && pty_master_ >= 0) table_.fd = pty_master_;
    for (Client& c : streams_) Flush(&c);
    streams_.erase(
        std::remove_if(streams_.begin(), streams_.end(), [](const Client& c) { return c.fd < 0; }),
        streams_.end());
  }
  return Status::Ok();
}

}  // namespace abical::lab

namespace abical {

Status ServeInstruments(const InstrumentsOptions& options,
                        const std::function<void(const std::string&)>& bound,
                        const std::atomic<bool>* stop) {
  if (Status s = options.Validate(); !s.ok()) return s;
  auto faults = lab::ParseFaults(options.faults);
  if (!faults.ok()) return faults.status();
  Expected<lab::Dialect> dialect = InvalidInput("no dialect");
  if (options.dialect_path.empty()) {
    dialect = lab::ParseDialectYaml(DefaultInstrumentsDialect(), "the built-in dialect");
  } else {
    auto text = ReadWholeFile(options.dialect_path);
    if (!text.ok()) return text.status();
    dialect = lab::ParseDialectYaml(*text, options.dialect_path);
  }
  if (!dialect.ok()) return dialect.status();
  lab::Server server(options, std::move(*dialect), std::move(*faults));
  if (Status s = server.Bind(bound); !s.ok()) return s;
  return server.Loop(stop);
}

}  // namespace abical
