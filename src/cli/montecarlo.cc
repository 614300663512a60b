// TODO(issue 4): placeholder until the command lands; it refuses to run.
#include <iostream>

#include "cli.h"

namespace abical::cli {

int RunMonteCarlo(const std::vector<std::string>&) {
  std::cerr << "abical montecarlo: not available in this build yet\n";
  return 2;
}

}  // namespace abical::cli
