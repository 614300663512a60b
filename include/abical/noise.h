/// \file
/// Noise characterisation of a static log: the overlapping Allan deviation per
/// axis (IEEE Std 952 / 1293) and the fitted noise terms, streamed in constant
/// memory. docs/noise.md has the model, the estimator and the checks.
///
/// Estimator. With S_i = sum_{j<i} (y_j - y_0) (one axis, y_0 its first sample,
/// so that the sums stay small), the overlapping Allan variance at tau = m tau0 is
/// \verbatim
///   AVAR(m) = sum_i (S_{i+2m} - 2 S_{i+m} + S_i)^2 / (2 m^2 M),  M terms.
/// \endverbatim
/// Averaging factors m = 1, 2, 4, ... (octaves), m <= samples / 4. Up to
/// m = overlap_points every start i is used (fully overlapping); above, starts at
/// stride s = m / overlap_points: the fully overlapping estimator of the log
/// block-averaged by s (exactly: a block mean of m samples starting at a multiple
/// of s is the mean of m/s consecutive s-block means), which keeps each tau's
/// ring buffer of S at 2 overlap_points + 1 entries. Memory: at most
/// 3 x (2 overlap_points + 1) doubles per octave, log2(samples) octaves (2.4 MB
/// for a 10^12-row log at the default 1024), whatever the log's length.
///
/// Covariance of the estimates (docs/noise.md): for Gaussian noise of the
/// model, Cov(AVAR_a, AVAR_b) = 2 / (n_a n_b) sum_{k,l} Cov(d^a_k, d^b_l)^2 over
/// the second differences d of the two octaves, from the generalised covariance
/// of the phase of each noise type (AllanCovariance). The terms are fitted to
/// the points by generalised least squares with it (FitNoiseTerms). Degrees of
/// freedom of each point: 2 AVAR^2 / Var(AVAR) of the fitted model (the NIST SP
/// 1065 Table 5 white FM value when no term was fitted); the interval is the
/// chi-square one, 68.3 % (1 sigma) by default.
///
/// Noise terms (file units, IEEE 952/1293 conventions):
/// \verbatim
///   AVAR(tau) = 3 Q^2 / tau^2 + N^2 / tau + (2 ln 2 / pi) B^2 + K^2 tau / 3
/// \endverbatim
/// Q quantisation (output units x s), N white noise / velocity random walk
/// (output units / sqrt(Hz)), B bias instability (output units; the flicker
/// floor sigma_A = 0.664 B), K rate random walk (output units x sqrt(Hz)).
#ifndef ABICAL_NOISE_H_
#define ABICAL_NOISE_H_

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "abical/ingest.h"
#include "abical/status.h"

namespace abical {

/// How a static log is analysed (abical noise).
struct AllanOptions {
  /// The sample rate, Hz, of a log without a time column (--rate); >= 0 and
  /// finite. Default 0 (none given: the log needs its time column).
  double rate_hz = 0.0;
  /// The start of the time range used, s in the log's time (--from-s).
  /// Default -infinity (from the first sample).
  double from_s = -std::numeric_limits<double>::infinity();
  /// The end of the time range used, s in the log's time (--to-s); above
  /// from_s. Default +infinity (to the last sample).
  double to_s = std::numeric_limits<double>::infinity();
  /// Use only the log's longest still interval (static detection). Default false.
  bool longest_still = false;
  /// Fully overlapping up to this averaging factor m, strided above (see the
  /// top); a power of two in 1..2^20. Default 1024.
  int overlap_points = 1024;
  /// The confidence level of the interval on each sigma_A, in (0, 1).
  /// Default 0.683 (1 sigma).
  double confidence = 0.683;
  /// The log's format: auto | csv | imu_tk (choices::kLogFormat). Default "auto".
  std::string format = "auto";
  /// A csv log's column names (--columns; CsvColumns). Default: the standard names.
  CsvColumns columns;
  Status Validate() const;  ///< one line per bad field, named by its flag
};

/// Streams samples (three axes) into the Allan sums of every octave.
class AllanAccumulator {
 public:
  /// An empty accumulator, fully overlapping up to m = `overlap_points`
  /// (AllanOptions::overlap_points, a power of two; below 1 counts as 1).
  explicit AllanAccumulator(int overlap_points = 1024);
  ~AllanAccumulator();
  AllanAccumulator(AllanAccumulator&&) noexcept;             ///< movable
  AllanAccumulator& operator=(AllanAccumulator&&) noexcept;  ///< movable
  /// Adds the next sample `y` (x, y, z, output units; equally spaced).
  void Add(const double y[3]);
  long samples() const { return samples_; }  ///< the samples added

