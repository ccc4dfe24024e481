#pragma once
// Execution error (Experiment 3.6): the operator sets the rotation zero,
// the shaft rotation alpha, the bending wheel, the needle length d and the
// insertion depth l only so well. Each needle's hit probability under that
// error, by Monte Carlo over the candidate shapes P, beside Algorithm 2.1's
// |V_i| / |P|; and an error-aware needle choice that maximises the expected
// coverage under the error (needles.objective "expected").
//
// A needle "hits" from candidate p, as in Chapter 2, when the parameters
// actually executed fall into a cell of N^Delta whose V_i holds p. At zero
// error that is Algorithm 2.1's count exactly.
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "model/instrument/endoscope_spec.h"
#include "model/instrument/tip_alignment.h"
#include "planning/needle_grid.h"

namespace endoguide {

// Zero-mean normal errors, one standard deviation per parameter. The
// defaults (experiment36Average) and their sources: execution_error.cc.
struct ExecutionError {
  double rotationZeroDeg = 0;  // registration's rotation zero, deg; one draw per procedure
  double alphaDeg = 0;         // setting the shaft rotation, deg; one draw per needle
  double wheelDeg = 0;         // setting the bending wheel, deg (-> beta by the calibration table)
  double needleMm = 0;         // setting the needle length d, mm; per needle
  double depthMm = 0;          // the stopper's insertion depth l, mm; one draw per procedure
  int samples = 0;             // Monte Carlo samples (0: kSamplesForHalfPercent)
  std::uint64_t seed = 1;      // sampling seed
  std::string source;          // where the figures come from, in words

  bool zero() const {
    return rotationZeroDeg == 0 && alphaDeg == 0 && wheelDeg == 0 && needleMm == 0 && depthMm == 0;
  }
  ExecutionError scaled(double f) const;  // every standard deviation times f
};

// n >= 1.96^2 * 0.25 / 0.005^2: +-0.5 % at 95 % for any probability.
constexpr int kSamplesForHalfPercent = 38416;

// Experiment 3.6's average ranges (6 deg, 4 deg, 4 mm) as standard deviations.
ExecutionError experiment36Average();
// Its worst ranges (7 deg, 6 deg, 7 mm).
ExecutionError experiment36Worst();
// The error in the bronchoscopist's words, one sentence.
std::string describeExecutionError(const ExecutionError& e);

// What the insertion-depth error needs: each candidate's first-sleeve
// frame (the scope tip goes `depth` further along its own axis) and how
// the scans measure alpha. Without frames the depth error is ignored.
struct ExecutionGeometry {
  const TipGeometry* tip = nullptr;
  const std::vector<Eigen::Isometry3d>* worldFromSleeve1 = nullptr;  // (|P|)
  const EndoscopeSpec* spec = nullptr;  // wheel calibration (nullptr: wheel = beta)
  double alphaZeroDeg = 0;              // the scans' alpha = world alpha - this, deg
  double alphaWindowCenterDeg = 0;      // scans' alphas lie in (c - 180, c + 180], deg
};

struct NeedlesUnderError {
  int samples = 0;                  // Monte Carlo samples used (a multiple of |P|)
  std::vector<double> probability;  // (needles) hits this needle and no earlier one
  std::vector<double> cumulative;   // (needles) any needle so far hits
  std::vector<double> alone;        // (needles) this needle's own hit probability
};

// The needles `cells` (in the order executed) under the error. Samples
// are stratified: samples / |P| error draws per candidate shape, each
// from its own counter-seeded stream, so the result depends on neither
// the thread count nor the order of work. Rotation zero and depth are
// drawn once per sample and shared by its needles (one registration, one
// stopper setting); alpha, wheel and needle length once per needle.
NeedlesUnderError needlesUnderError(const CoverageProblem& problem, const std::vector<int>& cells,
                                    const ExecutionError& error, const ExecutionGeometry& geometry,
                                    int threads = 0);

// Greedy maximum expected k-coverage under the error: k times the cell
// that adds the most expected hits (ties: first in grid order), over the
// kExpectedCandidates cells of largest |V_i|; stops early at `goal`
// expected coverage (in (0, 1]) or when no cell adds anything.
constexpr int kExpectedCandidates = 160;
std::vector<int> expectedKCoverage(const CoverageProblem& problem, int k, double goal,
                                   const ExecutionError& error, const ExecutionGeometry& geometry,
                                   int threads = 0);

}  // namespace endoguide
