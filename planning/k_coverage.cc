#include "planning/k_coverage.h"

#include <algorithm>
#include <bit>
#include <numeric>
#include <stdexcept>

namespace endoguide {

namespace {

using Word = std::uint64_t;

int gainOf(const Word* set, const Word* covered, int words) {
  int n = 0;
  for (int w = 0; w < words; ++w) n += std::popcount(set[w] & ~covered[w]);
  return n;
}

bool subsetOf(const Word* a, const Word* b, int words) {
  for (int w = 0; w < words; ++w)
    if (a[w] & ~b[w]) return false;
  return true;
}

void unite(Word* into, const Word* set, int words) {
  for (int w = 0; w < words; ++w) into[w] |= set[w];
}

// Cells not dominated by another (V_c a subset of V_j); of equal sets the
// first in grid order stays. Largest |V_i| first.
std::vector<int> undominatedCells(const CoverageProblem& pr) {
  std::vector<int> order(pr.cells());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return pr.count[a] > pr.count[b]; });
  std::vector<int> kept;
  for (int c : order) {
    if (pr.count[c] == 0) break;
    bool dominated = false;
    for (int j : kept)
      if (subsetOf(pr.set(c), pr.set(j), pr.words)) {
        dominated = true;
        break;
      }
    if (!dominated) kept.push_back(c);
  }
  return kept;
}

// Branch and bound over subsets of at most k cells. A node orders its
// candidates by marginal gain; child idx takes candidate idx and may use
// only candidates after it. Bound: covered + the r largest gains from idx
// on (gains only shrink as cells are added: coverage is submodular).
class Search {
 public:
  Search(const CoverageProblem& pr, int k, std::int64_t maxWork, int stopAt)
      : pr_(pr),
        k_(k),
        maxWork_(maxWork),
        stopAt_(stopAt),
        covered_(std::size_t(k + 1) * pr.words, 0),
        picks_(k) {}

  void run(const std::vector<int>& candidates, int lowerBound) {
    best_.covered = lowerBound;
    node(0, candidates, 0);
  }
  CoverageSolution& best() { return best_; }

 private:
  struct Candidate {
    int cell, gain;
  };

  void node(int depth, const std::vector<int>& candidates, int coveredCount) {
    ++nodes_;
    work_ += std::int64_t(candidates.size());
    if (work_ > maxWork_) {
      budgetHit_ = true;
      return;
    }
    const Word* covered = covered_.data() + std::size_t(depth) * pr_.words;
    std::vector<Candidate> list;
    list.reserve(candidates.size());
    for (int c : candidates) {
      const int g = gainOf(pr_.set(c), covered, pr_.words);
      if (g > 0) list.push_back({c, g});
    }
    std::stable_sort(list.begin(), list.end(),
                     [](const Candidate& a, const Candidate& b) { return a.gain > b.gain; });
    const int r = k_ - depth;
    std::vector<int> rest;
    for (std::size_t idx = 0; idx < list.size(); ++idx) {
      int bound = coveredCount;
      for (std::size_t j = idx; j < list.size() && j < idx + r; ++j) bound += list[j].gain;
      if (bound <= best_.covered || done()) return;
      picks_[depth] = list[idx].cell;
      const int now = coveredCount + list[idx].gain;
      if (now > best_.covered) record(depth + 1, now);
      if (r == 1 || done()) continue;  // r == 1: the first (largest gain) was the best
      Word* next = covered_.data() + std::size_t(depth + 1) * pr_.words;
      std::copy(covered, covered + pr_.words, next);
      unite(next, pr_.set(list[idx].cell), pr_.words);
      rest.clear();
      for (std::size_t j = idx + 1; j < list.size(); ++j) rest.push_back(list[j].cell);
      node(depth + 1, rest, now);
    }
  }

  void record(int n, int covered) {
    best_.cells.assign(picks_.begin(), picks_.begin() + n);
    best_.covered = covered;
  }
  bool done() const { return budgetHit_ || best_.covered >= stopAt_; }

 public:
  std::int64_t nodes_ = 0, work_ = 0;  // nodes visited; candidate gains evaluated
  bool budgetHit_ = false;