  /// The Allan sums of one averaging factor.
  struct Octave {
    long m = 0;                                      ///< averaging factor (samples)
    long stride = 1;                                 ///< starts every `stride` samples
    long terms = 0;                                  ///< second differences summed
    Eigen::Vector3d avar = Eigen::Vector3d::Zero();  ///< file units^2 (tau0 = 1: no time)
  };
  /// Every octave with m <= samples / 4 and at least one term.
  std::vector<Octave> Octaves() const;

 private:
  struct Level;
  void Grow();
  std::vector<std::unique_ptr<Level>> levels_;
  /// The sums of the last 2 overlap_points + 1 samples, shared by the unstrided
  /// octaves (levels_[0 .. shared_ - 1]), which keep no ring of their own.
  std::vector<double> base_;
  size_t base_mask_ = 0;
  size_t shared_ = 0;
  int overlap_points_;
  long samples_ = 0;
  double ref_[3] = {0, 0, 0};
  double sum_[3] = {0, 0, 0};
};

/// One averaging time of an Allan analysis, per axis.
struct AllanPoint {
  double tau_s = 0.0;  ///< the averaging time tau = m tau0, s
  ///@{
  /// The octave's averaging factor m (samples), stride of its starts and
  /// number of second differences summed (AllanAccumulator::Octave).
  long m = 0, stride = 1, terms = 0;
  ///@}
  Eigen::Vector3d adev = Eigen::Vector3d::Zero();  ///< Allan deviation sigma_A, output units
  Eigen::Vector3d lo = Eigen::Vector3d::Zero();    ///< the interval on adev: its low end
  Eigen::Vector3d hi = Eigen::Vector3d::Zero();    ///< the interval on adev: its high end
  Eigen::Vector3d edf = Eigen::Vector3d::Zero();   ///< equivalent degrees of freedom
};

/// One fitted noise term of one axis.
struct NoiseTerm {
  bool present = false;  ///< false: not supported by the data (fitted below twice its sigma)
  double value = 0.0;    ///< file units (see the top)
  double sigma = 0.0;    ///< its 1 sigma, file units
};

/// The noise model of one axis: the four terms of the top and their fit.
struct AxisNoise {
  ///@{
  /// The terms Q (quantization), N (white), B (bias_instability) and K
  /// (random_walk), in the file units of the top.
  NoiseTerm quantization, white, bias_instability, random_walk;
  ///@}
  double bias_instability_tau_s = 0.0;  ///< where the fitted sigma_A is smallest (floor)
  double chi2 = 0.0;                    ///< r^T C^-1 r of the GLS fit (C: the points' covariance)
  int dof = 0;                          ///< points - terms
  double widened = 1.0;  ///< the sigmas' Birge widening sqrt(chi2 / dof) (1: chi2 not too large)
  /// False: the GLS iteration did not reach its fixed point (fit_failure says
  /// why); the terms are then not the GLS estimates, and calibrate and design
  /// refuse them. Written as fit.converged (and fit.reason) in the noise file.
  bool converged = true;
  std::string fit_failure;  ///< why the fit did not converge (empty when it did)
  /// Correlation of the squared terms' estimates (Q^2, N^2, B^2, K^2; 0 for an absent term).
  Eigen::Matrix4d correlation = Eigen::Matrix4d::Zero();
  /// Some term is present.
  bool any() const {
    return quantization.present || white.present || bias_instability.present || random_walk.present;
  }
  /// The model's Allan variance at tau (file units^2).
  double Avar(double tau_s) const;
};

/// The Allan analysis of a static log: the points and the fitted terms per axis.
struct AllanAnalysis {
  std::string source;              ///< the log's path
  long samples = 0;                ///< the samples analysed
  double sample_interval_s = 0.0;  ///< tau0, s
  /// The time of the first sample used, s ...
  double start_s = 0.0, end_s = 0.0;  ///< ... and of the last
  std::vector<AllanPoint> points;     ///< one per octave, tau increasing
  AxisNoise axis[3];                  ///< the fitted terms of x, y and z
  std::vector<std::string>
      warnings;  ///< for people: too few averaging times, gaps, repeated stamps
};

/// From the octaves of an accumulator (tau0 the sample interval): the
/// deviations, the fit, the EDF and the intervals.
AllanAnalysis AnalyzeAllan(const AllanAccumulator& acc, double sample_interval_s,
                           const AllanOptions& options);
/// Reads a log (continuous CSV columns, ingest.h, or imu_tk text) in one
/// pass (two with longest_still) and analyses it. Refuses fewer than 16 samples,
/// a log with no time column and no rate, and a time that is not increasing.
Expected<AllanAnalysis> AnalyzeAllanLog(const std::string& path, const AllanOptions& options);

/// The covariance of the points' Allan variance estimates (file units^4) for
/// Gaussian noise of a model: a quadratic form in the squared terms
/// (Q^2, N^2, B^2, K^2) whose coefficients depend only on the points' m,
/// stride, terms and tau (computed once; ~0.1 s for 20 octaves of any length,
/// bench/allan_bench.cc). docs/noise.md has the derivation.
class AllanCovariance {
 public:
  AllanCovariance() = default;  ///< of no points
  /// The coefficients for `points` (their m, stride, terms and tau).
  explicit AllanCovariance(const std::vector<AllanPoint>& points);
  /// The points' covariance at squared terms (Q^2, N^2, B^2, K^2), file units^4.
  Eigen::MatrixXd At(const Eigen::Vector4d& squared_terms) const;
  /// The points' covariance at `model`'s present terms, file units^4.
  Eigen::MatrixXd At(const AxisNoise& model) const;
  int size() const { return n_; }  ///< the number of points

