// Load a config and any input (positions CSV, continuous log, tumble log), calibrate as
// `abical calibrate` does, print the summary and the result file's text.
#include <iostream>

#include "abical/abical.h"  // the whole public API

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: calibrate_example CONFIG.yaml DATA.csv\n";
    return 2;
  }
  auto config = abical::LoadConfigFile(argv[1]);
  if (!config.ok()) {
    std::cerr << config.status().message() << "\n";
    return abical::ExitCode(config.status());
  }
  auto obs =
      abical::LoadObservations(argv[2], config->ingest);  // the config's ingest: and static: keys
  if (!obs.ok()) {
    std::cerr << obs.status().message() << "\n";
    return abical::ExitCode(obs.status());
  }
  auto result = abical::Calibrate(*obs, *config);  // linear, full, thermal or gravity_norm
  if (!result.ok()) {
    std::cerr << result.status().message() << "\n";
    return abical::ExitCode(result.status());
  }
  std::cout << abical::FormatSummary(*result);         // each parameter with its 1 sigma
  std::cout << abical::ResultFileText(*result, *obs);  // the -o file's text
  return 0;
}
