// abical instruments --truth TRUTH.yaml [--table URL] [--stream URL] [--pty]: the simulated table
// and triad
#include <signal.h>

#include <atomic>
#include <iostream>
#include <sstream>

#include "abical/calibrate.h"
#include "abical/noise.h"
#include "abical/simulate.h"
#include "cli.h"

namespace abical::cli {
namespace {

const char kUsage[] =
    "abical instruments --truth TRUTH.yaml [--table tcp://127.0.0.1:0] [--stream "
    "tcp://127.0.0.1:0|udp://HOST:PORT] [--pty] [--dialect FILE.yaml] [--noise NOISE.yaml] "
    "[--sigma S] [--rate HZ] [--slew DEG_PER_S] [--settle S] [--temp C] [--seed K] "
    "[--fault NAME[:K],...] [--command-log FILE]";

const std::vector<FlagSpec> kFlags = {
    {"--truth", true, "the triad and table truth (the file of abical simulate --truth)", "FILE"},
    {"--table", true, "where the table listens (port 0: any free one)", "URL", "tcp://127.0.0.1:0"},
    {"--stream", true, "where the triad listens (tcp://), or where it sends datagrams (udp://)",
     "URL", "tcp://127.0.0.1:0"},
    {"--pty", false, "the table on a pseudo-terminal (a serial port) instead of TCP"},
    {"--dialect", true, "the table's and triad's dialect (default: configs/lab_sim.yaml's)",
     "FILE"},
    {"--noise", true, "a noise file (abical noise -o): white, flicker, random walk per axis",
     "FILE"},
    {"--sigma", true, "white noise per sample without --noise, output units", "S", "1e-5"},
    {"--rate", true, "the triad's sample rate", "HZ", "200"},
    {"--slew", true, "the table's speed on each axis", "DEG_PER_S", "90"},
    {"--settle", true, "the platform rings this long after arriving", "S", "0.2"},
    {"--temp", true, "the triad's temperature", "C", "25"},
    {"--seed", true, "random seed", "K", "1"},
    {"--fault", true,
     "faults for tests at the K-th move command: no-reply, error, garbage, overlong, close, "
     "close-always, stream-stop, stream-garbage, clock-jump; stream-partial (always)",
     "NAME[:K],..."},
    {"--hold-seeded", false,
     "the noise restarts at every arrival from a seed of the position and repeats every 50 "
     "samples: a hold of a multiple of 50 samples has the same mean wherever it starts (tests "
     "that compare two runs hold by hold)"},
    {"--command-log", true, "append every command the table receives to this file", "FILE"},
};

std::atomic<bool> g_quit{false};
extern "C" void OnQuit(int) { g_quit.store(true); }

}  // namespace

int RunInstruments(const std::vector<std::string>& args) {
  for (const auto& a : args) {
    if (a == "--help" || a == "-h") {
      std::cout << HelpText(kUsage,
                            "Serves a simulated turntable and triad (docs/lab.md) until SIGINT "
                            "or SIGTERM; prints one line per endpoint\n(\"table URL\", \"stream "
                            "URL\") once listening.",
                            kFlags);
      return 0;
    }
  }
  auto flags = Flags::Parse(args, kFlags);
  if (!flags.ok()) return UsageError("instruments", flags.status().message(), kUsage);
  if (!flags->positional().empty())
    return UsageError("instruments", "no positional arguments", kUsage);
  if (!flags->Has("--truth")) return UsageError("instruments", "--truth is required", kUsage);
  InstrumentsOptions o;
  auto truth = LoadTruthFile(flags->Get("--truth"));
  if (!truth.ok()) return Fail("instruments", truth.status());
  o.truth = *truth;
  if (flags->Has("--noise")) {
    auto noise = LoadNoiseModelFile(flags->Get("--noise"));
    if (!noise.ok()) return Fail("instruments", noise.status());
    o.noise = *noise;
    o.noise_model = true;
  }
  for (auto [flag, field] : {std::pair{"--sigma", &o.sigma}, std::pair{"--rate", &o.rate_hz},
                             std::pair{"--slew", &o.slew_deg_s}, std::pair{"--settle", &o.settle_s},
                             std::pair{"--temp", &o.temp_c}}) {
    auto v = flags->GetDouble(flag, *field);
    if (!v.ok()) return UsageError("instruments", v.status().message(), kUsage);
    *field = *v;
  }
  auto seed = flags->GetSeed("--seed", 1);
  if (!seed.ok()) return UsageError("instruments", seed.status().message(), kUsage);
  o.seed = *seed;
  o.table = flags->Get("--table", o.table);
  o.stream = flags->Get("--stream", o.stream);
  o.pty = flags->Has("--pty");
  o.hold_seeded = flags->Has("--hold-seeded");
  o.dialect_path = flags->Get("--dialect");
  o.command_log = flags->Get("--command-log");
  std::stringstream faults(flags->Get("--fault"));
  for (std::string item; std::getline(faults, item, ',');)
    if (!item.empty()) o.faults.push_back(item);
  if (Status s = o.Validate(); !s.ok()) return UsageError("instruments", s.message(), kUsage);
  struct sigaction sa {};
  sa.sa_handler = OnQuit;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  signal(SIGPIPE, SIG_IGN);
  Status s = ServeInstruments(
      o, [](const std::string& line) { std::cout << line << std::endl; }, &g_quit);
  if (!s.ok()) return Fail("instruments", s);
  return 0;
}

}  // namespace abical::cli
