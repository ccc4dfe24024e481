#include "model/instrument/fst_approx.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

#include "model/base/error.h"
#include "model/base/parallel_tasks.h"

namespace endoguide {

namespace {

struct Tentacle {
  double energy;                  // total, including the state's prefix
  std::vector<JointChoice> path;  // (count)
};

[[noreturn]] void budgetExceeded(long budget) {
  throw InfeasibleError("model.max_recursive_calls: the enumeration passed the budget of " +
                        std::to_string(budget) + " recursive calls");
}

std::vector<Tentacle> collect(const FstSearch& s, int count) {
  std::vector<Tentacle> out(s.found());
  for (int i = 0; i < s.found(); ++i) out[i] = {s.energy(i), {s.path(i), s.path(i) + count}};
  return out;
}

FstProblem problemFor(const FstSetup& setup, const FstJoints& joints, int first, int count,
                      int selectivity, long budget) {
  FstProblem pr;
  pr.layout = setup.layout;
  pr.first = first;
  pr.count = count;
  pr.joints = &joints;
  pr.geometry = setup.geometry;
  pr.tube = setup.tube;
  pr.tubeAtLastTop = first + count == setup.layout->links();
  pr.alpha = setup.alpha;
  pr.beta = setup.beta;
  pr.selectivity = selectivity;
  pr.budget = budget;
  pr.bendBound = setup.bendBound;
  pr.memo = setup.memo;
  return pr;
}

BeamState extend(const FstSetup& setup, const BeamState& s, const std::vector<JointChoice>& path,
                 int take) {
  BeamState out;
  out.path = s.path;
  out.frame = s.frame;
  const FstProblem pr = problemFor(setup, setup.full, 0, 0, 1, 0);
  for (int i = 0; i < take; ++i) {
    const int link = int(out.path.size());
    out.frame = attachLink(out.frame, pr, link, path[i]);
    out.path.push_back(path[i]);
  }
  return out;
}

// The tail's last links searched again, not replayed: the tail often ends
// at a wall the new links cannot pass (measured on the M-path, u 8 v 1:
// 0 -> 1.04 M calls, 2 -> 0.91 M, 4 and 8 no better).
constexpr int kHintRedoLinks = 2;

// The energy of the best tentacle of `count` links from `s` that starts
// with its tail but the last kHintRedoLinks (replayed unfiltered, then
// completed by a search): the hint for the tree the tail came from. INFINITY if there is none; adds
// the completion's recursive calls to `calls`.
double tailHint(const FstSetup& setup, const FstJoints& joints, const BeamState& s, int count,
                long budget, FstSearch& search, long& calls) {
  const int first = int(s.path.size());
  const int replay = std::max(0, std::min(count, int(s.tail.size())) - kHintRedoLinks);
  FstProblem pr = problemFor(setup, joints, first, 0, 1, budget);
  ChainFrame f = s.frame;
  for (int i = 0; i < replay; ++i) f = attachLink(f, pr, first + i, s.tail[i]);
  if (replay == count) return f.energy;
  pr = problemFor(setup, joints, first + replay, count - replay, 1, budget);
  search.run(pr, f);
  calls += search.calls();
  return search.found() > 0 && !search.exceeded() ? search.energy(0) : INFINITY;
}

// One segment step: tentacles of `count` links from every beam state, the
// best `selectivity` extensions by `take` links.
std::vector<BeamState> segmentStep(const FstSetup& setup, const std::vector<BeamState>& beam,
                                   int count, int take, int selectivity, long budget, long& calls) {
  const int trees = int(setup.trees.size()), tasks = int(beam.size()) * trees;
  std::vector<std::vector<Tentacle>> found(tasks);
  std::vector<long> taskCalls(tasks, 0);
  std::vector<char> taskExceeded(tasks, 0);
  const int first = int(beam.front().path.size());
  auto runTask = [&](int task, double ceiling) {
    thread_local FstSearch search, seed;
    const int b = task / trees, t = task % trees;
    FstProblem pr = problemFor(setup, setup.trees[t], first, count, selectivity, budget);
    pr.ceiling = ceiling;
    if (setup.bendBound && selectivity == 1 && beam[b].tree == t && !beam[b].tail.empty()) {
      // Relative slack for the replay's rounding; a hint too low only costs a rerun.
      pr.hint = tailHint(setup, setup.trees[t], beam[b], count, budget, seed, taskCalls[task]) *
                (1 + 1e-9);
    }
    search.run(pr, beam[b].frame);
    taskCalls[task] += search.calls();
    taskExceeded[task] = search.exceeded();
    found[task] = collect(search, count);
  };
  if (setup.bendBound && selectivity == 1 && trees > 1) {
    // Cross-tree ceiling (exact): at p = 1 a state keeps its one lowest
    // tentacle over all trees, the earlier tree on a tie (the stable sort
    // below). A leaf of tree t above the lowest energy E another tree found
    // can therefore never be kept, and a leaf at E is still found (the
    // ceiling closes only branches above it; energies only grow along a
    // branch, so a branch above E holds no leaf at or below E). Which leaf
    // of tree t is lowest, first found, does not change either: no branch
    // holding a leaf at or below the ceiling is closed (FstSearch's limit
    // argument). The trees run coarse (largest bends: fewest joints bent,
    // usually the cheapest) to fine, each under the lowest energy found so
    // far; the states of the beam in parallel.
    const int states = int(beam.size());
    std::vector<double> lowest(states, INFINITY);
    for (int t = trees - 1; t >= 0; --t) {
      parallelTasks(states, setup.threads, [&](int b, int) {
        const int task = b * trees + t;
        runTask(task, lowest[b]);
        if (!found[task].empty()) lowest[b] = std::min(lowest[b], found[task].front().energy);
      });
      if (std::any_of(taskExceeded.begin(), taskExceeded.end(), [](char c) { return c; })) break;
    }
  } else {
    parallelTasks(tasks, setup.threads, [&](int task, int) { runTask(task, INFINITY); });
  }
  const long stepCalls = std::accumulate(taskCalls.begin(), taskCalls.end(), 0L);
  calls += stepCalls;
  if (std::any_of(taskExceeded.begin(), taskExceeded.end(), [](char c) { return c; }) ||
      stepCalls > budget)
    throw InfeasibleError("");
  // Candidates: (rank energy, state, order), deduplicated per state by the
  // links they keep; deterministic order by index on ties.
  struct Candidate {
    double energy;
    int state, order, tree;
    const std::vector<JointChoice>* path;
  };
  std::vector<Candidate> candidates;
  for (int b = 0; b < int(beam.size()); ++b) {
    std::vector<Candidate> mine;
    for (int t = 0; t < trees; ++t)
      for (const Tentacle& e : found[b * trees + t])
        mine.push_back({e.energy, b, int(mine.size()), t, &e.path});
    std::stable_sort(mine.begin(), mine.end(),
                     [](const Candidate& x, const Candidate& y) { return x.energy < y.energy; });
    std::vector<const Candidate*> kept;
    for (const Candidate& c : mine) {
      bool duplicate = false;
      for (const Candidate* k : kept)
        duplicate =
            duplicate || std::equal(c.path->begin(), c.path->begin() + take, k->path->begin());
      if (!duplicate) kept.push_back(&c);
      if (int(kept.size()) == selectivity) break;
    }
    for (const Candidate* k : kept) candidates.push_back(*k);
  }
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const Candidate& x, const Candidate& y) { return x.energy < y.energy; });
  if (int(candidates.size()) > selectivity) candidates.resize(selectivity);
  std::vector<BeamState> next;
  for (const Candidate& c : candidates) {
    next.push_back(extend(setup, beam[c.state], *c.path, take));
    next.back().tail.assign(c.path->begin() + take, c.path->end());
    next.back().tree = c.tree;
  }
  return next;
}

}  // namespace

