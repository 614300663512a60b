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
// Worker threads of montecarlo --threads.
constexpr int kMaxThreads = 1'024;

// design --sweep-tilt: angles within +-360 deg, at most this many rows.
constexpr double kMaxSweepAbsDeg = 360.0;
constexpr int kMaxSweepPoints = 100'000;
// design --optimize: positions of the design searched (the exchange is
// linear in it per pass, the BFGS refinement quadratic; 200 positions take
// 12 s with the default grid and starts), candidates of the grid (grid step),
// random starts, and --smallest's --max-positions.
constexpr int kMaxDesignPositions = 200;
constexpr int kMaxDesignCandidates = 20'000;
constexpr int kMaxDesignStarts = 1'000;
// ... and their product starts x positions x candidates, which the exchange's
// time follows (13 us a unit for the 12-parameter model measured: 8 starts x
// 200 positions x 576 candidates took 12 s): 1e7 is about 2-5 minutes.
constexpr double kMaxDesignWork = 1e7;

// Distinct positions of a dataset (each its own label): the full fit holds
// about 3.3 KB a position at its peak (dense 3N x p Jacobians, their copies
// and factorisations) and takes ~0.1-0.2 ms a position, so 1e6 positions are
// ~3.3 GB and a couple of minutes; beyond that the read is refused.
constexpr int kMaxDatasetPositions = 1'000'000;

// Columns of a CSV header.
constexpr int kMaxCsvColumns = 10'000;

// report --pdf: the PDF Chromium may write (a certificate is ~100 KB), and
// the longest --pdf-timeout.
constexpr long long kMaxPdfBytes = 256LL << 20;
constexpr double kMaxPdfTimeoutS = 3600.0;

// Values of flags that enter the arithmetic of simulate, design and noise:
// ranges that keep every number written finite (simulate --sigma 1e308
// overflowed to -inf, noise --rate 1e-308 gave NaN times). Generous for any
// instrument: output units may be counts.
constexpr double kMaxNoiseSigma = 1e6;              // --sigma, --vibration (output units)
constexpr double kMaxAngleSigmaArcsec = 1'296'000;  // one turn
constexpr double kMinSampleRateHz = 1e-6;           // one sample in 11.6 days
constexpr double kMaxSampleRateHz = 1e9;
constexpr double kMaxAbsTiltDeg = 360.0;         // --tilt, --overshoot
constexpr double kMaxAbsTemperatureC = 1000.0;   // --temps
constexpr double kMaxTemperatureNoiseC = 100.0;  // --temp-noise
constexpr double kMaxDurationS = 1e9;            // --dwell, --dwell-s, --move-s: 31 years
constexpr double kMinNominalScale = 1e-12;       // --nominal-scale (output units per g)
constexpr double kMaxNominalScale = 1e12;

}  // namespace abical::limits

#endif  // ABICAL_LIMITS_H_
