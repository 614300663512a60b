// Upper limits on the sizes an input can ask for: every count, grid and
// search driven by a flag or a file is checked against one of these before
// any work or allocation, and refused with a message that names the limit
// (docs/reliability-sizes.md lists them with their reasons).
#ifndef ABICAL_LIMITS_H_
#define ABICAL_LIMITS_H_

namespace abical::limits {

// Samples per position (simulate, design, plan.samples_per_position): 1e7
// samples at 100 Hz are 28 hours at one position.
constexpr int kMaxSamplesPerPosition = 10'000'000;
// Rows of one simulated CSV (positions x plateaus x samples, or a continuous
// log's duration x rate): about 80 GB of text.
constexpr double kMaxSimulatedRows = 1e9;
// Temperature plateaus of simulate --temps.
constexpr int kMaxTemperaturePlateaus = 1'000;
// Monte Carlo trials: each is a full fit (milliseconds) and keeps its
// estimate (a few hundred bytes) for the statistics.
constexpr int kMaxTrials = 1'000'000;
// Simulated samples of a whole Monte Carlo run (trials x positions x
// samples per position): about ten minutes of a core's random draws.
constexpr double kMaxMonteCarloSamples = 1e10;
// Worker threads of montecarlo --threads.
constexpr int kMaxThreads = 1'024;

// design --sweep-tilt: angles within +-360 deg, at most this many rows.
constexpr double kMaxSweepAbsDeg = 360.0;
constexpr int kMaxSweepPoints = 100'000;
// design --optimize: positions of the design searched (the exchange is
// linear in it per pass, the BFGS refinement quadratic; 200 positions take
// about a minute with the default grid), candidates of the grid (grid step),
// random starts, and --smallest's --max-positions.
constexpr int kMaxDesignPositions = 200;
constexpr int kMaxDesignCandidates = 20'000;
constexpr int kMaxDesignStarts = 1'000;

// Columns of a CSV header.
constexpr int kMaxCsvColumns = 10'000;

}  // namespace abical::limits

#endif  // ABICAL_LIMITS_H_