int subInstrumentCount(int n, int nPrime, int k, int closure) {
  const int c = closure > 0 ? std::min(closure, nPrime) : nPrime;
  if (n <= c) return 1;
  return (n - c + k - 1) / k + 1;
}

int cacheableSegments(const LinkLayout& L, int nPrime, int k, int closure) {
  const int n = L.links(), m = subInstrumentCount(n, nPrime, k, closure);
  // h k + min(n', n - h k) = min(h k + n', n) grows with h: the cacheable
  // segments are a prefix.
  int h = 0;
  while (h < m - 1 && h * k + std::min(nPrime, n - h * k) <= L.fixedLinks) ++h;
  return h;
}

FstOutcome runExactFst(const FstSetup& setup, const ChainFrame& start, int selectivity,
                       long budget) {
  FstOutcome out;
  out.segments = 1;
  const int n = setup.layout->links();
  FstSearch search;
  const FstProblem pr = problemFor(setup, setup.full, 0, n, selectivity, budget);
  search.run(pr, start);
  BeamState root;
  root.frame = start;
  out.calls = search.calls();
  if (search.exceeded()) budgetExceeded(budget);
  for (int i = 0; i < search.found(); ++i)
    out.shapes.push_back(extend(setup, root, {search.path(i), search.path(i) + n}, n));
  return out;
}

FstOutcome runApproxFst(const FstSetup& setup, const ChainFrame& start, int nPrime, int k, int p,
                        int pLast, long budget, ApproxCache* cache, int closure) {
  FstOutcome out;
  const LinkLayout& L = *setup.layout;
  const int n = L.links(), m = subInstrumentCount(n, nPrime, k, closure);
  out.segments = m;
  std::vector<BeamState> beam(1);
  beam[0].frame = start;
  // Reuse the cached segments whose tentacles lie in the fixed shaft prefix.
  auto tentacle = [&](int h) { return std::min(nPrime, n - h * k); };
  const int cacheableCount = cacheableSegments(L, nPrime, k, closure);
  auto cacheable = [&](int h) { return h < cacheableCount; };
  int h = 0;
  if (cache) {
    while (h < int(cache->beams.size()) && cacheable(h)) ++h;
    if (h > 0) beam = cache->beams[h - 1];
    for (int r = 0; r < h; ++r) {  // the reused segments' tentacles, from their beams
      const BeamState& b = cache->beams[r].front();
      out.tentaclePaths.push_back(b.path);
      out.tentaclePaths.back().insert(out.tentaclePaths.back().end(), b.tail.begin(), b.tail.end());
      out.tentacleFirst.push_back(r * k);
    }
    cache->beams.resize(h);
    cache->calls.resize(h);
    out.reusedSegments = h;
  }
  for (; h < m; ++h) {
    const bool last = h == m - 1;
    const int count = tentacle(h);
    const long before = out.calls;
    try {
      beam = segmentStep(setup, beam, count, last ? count : k, last ? pLast : p, budget - out.calls,
                         out.calls);
    } catch (const InfeasibleError&) {
      budgetExceeded(budget);
    }
    if (beam.empty()) return out;  // stuck
    out.tentaclePaths.push_back(beam.front().path);
    out.tentaclePaths.back().insert(out.tentaclePaths.back().end(), beam.front().tail.begin(),
                                    beam.front().tail.end());
    out.tentacleFirst.push_back(h * k);
    if (cache && cacheable(h) && int(cache->beams.size()) == h) {
      cache->beams.push_back(beam);
      cache->calls.push_back(out.calls - before);
    }
  }
  out.shapes = std::move(beam);
  return out;
}

}  // namespace endoguide
