// libFuzzer target: the scheme reader on any bytes (see fuzz_checks.h).
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "fuzz_checks.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string problem =
      abical::fuzz::CheckScheme(std::string(reinterpret_cast<const char*>(data), size));
  if (!problem.empty()) {
    std::fprintf(stderr, "scheme_fuzz: %s\n", problem.c_str());
    std::abort();
  }
  return 0;
}
