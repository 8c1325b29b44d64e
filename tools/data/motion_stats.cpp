#include "tools/data/motion_stats.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <sstream>

namespace tandem::data {
namespace {

constexpr double kPi = 3.14159265358979323846;

// In-place iterative radix-2 FFT; a.size() must be a power of two.
void fft(std::vector<std::complex<double>>& a) {
  const std::size_t n = a.size();
  for (std::size_t i = 1, j = 0; i < n; ++i) {
    std::size_t bit = n >> 1;
    for (; j & bit; bit >>= 1) j ^= bit;
    j ^= bit;
    if (i < j) std::swap(a[i], a[j]);
  }
  for (std::size_t len = 2; len <= n; len <<= 1) {
    const double ang = -2.0 * kPi / static_cast<double>(len);
    const std::complex<double> wl(std::cos(ang), std::sin(ang));
    for (std::size_t i = 0; i < n; i += len) {
      std::complex<double> w(1.0, 0.0);
      for (std::size_t k = 0; k < len / 2; ++k) {
        const std::complex<double> u = a[i + k], v = a[i + k + len / 2] * w;
        a[i + k] = u + v;
        a[i + k + len / 2] = u - v;
        w *= wl;
      }
    }
  }
}

// Adds one Hann-windowed segment [from, from + len) of every axis to the PSD sums.
void add_segment(const std::vector<Vec3>& v, std::size_t from, std::size_t len, double rate_hz,
                 std::array<std::vector<double>, 3>& psd) {
  std::vector<double> w(len);
  double w2 = 0;
  for (std::size_t i = 0; i < len; ++i) {
    w[i] = len > 1 ? 0.5 - 0.5 * std::cos(2.0 * kPi * static_cast<double>(i) / static_cast<double>(len - 1)) : 1.0;
    w2 += w[i] * w[i];
  }
  // Scale the segment's periodogram by its own length so that short (zero-padded) series
  // weigh in proportion to their samples, as a long series' several segments do.
  const double weight = static_cast<double>(len) / static_cast<double>(kWelchSegment);
  std::vector<std::complex<double>> buf(kWelchSegment);
  for (std::size_t axis = 0; axis < 3; ++axis) {
    std::fill(buf.begin(), buf.end(), std::complex<double>{});
    for (std::size_t i = 0; i < len; ++i) buf[i] = w[i] * v[from + i][axis];
    fft(buf);
    for (std::size_t k = 0; k < psd[axis].size(); ++k) {
      const double one_sided = (k == 0 || 2 * k == kWelchSegment) ? 1.0 : 2.0;
      psd[axis][k] += weight * one_sided * std::norm(buf[k]) / (w2 * rate_hz);
    }
  }
}

BandShares bands(const std::vector<double>& f, const std::vector<double>& p) {
  BandShares b;
  double moment = 0;
  const double df = f.size() > 1 ? f[1] - f[0] : 1.0;
  for (std::size_t k = 0; k < f.size(); ++k) {
    const double e = p[k] * df;
    b.total += e;
    moment += e * f[k];
    for (int i = 0; i < kBands; ++i) {
      const auto u = static_cast<std::size_t>(i);
      const bool last = i + 1 == kBands;
      if (f[k] >= kBandEdgesHz[u] && (f[k] < kBandEdgesHz[u + 1] || last)) b.fraction[u] += e;
    }
  }
  if (b.total > 0) {
    for (double& x : b.fraction) x /= b.total;
    b.centroid_hz = moment / b.total;
  }
  return b;
}

// Linear-interpolated percentile of sorted values, q in [0, 1].
double percentile(const std::vector<double>& sorted, double q) {
  const double pos = q * static_cast<double>(sorted.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (pos - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

SpeedStats speed_stats(std::vector<double> s) {
  SpeedStats r;
  std::sort(s.begin(), s.end());
  double sum = 0;
  std::size_t rest = 0;
  for (double x : s) {
    sum += x;
    rest += x < kRestSpeedMps ? 1 : 0;
  }
  r.mean = sum / static_cast<double>(s.size());
  r.p10 = percentile(s, 0.10);
  r.p50 = percentile(s, 0.50);
  r.p90 = percentile(s, 0.90);
  r.p99 = percentile(s, 0.99);
  r.max = s.back();
  r.rest_fraction = static_cast<double>(rest) / static_cast<double>(s.size());
  return r;
}

Vec3 to_vec(const est::Sample& s, std::size_t first) {
  return {static_cast<double>(s[first]), static_cast<double>(s[first + 1]), static_cast<double>(s[first + 2])};
}

}  // namespace

MotionStats motion_stats(const std::vector<MotionSeries>& series, double rate_hz) {
  MotionStats r;
  std::vector<double> hs, vs;
  std::array<double, 3> sum{}, sum2{};
  double acc_h2 = 0, acc_v2 = 0;
  const std::size_t bins = kWelchSegment / 2 + 1;
  for (auto& p : r.psd) p.assign(bins, 0.0);
  double weight = 0;  // total periodogram weight, in segments
  std::array<double, est::kMaxHorizon> cv_sum{};
  std::array<std::size_t, est::kMaxHorizon> cv_n{};
  for (const MotionSeries& m : series) {
    const std::vector<Vec3>& v = m.velocity_mps;
    const std::size_t n = v.size();
    if (n == 0) continue;
    ++r.series;
    r.samples += n;
    for (std::size_t k = 0; k < n; ++k) {
      hs.push_back(std::hypot(v[k][0], v[k][1]));
      vs.push_back(std::abs(v[k][2]));
      for (std::size_t c = 0; c < 3; ++c) {
        sum[c] += v[k][c];
        sum2[c] += v[k][c] * v[k][c];
      }
      const Vec3& a = m.accel_mps2[k];
      acc_h2 += a[0] * a[0] + a[1] * a[1];
      acc_v2 += a[2] * a[2];
    }
    for (std::size_t h = 1; h <= static_cast<std::size_t>(est::kMaxHorizon) && h < n; ++h) {
      double e2 = 0;
      for (std::size_t k = 0; k + h < n; ++k) {
        for (std::size_t c = 0; c < 3; ++c) {
          const double e = v[k + h][c] - v[k][c];
          e2 += e * e;
        }
      }
      cv_sum[h - 1] += e2 / 3.0;
      cv_n[h - 1] += n - h;
    }
    const std::size_t seg = kWelchSegment;
    if (n < seg) {
      add_segment(v, 0, n, rate_hz, r.psd);
      weight += static_cast<double>(n) / static_cast<double>(seg);
    } else {
      for (std::size_t from = 0; from + seg <= n; from += seg / 2) {
        add_segment(v, from, seg, rate_hz, r.psd);
        weight += 1.0;
      }
    }
  }
  if (r.samples == 0) throw DataError("motion statistics: no samples (empty dataset or every segment dropped)");
  const auto n = static_cast<double>(r.samples);
  r.duration_s = n / rate_hz;
  r.horizontal = speed_stats(std::move(hs));
  r.vertical = speed_stats(std::move(vs));
  r.accel_rms_horizontal_mps2 = std::sqrt(acc_h2 / n);
  r.accel_rms_vertical_mps2 = std::sqrt(acc_v2 / n);
  for (std::size_t c = 0; c < 3; ++c) r.velocity_variance += (sum2[c] / n - (sum[c] / n) * (sum[c] / n)) / 3.0;
  for (std::size_t h = 0; h < r.cv_mse.size(); ++h) {
    r.cv_mse[h] = cv_n[h] ? cv_sum[h] / static_cast<double>(cv_n[h]) : 0.0;
    r.cv_normalized[h] = r.velocity_variance > 0 ? r.cv_mse[h] / (2.0 * r.velocity_variance) : 0.0;
  }
  r.freq_hz.resize(bins);
  for (std::size_t k = 0; k < bins; ++k) {
    r.freq_hz[k] = static_cast<double>(k) * rate_hz / static_cast<double>(kWelchSegment);
    for (auto& p : r.psd) p[k] /= weight;
  }
  std::vector<double> ph(bins);
  for (std::size_t k = 0; k < bins; ++k) ph[k] = r.psd[0][k] + r.psd[1][k];
  r.horizontal_bands = bands(r.freq_hz, ph);
  r.vertical_bands = bands(r.freq_hz, r.psd[2]);
  return r;
}

std::vector<MotionSeries> filtered_series(const Dataset& ds, const std::vector<std::size_t>& trials) {
  std::vector<MotionSeries> out;
  for (std::size_t i : trials) {
    MotionSeries m;
    for (const est::Sample& s : ds.trials[i].samples) {
      m.velocity_mps.push_back(to_vec(s, 0));
      m.accel_mps2.push_back(to_vec(s, 3));
    }
    out.push_back(std::move(m));
  }
  return out;
}

std::vector<MotionSeries> zero_phase_series(const Dataset& ds, const std::vector<std::size_t>& trials,
                                            double rate_hz) {
  std::vector<MotionSeries> out;
  for (std::size_t i : trials) {
    const TrialSamples& t = ds.trials[i];
    std::vector<Vec3> p = t.lead_in_m;
    p.insert(p.end(), t.positions_m.begin(), t.positions_m.end());
    MotionSeries m;
    // v[k] = (p[k+1] - p[k-1]) / 2dt; a[k] = (v[k+1] - v[k-1]) / 2dt: both centred, no lag.
    std::vector<Vec3> v;
    for (std::size_t k = 1; k + 1 < p.size(); ++k) {
      Vec3 x{};
      for (std::size_t c = 0; c < 3; ++c) x[c] = 0.5 * rate_hz * (p[k + 1][c] - p[k - 1][c]);
      v.push_back(x);
    }
    for (std::size_t k = 1; k + 1 < v.size(); ++k) {
      Vec3 a{};
      for (std::size_t c = 0; c < 3; ++c) a[c] = 0.5 * rate_hz * (v[k + 1][c] - v[k - 1][c]);
      m.velocity_mps.push_back(v[k]);
      m.accel_mps2.push_back(a);
    }
    out.push_back(std::move(m));
  }
  return out;
}

namespace {

void json_speed(std::ostringstream& s, const char* name, const SpeedStats& x) {
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "\"%s\": {\"mean\": %.6g, \"p10\": %.6g, \"p50\": %.6g, \"p90\": %.6g, \"p99\": %.6g, "
                "\"max\": %.6g, \"rest_fraction\": %.6g}",
                name, x.mean, x.p10, x.p50, x.p90, x.p99, x.max, x.rest_fraction);
  s << buf;
}

void json_bands(std::ostringstream& s, const char* name, const BandShares& b) {
  s << '"' << name << "\": {\"edges_hz\": [";
  for (std::size_t i = 0; i < kBandEdgesHz.size(); ++i) s << (i ? ", " : "") << kBandEdgesHz[i];
  s << "], \"fraction\": [";
  char buf[64];
  for (std::size_t i = 0; i < b.fraction.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%s%.6g", i ? ", " : "", b.fraction[i]);
    s << buf;
  }
  std::snprintf(buf, sizeof buf, "], \"centroid_hz\": %.6g, \"total\": %.6g}", b.centroid_hz, b.total);
  s << buf;
}

void json_array(std::ostringstream& s, const char* name, const std::array<double, est::kMaxHorizon>& a) {
  s << '"' << name << "\": [";
  char buf[32];
  for (std::size_t i = 0; i < a.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%s%.6g", i ? ", " : "", a[i]);
    s << buf;
  }
  s << "]";
}

}  // namespace

std::string motion_stats_json(const MotionStats& m) {
  std::ostringstream s;
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "{\"samples\": %zu, \"series\": %zu, \"duration_s\": %.6g, \"velocity_variance\": %.6g, "
                "\"accel_rms_horizontal_mps2\": %.6g, \"accel_rms_vertical_mps2\": %.6g,\n  ",
                m.samples, m.series, m.duration_s, m.velocity_variance, m.accel_rms_horizontal_mps2,
                m.accel_rms_vertical_mps2);
  s << buf;
  json_speed(s, "speed_horizontal", m.horizontal);
  s << ",\n  ";
  json_speed(s, "speed_vertical", m.vertical);
  s << ",\n  ";
  json_bands(s, "bands_horizontal", m.horizontal_bands);
  s << ",\n  ";
  json_bands(s, "bands_vertical", m.vertical_bands);
  s << ",\n  ";
  json_array(s, "cv_mse", m.cv_mse);
  s << ",\n  ";
  json_array(s, "cv_normalized", m.cv_normalized);
  s << "}";
  return s.str();
}

}  // namespace tandem::data