 private:
  const CoverageProblem& pr_;
  int k_;
  std::int64_t maxWork_;
  int stopAt_;
  std::vector<Word> covered_;  // ((k + 1) * words) covered set per depth
  std::vector<int> picks_;     // (k) cells on the current path
  CoverageSolution best_;
};

// Orders the picks by decreasing marginal gain (the order a bronchoscopist
// executes them, Section 2.2.4) and fills gained / covered.
void finishSolution(const CoverageProblem& pr, CoverageSolution& s) {
  std::vector<Word> covered(pr.words, 0);
  std::vector<int> left = s.cells, ordered;
  s.gained.clear();
  s.covered = 0;
  while (!left.empty()) {
    std::size_t bestIdx = 0;
    int bestGain = -1;
    for (std::size_t i = 0; i < left.size(); ++i) {
      const int g = gainOf(pr.set(left[i]), covered.data(), pr.words);
      if (g > bestGain || (g == bestGain && left[i] < left[bestIdx])) bestGain = g, bestIdx = i;
    }
    ordered.push_back(left[bestIdx]);
    s.gained.push_back(bestGain);
    s.covered += bestGain;
    unite(covered.data(), pr.set(left[bestIdx]), pr.words);
    left.erase(left.begin() + bestIdx);
  }
  s.cells = ordered;
}

}  // namespace

CoverageSolution greedyUntil(const CoverageProblem& pr, int k, int target) {
  if (k <= 0) throw std::invalid_argument("k-coverage: k must be > 0");
  CoverageSolution s;
  std::vector<Word> covered(pr.words, 0);
  for (int n = 0; n < k && s.covered < target; ++n) {
    int best = -1, bestGain = 0;
    for (int c = 0; c < pr.cells(); ++c) {
      if (pr.count[c] <= bestGain) continue;  // cannot beat the best so far
      const int g = gainOf(pr.set(c), covered.data(), pr.words);
      if (g > bestGain) bestGain = g, best = c;
    }
    if (best < 0) break;  // a = 0: every coverable viewpoint is covered
    s.cells.push_back(best);
    s.gained.push_back(bestGain);
    s.covered += bestGain;
    unite(covered.data(), pr.set(best), pr.words);
  }
  return s;
}

CoverageSolution greedyKCoverage(const CoverageProblem& pr, int k) {
  return greedyUntil(pr, k, pr.viewpoints + 1);
}

CoverageSolution exactKCoverage(const CoverageProblem& pr, int k, std::int64_t budget) {
  CoverageSolution greedy = greedyKCoverage(pr, k);
  const int all = coverableViewpoints(pr);
  if (greedy.covered >= all) return greedy;  // nothing can beat covering everything
  Search search(pr, k, budget, all);
  search.run(undominatedCells(pr), greedy.covered);
  CoverageSolution s = search.best().cells.empty() ? greedy : search.best();
  finishSolution(pr, s);
  s.optimal = !search.budgetHit_;
  s.nodes = search.nodes_;
  return s;
}

CoverageSolution minimumSetCover(const CoverageProblem& pr, int target, std::int64_t budget) {
  if (target > coverableViewpoints(pr))
    throw std::invalid_argument("set cover: the target exceeds the coverable viewpoints");
  if (target <= 0) return CoverageSolution{};
  CoverageSolution best = greedyUntil(pr, std::max(1, pr.cells()), target);
  const std::vector<int> candidates = undominatedCells(pr);
  best.optimal = true;
  std::int64_t work = 0;
  for (int m = int(best.cells.size()) - 1; m >= 1; --m) {
    Search search(pr, m, budget - work, target);
    search.run(candidates, target - 1);
    best.nodes += search.nodes_;
    work += search.work_;
    if (search.best().cells.empty()) {  // no m cells reach the target
      best.optimal = !search.budgetHit_;
      break;
    }
    const std::int64_t nodes = best.nodes;
    best = search.best();
    best.nodes = nodes;
    best.optimal = true;
    finishSolution(pr, best);
  }
  return best;
}

int coverableViewpoints(const CoverageProblem& pr) {
  std::vector<Word> all(pr.words, 0);
  for (int c = 0; c < pr.cells(); ++c) unite(all.data(), pr.set(c), pr.words);
  int n = 0;
  for (Word w : all) n += std::popcount(w);
  return n;
}

}  // namespace endoguide
