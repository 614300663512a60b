#include "abical/ingest.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <unordered_map>

#include "abical/status.h"
#include "ingest/dataset_read.h"
#include "util/batch_means.h"

namespace abical {
namespace {

// Rows of one position must agree on the commanded angles to this (deg);
// commanded angles are exact, so this only forgives text rounding.
constexpr double kAngleAgreementDeg = 1e-6;

// A row in one layout whatever the file's columns (NaN: absent).
enum Col { kTilt = 0, kRotary, kVx, kVy, kVz, kTime, kTemp, kSx, kSy, kSz, kN, kNumCols };

// Largest |output| accepted, in any unit: far beyond any sensor (32-bit
// counts are 4e9), and small enough that sums of squares over billions of
// samples cannot overflow. 1e308 is finite, but its square is not.
constexpr double kMaxAbsOutput = 1e15;
// Largest |commanded angle| accepted, deg (~280 turns): beyond it the angle's
// text has lost the resolution a calibration needs.
constexpr double kMaxAbsAngleDeg = 1e5;
// Largest sample count of an averaged row (n): a year at 30 kHz.
constexpr double kMaxRowSamples = 1e12;

const char* const kColName[] = {"tilt_deg", "rotary_deg", "vx", "vy", "vz", "time_s",
                                "temp_c",   "sx",         "sy", "sz", "n"};

std::string Num(double v) {
  char b[32];
  std::snprintf(b, sizeof(b), "%.10g", v);
  return b;
}

// Refuses values that are finite but cannot be a reading, a table angle, a
// sigma or a sample count.
Status CheckRange(const std::string& source, long line, const double* v) {
  for (int c = kTilt; c < kNumCols; ++c) {
    if (c == kTime || c == kTemp || std::isnan(v[c])) continue;
    double limit = c <= kRotary ? kMaxAbsAngleDeg : kMaxAbsOutput;
    if (c == kN) limit = kMaxRowSamples;
    bool ok = std::abs(v[c]) <= limit;
    const char* what = "|value| <= %g";
    if (c >= kSx && c <= kSz && v[c] < 0.0) ok = false, what = "a sigma is >= 0, and <= %g";
    if (c == kN && (v[c] < 1.0 || v[c] != std::floor(v[c])))
      ok = false, what = "a whole number of samples, 1 .. %g";
    if (!ok) {
      char b[200], w[64];
      std::snprintf(w, sizeof(w), what, limit);
      std::snprintf(b, sizeof(b), ": column '%s': %.17g is out of range (%s)", kColName[c], v[c],
                    w);
      return InvalidInput(source + ":" + std::to_string(line) + b);
    }
  }
  return Status::Ok();
}

CsvSpec Spec(PositionAngles angles) {
  CsvSpec s;
  s.text_column = "position";
  s.text_required = true;
  s.optional = {"time_s", "temp_c", "sx", "sy", "sz", "n"};
  if (angles == PositionAngles::kRequired) {
    s.required = {"tilt_deg", "rotary_deg", "vx", "vy", "vz"};
    s.aliases = {{}, {}, {"ax", "acc_x"}, {"ay", "acc_y"}, {"az", "acc_z"}};
  } else {
    s.required = {"vx", "vy", "vz"};
    s.aliases = {{"ax", "acc_x"}, {"ay", "acc_y"}, {"az", "acc_z"}};
  }
  return s;
}

class Accumulator {
 public:
  Accumulator(const std::string& source, PositionAngles angles)
      : source_(source), angles_(angles) {}

