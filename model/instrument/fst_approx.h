#pragma once
// The two drivers over createFST (model/instrument/fst.h): the exact FST over the whole
// instrument, and create~FST (Alg. 1.2 / 1.9): the instrument pieced together
// from m = ceil((n - n') / k) + 1 sub-instruments ("tentacles") of n' links,
// keeping the first k links of each (Eq. 1.9-1.12), the last one the
// closure sub-instrument of n - k (m - 1) links; inside each, the (u, v)-
// approximation (Alg. 1.1) runs v trees whose joints bend by 0 or j theta
// only, spread over threads and reduced in tree order.
//
// Selectivity p generalizes the chain to a beam: each segment keeps the p
// best partial instruments (ranked by their best tentacle's total energy),
// the closure keeps pLast; p = 1 is Alg. 1.2 exactly, p = 1 with pLast = 7
// the "p for the last segment only" of Section 1.5.2.
#include <cstdint>
#include <vector>

#include "model/instrument/fst.h"

namespace endoguide {

// A (partial) instrument: its joint choices and the chain after them.
struct BeamState {
  std::vector<JointChoice> path;  // (links so far)
  ChainFrame frame;
  // The rest of the tentacle it was cut from (links past `path`) and that
  // tentacle's tree: the next segment's hint (FstProblem::hint).
  std::vector<JointChoice> tail;
  int tree = -1;
};

// Everything constant during one simulation.
struct FstSetup {
  const LinkLayout* layout = nullptr;
  FstJoints full;                // every joint position
  std::vector<FstJoints> trees;  // the (u, v)-approximation's trees (one = full if off)
  GeometryFilter geometry;
  const BoundingTube* tube = nullptr;
  double alpha = 1, beta = 1;
  int threads = 0;
  bool bendBound = true;   // FstProblem::bendBound; at p = 1 also FstProblem::hint from the tail
  std::uint64_t memo = 0;  // FstProblem::memo (0: none): one id per geometry (SDF and spacing)
};

// Segments of a previous, shorter insertion that lie in the fixed shaft
// prefix, reusable by a deeper one (Section 1.6).
struct ApproxCache {
  std::vector<std::vector<BeamState>> beams;  // beams[h]: the beam after segment h
  std::vector<long> calls;                    // recursive calls segment h took
};

struct FstOutcome {
  std::vector<BeamState> shapes;  // complete instruments, lowest energy first (empty: stuck)
  long calls = 0;                 // recursive calls made (reused segments cost none)
  int segments = 0;               // m
  int reusedSegments = 0;         // taken from the cache
  // ~FST's sub-instruments (Figures 1.24/1.27), one per segment h: the best
  // partial instrument after h with the tentacle it was cut from in full
  // (path so far + tail); the tentacle is links [first[h], path[h].size()).
  std::vector<std::vector<JointChoice>> tentaclePaths;
  std::vector<int> tentacleFirst;
};

// Throws InfeasibleError naming "max_recursive_calls" when `budget` is passed.
FstOutcome runExactFst(const FstSetup& setup, const ChainFrame& start, int selectivity,
                       long budget);
// `closure` (<= n') is the closure's longest length: segments of k links
// are taken from tentacles of min(n', links left) links while more than
// `closure` links are left (closure = n' is Eq. 1.9).
FstOutcome runApproxFst(const FstSetup& setup, const ChainFrame& start, int nPrime, int k, int p,
                        int pLast, long budget, ApproxCache* cache = nullptr, int closure = 0);

// Sub-instrument count m (Eq. 1.9 with the closure's length c; c = n' by default), at least 1.
int subInstrumentCount(int n, int nPrime, int k, int closure = 0);

// How many segments of ~FST at layout L an ApproxCache keeps: segments
// [0, count) are not the closure and their tentacles lie in the fixed shaft
// prefix (a deeper layout's count is at least this one's). runApproxFst
// reuses min(count, cached) segments and, unless stuck before, leaves the
// cache holding `count` (it changes the cache only if cached != count).
int cacheableSegments(const LinkLayout& L, int nPrime, int k, int closure = 0);

}  // namespace endoguide
