// Progress of a long computation, for a caller that wants to show it: the
// library never prints; it calls this with how much of the work is done.
#ifndef ABICAL_PROGRESS_H_
#define ABICAL_PROGRESS_H_

#include <cstdint>
#include <functional>

namespace abical {

// `done` of `total` units (random starts, trials, bytes read, fits), done <=
// total, called one call at a time (never concurrently), possibly from a
// worker thread. Empty: no progress is reported. A progress callback must
// not throw.
using ProgressFn = std::function<void(int64_t done, int64_t total)>;

}  // namespace abical

#endif  // ABICAL_PROGRESS_H_
