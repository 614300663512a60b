// Load a config and a dataset, calibrate as `abical calibrate` does, print the summary.
#include <iostream>

#include "abical/calibrate.h"
#include "abical/config.h"
#include "abical/dataset.h"
#include "abical/result.h"
#include "abical/summary.h"

int main(int argc, char** argv) {
  if (argc != 3) { std::cerr << "usage: calibrate_example CONFIG.yaml DATA.csv\n"; return 2; }
  auto config = abical::LoadConfigFile(argv[1]);
  if (!config.ok()) { std::cerr << config.status().message() << "\n"; return abical::ExitCode(config.status()); }
  auto data = abical::ReadDatasetCsv(argv[2]);
  if (!data.ok()) { std::cerr << data.status().message() << "\n"; return abical::ExitCode(data.status()); }
  auto result = abical::FitWithConfig(*data, *config);
  if (!result.ok()) { std::cerr << result.status().message() << "\n"; return abical::ExitCode(result.status()); }
  std::cout << abical::FormatSummary(*result);          // each parameter with its 1 sigma
  std::cout << abical::ResultToYaml(*result);           // the result file's text
  return 0;
}
