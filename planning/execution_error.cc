#include "planning/execution_error.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <optional>
#include <stdexcept>

#include "model/base/parallel_tasks.h"

namespace endoguide {

namespace {

// Experiment 3.6 reports ranges: 20 repeats of registration, moving in and
// touching a target with the needle, the smallest and largest of each
// parameter rejected, range = max - min of the 18 left. For normal errors
// the expected range of the 2nd to 19th of 20 is 2 x 1.4076 sigma (the
// expected order statistics of 20 standard normals), so sigma = range / 2.815.
constexpr double kRangeOverSigma = 2 * 1.4076;

// Each repeat redid the registration (rotation zero and the carina touch
// that zeroes the depth) before setting alpha, the wheel and d, so the
// alpha range holds rotation zero + setting alpha, and the d range the
// depth zero + setting d (l was fixed; a depth error shows up as a
// different d). The experiment does not separate them: each pair gets
// half of the variance (sigma / sqrt 2 each).
ExecutionError fromRanges(double alphaRangeDeg, double wheelRangeDeg, double needleRangeMm,
                          const std::string& which) {
  ExecutionError e;
  const double sa = alphaRangeDeg / kRangeOverSigma, sd = needleRangeMm / kRangeOverSigma;
  e.rotationZeroDeg = e.alphaDeg = sa / std::sqrt(2.0);
  // The beta range was read on the wheel's angle scale (Figure 3.6 right).
  e.wheelDeg = wheelRangeDeg / kRangeOverSigma;
  e.needleMm = e.depthMm = sd / std::sqrt(2.0);
  char b[400];
  std::snprintf(b, sizeof b,
                "Experiment 3.6 (phantom, 5 targets x 20 repeats), %s ranges alpha %.0f deg, "
                "wheel %.0f deg, d %.0f mm as sigma = range / 2.815; alpha and d split equally "
                "with the rotation zero and the depth",
                which.c_str(), alphaRangeDeg, wheelRangeDeg, needleRangeMm);
  e.source = b;
  return e;
}

// SplitMix64: a counter-based stream per sample, the same on every platform.
std::uint64_t splitmix(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

// Unit normals by Box-Muller from 53-bit uniforms (std::normal_distribution differs between
// standard libraries).
class Normals {
 public:
  explicit Normals(std::uint64_t state) : state_(state) {}
  double next() {
    if (has_) return has_ = false, cached_;
    const double u1 = (double(splitmix(state_) >> 11) + 1) * 0x1.0p-53;  // (0, 1]
    const double u2 = double(splitmix(state_) >> 11) * 0x1.0p-53;
    const double r = std::sqrt(-2 * std::log(u1)), t = 2 * M_PI * u2;
    cached_ = r * std::sin(t), has_ = true;
    return r * std::cos(t);
  }

 private:
  std::uint64_t state_;
  double cached_ = 0;
  bool has_ = false;
};

// Unit normal draws per sample: zero, depth, then (alpha, wheel, needle) per needle slot.
struct Draws {
  int samples = 0, perViewpoint = 0, slots = 0;
  std::vector<double> z;  // (samples * stride)
  int stride() const { return 2 + 3 * slots; }
  const double* at(int s) const { return z.data() + std::size_t(s) * stride(); }
};

Draws drawErrors(int viewpoints, int slots, const ExecutionError& e, int threads) {
  Draws d;
  const int wanted = e.samples > 0 ? e.samples : kSamplesForHalfPercent;
  d.perViewpoint = (wanted + viewpoints - 1) / viewpoints;
  d.samples = d.perViewpoint * viewpoints;
  d.slots = slots;
  d.z.resize(std::size_t(d.samples) * d.stride());
  parallelTasks(viewpoints, threads, [&](int v, int) {
    for (int m = 0; m < d.perViewpoint; ++m) {
      const int s = v * d.perViewpoint + m;
      std::uint64_t state = e.seed * 0xd1342543de82ef95ull + std::uint64_t(s);
      Normals n(splitmix(state));
      double* out = d.z.data() + std::size_t(s) * d.stride();
      for (int i = 0; i < d.stride(); ++i) out[i] = n.next();
    }
  });
  return d;
}

// Cell of a grid index: dense table for small grids, else binary search.
class CellLookup {
 public:
  explicit CellLookup(const CoverageProblem& pr) : pr_(pr) {
    const NeedleGrid& g = pr.grid;
    const std::int64_t n = std::int64_t(g.dims.x()) * g.dims.y() * g.dims.z();
    for (int c = 0; c < pr.cells(); ++c) linear_.push_back(g.linear(pr.index[c]));
    if (n <= (std::int64_t(1) << 24)) {
      dense_.assign(std::size_t(n), -1);
      for (int c = 0; c < pr.cells(); ++c) dense_[std::size_t(linear_[c])] = c;
    }
  }
  // The cell holding parameter (alpha, beta, d), or -1.
  int find(const Eigen::Vector3d& n) const {
    const NeedleGrid& g = pr_.grid;
    const Eigen::Vector3i i = g.nearest(n);
    for (int a = 0; a < 3; ++a)
      if (i[a] < 0 || i[a] >= g.dims[a]) return -1;
    const std::int64_t lin = g.linear(i);
    if (!dense_.empty()) return dense_[std::size_t(lin)];
    const auto it = std::lower_bound(linear_.begin(), linear_.end(), lin);
    return it != linear_.end() && *it == lin ? int(it - linear_.begin()) : -1;
  }

 private:
  const CoverageProblem& pr_;
  std::vector<std::int64_t> linear_;  // (cells) ascending: cells are in grid order
  std::vector<int> dense_;
};

double wrapInto(double a, double center) {
  a = center + std::remainder(a - center, 360.0);
  return a <= center - 180 ? a + 360 : a;
}

// Does needle `center` (cell centre: deg, deg, mm), executed with the sample's errors,
// hit from viewpoint v?
class HitTest {
 public:
  HitTest(const CoverageProblem& pr, const ExecutionError& e, const ExecutionGeometry& g)
      : pr_(pr), e_(e), g_(g), cells_(pr) {
    if (g.worldFromSleeve1 && int(g.worldFromSleeve1->size()) != pr.viewpoints)
      throw std::logic_error("needlesUnderError: one frame per candidate shape");
  }
  bool operator()(const Eigen::Vector3d& center, int v, const double* sample, int slot) const {
    const double* z = sample + 2 + 3 * slot;
    double alpha = center.x() + e_.rotationZeroDeg * sample[0] + e_.alphaDeg * z[0];
    double beta = center.y();
    if (e_.wheelDeg != 0) {
      const double wheel = e_.wheelDeg * z[1];
      beta = g_.spec ? g_.spec->tipAngleForWheel(g_.spec->wheelAngleForTip(beta) + wheel)
                     : beta + wheel;
    }
    double d = std::max(0.0, center.z() + e_.needleMm * z[2]);  // not behind the outlet
    const double depth = e_.depthMm * sample[1];
    if (depth != 0 && g_.worldFromSleeve1 && g_.tip) {
      // The tip `depth` further along its own axis: where that needle ends, as parameters
      // of the planned frame (scans and cells live there).
      const Eigen::Isometry3d& f = (*g_.worldFromSleeve1)[v];
      const Eigen::Isometry3d moved = f * Eigen::Translation3d(0, 0, depth);
      const Eigen::Vector3d tipPoint =
          needleTip(*g_.tip, moved, {alpha + g_.alphaZeroDeg, beta, d});
      const auto n = tipAlignment(*g_.tip, f, tipPoint);
      if (!n) return false;
      alpha = n->alphaDeg - g_.alphaZeroDeg, beta = n->betaDeg, d = n->dMm;
    }
    alpha = wrapInto(alpha, g_.alphaWindowCenterDeg);
    const int c = cells_.find({alpha, beta, d});
    return c >= 0 && (pr_.set(c)[v / 64] >> (v % 64) & 1);
  }

 private:
  const CoverageProblem& pr_;
  const ExecutionError& e_;
  const ExecutionGeometry& g_;
  CellLookup cells_;
};

}  // namespace

ExecutionError ExecutionError::scaled(double f) const {
  ExecutionError e = *this;
  e.rotationZeroDeg *= f, e.alphaDeg *= f, e.wheelDeg *= f, e.needleMm *= f, e.depthMm *= f;
  return e;
}

ExecutionError experiment36Average() {
  return fromRanges(6, 4, 4, "average");
}
ExecutionError experiment36Worst() {
  return fromRanges(7, 6, 7, "worst");
}

std::string describeExecutionError(const ExecutionError& e) {
  if (e.zero()) return "No execution error assumed: every setting exactly as printed.";
  char b[600];
  std::snprintf(b, sizeof b,
                "Execution error assumed (1 SD, normal): rotation zero %.1f°, shaft rotation "
                "%.1f°, bending wheel %.1f°, needle length %.1f mm, insertion depth %.1f mm",
                e.rotationZeroDeg, e.alphaDeg, e.wheelDeg, e.needleMm, e.depthMm);
  return std::string(b) + (e.source.empty() ? "" : " (" + e.source + ")") + ".";
}

NeedlesUnderError needlesUnderError(const CoverageProblem& pr, const std::vector<int>& cells,
                                    const ExecutionError& e, const ExecutionGeometry& g,
                                    int threads) {
  NeedlesUnderError out;
  const int P = pr.viewpoints, K = int(cells.size());
  if (P == 0) return out;
  const Draws draws = drawErrors(P, K, e, threads);
  const HitTest hits(pr, e, g);
  std::vector<Eigen::Vector3d> centers;
  for (int c : cells) centers.push_back(pr.center(c));
  // Per viewpoint: (K) first hits, (K) own hits.
  std::vector<std::vector<int>> first(P, std::vector<int>(K, 0)), own = first;
  parallelTasks(P, threads, [&](int v, int) {
    for (int m = 0; m < draws.perViewpoint; ++m) {
      const double* sample = draws.at(v * draws.perViewpoint + m);
      bool any = false;
      for (int j = 0; j < K; ++j) {
        if (!hits(centers[j], v, sample, j)) continue;
        ++own[v][j];
        if (!any) ++first[v][j], any = true;
      }
    }
  });
  out.samples = draws.samples;
  double cumulative = 0;
  for (int j = 0; j < K; ++j) {
    std::int64_t f = 0, o = 0;
    for (int v = 0; v < P; ++v) f += first[v][j], o += own[v][j];
    out.probability.push_back(double(f) / draws.samples);
    cumulative += out.probability.back();
    out.cumulative.push_back(cumulative);
    out.alone.push_back(double(o) / draws.samples);
  }
  return out;
}

std::vector<int> expectedKCoverage(const CoverageProblem& pr, int k, double goal,
                                   const ExecutionError& e, const ExecutionGeometry& g,
                                   int threads) {
  std::vector<int> chosen;
  const int P = pr.viewpoints;
  if (P == 0 || pr.cells() == 0 || k <= 0) return chosen;
  // Candidates: the cells of largest |V_i| (a cell's expected hits cannot exceed what its
  // neighbourhood covers; the far tail never wins), in grid order for the tie rule.
  std::vector<int> cand(pr.cells());
  std::iota(cand.begin(), cand.end(), 0);
  std::stable_sort(cand.begin(), cand.end(),
                   [&](int a, int b) { return pr.count[a] > pr.count[b]; });
  if (int(cand.size()) > kExpectedCandidates) cand.resize(kExpectedCandidates);
  std::sort(cand.begin(), cand.end());
  const Draws draws = drawErrors(P, k, e, threads);
  const HitTest hits(pr, e, g);
  std::vector<char> hit(draws.samples, 0);
  int covered = 0;
  const int target = int(std::ceil(goal * draws.samples - 1e-9));
  for (int j = 0; j < k && covered < target; ++j) {
    std::vector<int> gain(cand.size(), 0);
    parallelTasks(int(cand.size()), threads, [&](int i, int) {
      if (std::find(chosen.begin(), chosen.end(), cand[i]) != chosen.end()) return;  // once each
      const Eigen::Vector3d c = pr.center(cand[i]);
      int n = 0;
      for (int s = 0; s < draws.samples; ++s)
        if (!hit[s] && hits(c, s / draws.perViewpoint, draws.at(s), j)) ++n;
      gain[i] = n;
    });
    const int best = int(std::max_element(gain.begin(), gain.end()) - gain.begin());
    if (gain[best] == 0) break;
    chosen.push_back(cand[best]);
    const Eigen::Vector3d c = pr.center(cand[best]);
    for (int s = 0; s < draws.samples; ++s)
      if (!hit[s] && hits(c, s / draws.perViewpoint, draws.at(s), j)) hit[s] = 1, ++covered;
  }
  return chosen;
}

}  // namespace endoguide
