#pragma once
// Maximum k-coverage and set cover over the cells of N^Delta (Section 2.2.3-2.3):
// pick cells (needles) whose viewpoint sets V_i cover as many of the |P|
// candidate positions as possible.
#include <cstdint>
#include <vector>

#include "planning/needle_grid.h"

namespace endoguide {

struct CoverageSolution {
  std::vector<int> cells;   // chosen cells, in the order picked
  std::vector<int> gained;  // (cells) viewpoints newly covered by each pick (|V_i| after removal)
  int covered = 0;          // viewpoints covered by all picks
  bool optimal = true;      // false if an exact search stopped at its node budget
  std::int64_t nodes = 0;   // search nodes visited (exact searches)
};

// Algorithm 2.1 kCP_Greedy: k times the first cell (grid order) of largest
// remaining |V_i|; stops early when no viewpoint is left to cover.
// Needle n's probability is gained[n] / |P|.
CoverageSolution greedyKCoverage(const CoverageProblem& problem, int k);

// The same, stopping as soon as at least `target` viewpoints are covered.
CoverageSolution greedyUntil(const CoverageProblem& problem, int k, int target);

// The exact maximum k-coverage, by branch and bound over the cells not
// dominated by another cell (a subset of another V_j never helps), started
// from the greedy solution. `budget` bounds the work (candidate gains
// evaluated, each O(|P| / 64); 1e8 take about 2 s here): when it runs out the
// best solution so far is returned with optimal = false.
CoverageSolution exactKCoverage(const CoverageProblem& problem, int k,
                                std::int64_t budget = 100'000'000);

// The smallest set of cells covering at least `target` viewpoints: greedy
// for an upper bound m, then exact searches for m - 1, m - 2, ... cells
// until none reaches the target (optimal) or the budget runs out (optimal =
// false: the greedy's or the last improved count). Throws
// std::invalid_argument if `target` exceeds what all cells cover.
CoverageSolution minimumSetCover(const CoverageProblem& problem, int target,
                                 std::int64_t budget = 100'000'000);

// Viewpoints covered by the union of all cells (the best any strategy can do).
int coverableViewpoints(const CoverageProblem& problem);

}  // namespace endoguide