  Status Row(const CsvRow& r) {
    double v[kNumCols];
    const int shift = angles_ == PositionAngles::kRequired ? 0 : kVx;
    for (int c = 0; c < kNumCols; ++c) v[c] = c < shift ? NAN : r.values[c - shift];
    if (Status s = CheckRange(source_, r.line, v); !s.ok()) return s;
    // Raw logs hold long runs of one label: compare with the last label
    // before the map lookup, which would build a std::string per row.
    size_t k;
    if (last_ < pos_.size() && r.text == pos_[last_].data.label) {
      k = last_;
    } else if (auto it = index_.find(std::string(r.text)); it != index_.end()) {
      k = it->second;
    } else {
      k = pos_.size();
      if (k >= static_cast<size_t>(limits::kMaxDatasetPositions)) {
        return InvalidInput(source_ + ":" + std::to_string(r.line) + ": position '" +
                            std::string(r.text) + "' is position " + std::to_string(k + 1) +
                            "; the limit is " + std::to_string(limits::kMaxDatasetPositions) +
                            " positions (a fit holds about 3.5 KB a position)");
      }
      index_.emplace(std::string(r.text), k);
      pos_.emplace_back();
      PositionData& p = pos_.back().data;
      p.label = std::string(r.text);
      p.tilt_deg = std::isnan(v[kTilt]) ? 0.0 : v[kTilt];
      p.rotary_deg = std::isnan(v[kRotary]) ? 0.0 : v[kRotary];
      p.first_line = r.line;
      p.time_first_s = v[kTime];
      p.temp_min_c = std::numeric_limits<double>::infinity();
      p.temp_max_c = -std::numeric_limits<double>::infinity();
      if (!std::isnan(v[kSx])) p.row_sigma = Eigen::Vector3d(v[kSx], v[kSy], v[kSz]);
      if (!std::isnan(v[kN])) p.row_samples = static_cast<long>(v[kN]);
    }
    last_ = k;
    Slot& s = pos_[k];
    PositionData& p = s.data;
    if (angles_ == PositionAngles::kRequired &&
        (std::abs(p.tilt_deg - v[kTilt]) > kAngleAgreementDeg ||
         std::abs(p.rotary_deg - v[kRotary]) > kAngleAgreementDeg)) {
      return InvalidInput(source_ + ":" + std::to_string(r.line) + ": position '" + p.label +
                          "' has tilt_deg " + Num(v[kTilt]) + ", rotary_deg " + Num(v[kRotary]) +
                          " but line " + std::to_string(p.first_line) + " gave it " +
                          Num(p.tilt_deg) + ", " + Num(p.rotary_deg) +
                          ": the rows of one position must agree on its angles");
    }
    if (s.stats.count > 0 && (!std::isnan(v[kSx]) || !std::isnan(v[kN]))) {
      return InvalidInput(source_ + ":" + std::to_string(r.line) + ": position '" + p.label +
                          "' has a second row (the first is line " + std::to_string(p.first_line) +
                          "), but columns sx, sy, sz and n describe an averaged row: give one "
                          "row per position with them, or the raw samples without them");
    }
    const Eigen::Vector3d x(v[kVx], v[kVy], v[kVz]);
    s.stats.Add(x);
    s.batches.Add(x);
    const double temp = v[kTemp];
    if (!std::isnan(temp)) {
      s.temp_sum += temp;
      ++s.temp_n;
      p.temp_min_c = std::min(p.temp_min_c, temp);
      p.temp_max_c = std::max(p.temp_max_c, temp);
    }
    p.last_line = r.line;
    p.time_last_s = v[kTime];
    ++total_;
    return Status::Ok();
  }

  Dataset Finish(const CsvHeaderInfo& header) {
    Dataset d;
    d.source = source_;
    d.total_samples = total_;
    d.notes = header.notes;
    // present[] is in spec order: required then optional (time_s, temp_c, sx, sy, sz, n).
    const size_t opt = header.present.size() - 6;
    const bool sx = header.present[opt + 2], sy = header.present[opt + 3],
               sz = header.present[opt + 4];
    d.row_sigma_columns = sx || sy || sz;
    d.row_samples_column = header.present[opt + 5];
    d.row_sigma_columns_complete = sx && sy && sz;
    for (Slot& s : pos_) {
      PositionData p = s.data;
      p.count = s.stats.count;
      p.mean = s.stats.mean;
      p.stddev = s.stats.Stddev();
      p.mean_var = s.batches.MeanVariance();
      if (s.temp_n > 0) {
        p.temp_mean_c = s.temp_sum / static_cast<double>(s.temp_n);
      } else {
        p.temp_mean_c = p.temp_min_c = p.temp_max_c = NAN;
      }
      d.positions.push_back(std::move(p));
    }
    return d;
  }