 private:
  int n_ = 0;
  std::vector<Eigen::Matrix4d> blocks_;  ///< n x n, row-major: C_ij = c^T blocks_(i, j) c
};

/// The generalised least-squares fit of the terms to the points of one axis:
/// the points' covariance at the current model (AllanCovariance), iterated;
/// terms that are not supported (below twice their sigma) are dropped and the
/// rest refitted. The second form reuses a covariance of these points.
AxisNoise FitNoiseTerms(const std::vector<AllanPoint>& points, int axis);
/// The same fit with `covariance` (an AllanCovariance of these points).
AxisNoise FitNoiseTerms(const std::vector<AllanPoint>& points, int axis,
                        const AllanCovariance& covariance);

/// The `noise:` block (keys of the top, as docs/noise.md), then `allan:`: the
/// table of tau, sigma_A, interval and EDF per axis. A file of its own:
/// `abical_noise: 1` first.
std::string AllanToYaml(const AllanAnalysis& a);
/// The summary for people: each term in file units and in ug units
/// (`nominal_scale` output units per g), and the table.
std::string FormatAllan(const AllanAnalysis& a, double nominal_scale);
/// A self-contained HTML page: the log-log plot per axis with the intervals and
/// the fitted terms' lines, and the tables. Everything from the file escaped.
std::string AllanReportHtml(const AllanAnalysis& a, double nominal_scale);

/// A simulated static log of one axis with the model's noise, n samples at
/// tau0 (docs/noise.md): white N / sqrt(tau0) per sample; flicker by Kasdin's
/// 1/f filter (h_0 = 1, h_k = h_{k-1} (k - 1/2) / k, over the whole log, by FFT)
/// on white innovations of sigma B, so that its Allan floor is 0.664 B; a random
/// walk of increments K sqrt(tau0); quantisation as the difference of white
/// phase of sigma Q over tau0. Reproducible for a seed.
std::vector<double> SimulateNoise(const AxisNoise& model, double tau0_s, long n, uint64_t seed);

/// A noise model read back (abical noise's file, or the `noise:` block alone):
/// what calibrate and design use.
struct NoiseModel {
  AxisNoise axis[3];   ///< the terms of x, y and z
  std::string source;  ///< the file it was read from
  /// Variance of the mean of a dwell of `dwell_s` seconds on `axis`: the
  /// model's Allan variance at tau = dwell (docs/noise.md: half the variance of
  /// the difference of two adjacent dwell means; N^2 / T for white noise).
  double MeanVariance(int axis, double dwell_s) const { return this->axis[axis].Avar(dwell_s); }
};
/// Parses a noise model from YAML `text` (abical noise's file, or the
/// `noise:` block alone); errors name `source` and the line.
Expected<NoiseModel> ParseNoiseModelYaml(const std::string& text, const std::string& source);
/// Reads the noise model file at `path` (ParseNoiseModelYaml); kIoError when
/// it cannot be read.
Expected<NoiseModel> LoadNoiseModelFile(const std::string& path);

}  // namespace abical

#endif  // ABICAL_NOISE_H_
