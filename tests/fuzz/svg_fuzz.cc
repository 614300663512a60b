// libFuzzer target: the report's SVG plots on any labels and numbers, directly
// and through RenderReport (see fuzz_checks.h, CheckSvgPlot).
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "fuzz_checks.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string problem =
      abical::fuzz::CheckSvgPlot(std::string(reinterpret_cast<const char*>(data), size));
  if (!problem.empty()) {
    std::fprintf(stderr, "svg_fuzz: %s\n", problem.c_str());
    std::abort();
  }
  return 0;
}