 private:
  struct Slot {
    PositionData data;
    RunningStats stats;
    BatchMeans batches;
    double temp_sum = 0.0;
    long temp_n = 0;
  };
  const std::string& source_;
  const PositionAngles angles_;
  std::unordered_map<std::string, size_t> index_;
  std::vector<Slot> pos_;
  size_t last_ = static_cast<size_t>(-1);  // slot of the previous row
  long total_ = 0;
};

Status CheckRowSigmaColumns(const Dataset& d, long header_line) {
  if (d.row_sigma_columns && !d.row_sigma_columns_complete) {
    return InvalidInput(d.source + ":" + std::to_string(header_line) +
                        ": the header names some of sx, sy, sz but not all three: give the "
                        "sigma of every axis");
  }
  if (d.row_samples_column && !d.row_sigma_columns) {
    return InvalidInput(d.source + ":" + std::to_string(header_line) +
                        ": the header names n (samples per averaged row) without sx, sy, sz: "
                        "n is read only with each row's sigma");
  }
  return Status::Ok();
}

}  // namespace

bool Dataset::SingleSamplePositions() const {
  for (const auto& p : positions)
    if (p.count > 1 || p.given_mean_var.maxCoeff() > 0.0) return false;
  return true;
}

Expected<Dataset> ReadPositionsCsv(const std::string& path, PositionAngles angles,
                                   const CsvColumns& columns) {
  Accumulator acc(path, angles);
  CsvHeaderInfo header;
  CsvSpec spec = Spec(angles);
  spec.columns = columns;
  Status s = ReadCsvFile(
      path, spec, [&](const CsvRow& r) { return acc.Row(r); }, &header);
  if (!s.ok()) return s;
  Dataset d = acc.Finish(header);
  if (Status c = CheckRowSigmaColumns(d, 1); !c.ok()) return c;
  return d;
}

Expected<Dataset> ParsePositionsCsv(const std::string& text, const std::string& source,
                                    PositionAngles angles) {
  Accumulator acc(source, angles);
  CsvHeaderInfo header;
  Status s = ParseCsvText(
      text, source, Spec(angles), [&](const CsvRow& r) { return acc.Row(r); }, &header);
  if (!s.ok()) return s;
  Dataset d = acc.Finish(header);
  if (Status c = CheckRowSigmaColumns(d, 1); !c.ok()) return c;
  return d;
}

Expected<Dataset> ReadDatasetCsv(const std::string& path, const CsvColumns& columns) {
  return ReadPositionsCsv(path, PositionAngles::kRequired, columns);
}

Expected<Dataset> ParseDatasetCsv(const std::string& text, const std::string& source) {
  return ParsePositionsCsv(text, source, PositionAngles::kRequired);
}

Status ApplyRowSigma(const std::string& kind, Dataset* d) {
  if (!d->row_sigma_columns) {
    if (kind.empty()) return Status::Ok();
    return InvalidInput(d->source + ": ingest.row_sigma is '" + kind +
                        "' but the file has no sx, sy, sz columns");
  }
  if (kind != "mean" && kind != "sample") {
    return InvalidInput(
        d->source +
        ":1: columns sx, sy, sz give each row's sigma: say whether it is the sigma of the "
        "row's mean or of one of the samples it averages (ingest.row_sigma: mean | sample, or "
        "--row-sigma mean|sample; sample needs a column n with the samples per row)");
  }
  if (kind == "sample" && !d->row_samples_column) {
    return InvalidInput(d->source +
                        ":1: ingest.row_sigma sample: the sigma of one sample needs the number of "
                        "samples each row averages, in a column n");
  }
  for (PositionData& p : d->positions) {
    const std::string at =
        d->source + ":" + std::to_string(p.first_line) + ": position '" + p.label + "': ";
    if (!(p.row_sigma.minCoeff() > 0.0)) {
      return InvalidInput(at +
                          "sx, sy, sz must be > 0 (a sigma of 0 would weigh the row "
                          "infinitely)");
    }
    if (kind == "mean") {
      p.given_mean_var = p.row_sigma.cwiseAbs2();
      if (p.row_samples > 0) p.count = p.row_samples;
    } else {
      if (p.row_samples < 2) {
        return InvalidInput(at + "n is " + std::to_string(p.row_samples) +
                            ": a sigma of one sample needs n >= 2 samples in the row");
      }
      p.count = p.row_samples;
      p.stddev = p.row_sigma;
    }
    p.mean_var.setZero();
  }
  d->total_samples = 0;
  for (const PositionData& p : d->positions) d->total_samples += p.count;
  d->row_sigma = kind;
  return Status::Ok();
}

}  // namespace abical
