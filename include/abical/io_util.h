// Small file helpers shared by the loaders and writers.
#ifndef ABICAL_IO_UTIL_H_
#define ABICAL_IO_UTIL_H_

#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "abical/status.h"

namespace abical {

Expected<std::string> ReadWholeFile(const std::string& path);

// Writes `contents` to `path` atomically: a temporary file beside it, then
// rename. Refuses to write over any of `inputs` (compared as real paths).
Status WriteFileAtomic(const std::string& path, const std::string& contents,
                       const std::vector<std::string>& inputs = {});
// The same for output produced piece by piece (too large to hold in memory):
// `produce` is given a sink that appends to the temporary file.
Status WriteFileAtomicStreamed(const std::string& path,
                               const std::function<void(const std::function<void(std::string_view)>&)>& produce,
                               const std::vector<std::string>& inputs = {});

// The same for a producer that can fail part way (a bad input row): on an
// error status the temporary file is removed, nothing appears at `path`, and
// the status is returned.
Status WriteFileAtomicChecked(const std::string& path,
                              const std::function<Status(const std::function<void(std::string_view)>&)>& produce,
                              const std::vector<std::string>& inputs = {});

// True when two paths name the same existing file (or the same spelling).
bool SamePath(const std::string& a, const std::string& b);

std::string JoinLines(const std::vector<std::string>& lines);

// `s` as a YAML double-quoted scalar that reads back to exactly `s`: quotes,
// backslashes and control bytes escaped ("a: b" or "#x" stay text).
std::string QuoteYamlString(const std::string& s);

// Shortest round-trip text of a double ("%.17g", trimmed).
std::string FormatDouble(double v);

}  // namespace abical

#endif  // ABICAL_IO_UTIL_H_
