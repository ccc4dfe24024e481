#pragma once
// createFST (Alg. 1.3): depth-first enumeration of the filtered spatial tree
// over a window of links, with the filters inside the recursion and
// branch-and-bound on energy: a branch whose energy exceeds the p-th best
// complete shape so far is closed (the energy filter, Alg. 1.6, Eq. 1.4).
// The tree itself is not stored: the result is the p lowest-energy paths
// (the workspace), kept as joint choices. Frames live in arrays indexed by
// depth, so the recursion allocates nothing.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "model/instrument/bounding_tube.h"
#include "model/instrument/energy.h"
#include "model/instrument/geometry_filter.h"
#include "model/instrument/joint_table.h"
#include "model/instrument/link_layout.h"

namespace endoguide {

// The chain so far: the last link's orientation and top, energy, torsion.
struct ChainFrame {
  Eigen::Matrix3d rotation =
      Eigen::Matrix3d::Identity();                // worldFromLink rotation of the last link
  Eigen::Vector3d top = Eigen::Vector3d::Zero();  // top of the last link (next link's base), mm
  TorsionState torsion;                           // for the next joint's tau
  double energy = 0;                              // accumulated deformation energy
};

// The joint positions offered per joint table (the joint filter, Alg. 1.5):
// table 0 for shaft joints, 1 for the bending section's in active bending.
struct FstJoints {
  const JointTable* table[2] = {nullptr, nullptr};
  std::vector<JointChoice> choices[2];  // ordered by increasing kappa^2
};

struct FstProblem {
  const LinkLayout* layout = nullptr;
  int first = 0, count = 0;  // links [first, first + count) of the layout
  const FstJoints* joints = nullptr;
  GeometryFilter geometry;
  const BoundingTube* tube = nullptr;  // optional region of interest
  bool tubeAtLastTop = false;          // also test the last link's top against the tube
  double alpha = 1, beta = 1;          // material constants
  int selectivity = 1;                 // p
  long budget = 0;                     // max recursive calls of this run
  // Bound a branch by its energy plus the least bend still needed: when the
  // all-straight continuation fails a filter, every completion bends at
  // least once more. Exact (the same p shapes as without it).
  bool bendBound = true;
  // An energy at or below which p leaves are expected (p = 1: the previous
  // segment's tentacle continued). The search starts with it as its limit,
  // so the bend bound closes branches before the first leaf is found, and
  // reruns without it if fewer than p leaves turn up: exact either way.
  double hint = INFINITY;
  // Leaves above this energy are not wanted (at p = 1: the best tentacle
  // another tree of the (u, v)-approximation already found, which wins over
  // any leaf above it): branches above it are closed, with no rerun. A leaf
  // at the ceiling is still found (an earlier tree wins a tie). Exact for
  // the driver's result: see segmentStep in fst_approx.cc.
  double ceiling = INFINITY;
  // Geometry filter answers are remembered per thread under this id (0:
  // none): one id per `geometry` (SDF and spacing; links and depths may
  // change, keys hold each link's inputs), never reused. A remembered answer
  // is the one the filter gives for the same bits of base, axes, length, radius.
  std::uint64_t memo = 0;
};

// A fresh FstProblem::memo id (thread-safe, never 0, never repeated).
std::uint64_t newFilterMemoId();

// Attaches link `link` of the layout to `from` through joint choice c, with
// no filter (replaying a path).
ChainFrame attachLink(const ChainFrame& from, const FstProblem& problem, int link, JointChoice c);

// One reusable search (one per thread): run() enumerates, then the results
// are read back, lowest energy first. (Iterative deepening on an energy
// limit was tried and measured 1.5-4x more recursive calls than this plain
// depth-first branch-and-bound with tie pruning, and again in session 4 on
// the M-path: 1.06 M -> 1.23 M calls at u 8 v 1; only a hint is used.)
class FstSearch {
 public:
  void run(const FstProblem& problem, const ChainFrame& start);

  int found() const { return found_; }
  double energy(int i) const { return bestEnergy_[order_[i]]; }
  const JointChoice* path(int i) const {
    return bestPath_.data() + std::size_t(order_[i]) * count_;
  }
  long calls() const { return calls_; }
  bool exceeded() const { return exceeded_; }

 private:
  bool recurse(int r);
  // The geometry filter for link `link` from `top` with frame `rotation`
  // (its axis z = rotation.col(2)), remembered under problem_->memo.
  bool fits(int link, const Eigen::Vector3d& top, const Eigen::Matrix3d& rotation) const;
  void offer(double energy);
  // Does the all-straight continuation of frames_[r] fail a filter? Replays
  // recurse()'s arithmetic for choice 0, so it decides as recurse() would.
  // The chain it walks is kept: its answer depends only on the frame it
  // starts from, so a later call from a frame of that chain (bit for bit)
  // is answered from it (going straight, recurse() asks again one link on).
  bool straightFails(int r);
  // Is link r's frame (top, rotation before it) on the kept chain, bit for bit?
  bool onStraightChain(int r, const Eigen::Matrix3d& rotation, const Eigen::Vector3d& top) const;
  // A branch whose energy reaches the p-th best leaf's cannot produce a
  // better leaf (energies only grow): closed. Until p leaves are known the
  // iteration's limit applies.
  bool closed(double e) const {
    if (found_ < selectivity_) return e > limit_ && (cut_ = true);
    return e >= bestEnergy_[order_[found_ - 1]];
  }

  const FstProblem* problem_ = nullptr;
  int count_ = 0, selectivity_ = 1, found_ = 0;
  long calls_ = 0;
  bool exceeded_ = false;
  double limit_ = INFINITY;            // energy limit of the current pass (hint, then ceiling)
  mutable bool cut_ = false;           // a branch was closed by limit_ (not by the p-th best)
  double leastBend_ = 0;               // least alpha kappa^2 of a bent choice offered (0: none)
  long cap_ = 0;                       // calls allowed (the budget, or the first pass's)
  std::vector<ChainFrame> frames_;     // (count + 1) frames_[r]: chain after r links
  std::vector<JointChoice> path_;      // (count) choices of the current path
  std::vector<double> bestEnergy_;     // (p)
  std::vector<JointChoice> bestPath_;  // (p count)
  std::vector<int> order_;             // (p) slots sorted by energy
  // The straight chain of the last straightFails() that walked it: from link
  // chainFrom_ (-1: none yet this run), the frame before link q is
  // (chainRotation_[q], chainTop_[q]); links [chainFrom_, chainEnd_) passed
  // the geometry filter (and the tube at their bases); chainFails_ is the
  // answer for any link in (chainFrom_, chainEnd_) whose frame is the chain's.
  int chainFrom_ = -1, chainEnd_ = 0;
  bool chainFails_ = false;
  std::vector<Eigen::Matrix3d> chainRotation_;  // (count + 1)
  std::vector<Eigen::Vector3d> chainTop_;       // (count + 1)
};

}  // namespace endoguide
