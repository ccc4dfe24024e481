#include "model/instrument/fst.h"

#include <algorithm>
#include <atomic>
#include <cstring>
#include <memory>

namespace endoguide {

ChainFrame attachLink(const ChainFrame& from, const FstProblem& pr, int link, JointChoice c) {
  const JointTable& t = *pr.joints->table[pr.layout->table[link]];
  ChainFrame f;
  f.rotation = from.rotation * t.rotation[c];
  const Eigen::Vector3d z = f.rotation.col(2);
  f.top = from.top + pr.layout->length[link] * z;
  f.torsion = from.torsion;
  f.energy = from.energy + pr.alpha * t.kappa2[c] +
             pr.beta * torsionSquared(from.rotation.col(2), z, c != 0, f.torsion);
  return f;
}

void FstSearch::run(const FstProblem& problem, const ChainFrame& start) {
  problem_ = &problem;
  count_ = problem.count;
  selectivity_ = std::max(1, problem.selectivity);
  found_ = 0;
  calls_ = 0;
  exceeded_ = false;
  // Grows only; the recursion below never allocates.
  if (int(frames_.size()) < count_ + 1) frames_.resize(count_ + 1);
  if (int(path_.size()) < count_) path_.resize(count_);
  if (int(chainTop_.size()) < count_ + 1) {
    chainTop_.resize(count_ + 1);
    chainRotation_.resize(count_ + 1);
  }
  chainFrom_ = -1;
  bestEnergy_.resize(selectivity_);
  order_.resize(selectivity_);
  bestPath_.resize(std::size_t(selectivity_) * count_);
  if (count_ <= 0) return;
  frames_[0] = start;
  leastBend_ = INFINITY;
  for (int t = 0; t < 2; ++t)
    if (problem.joints->table[t])
      for (const JointChoice c : problem.joints->choices[t])
        if (c != 0)
          leastBend_ = std::min(leastBend_, problem.alpha * problem.joints->table[t]->kappa2[c]);
  if (!problem.bendBound || !(leastBend_ > 0) || leastBend_ == INFINITY) leastBend_ = 0;
  cap_ = problem.budget;
  limit_ = std::min(problem.hint, problem.ceiling);
  cut_ = false;
  recurse(0);
  // The hint was too low: again with only the ceiling (none by default).
  if (!exceeded_ && found_ < selectivity_ && cut_ && problem.hint < problem.ceiling) {
    found_ = 0;
    limit_ = problem.ceiling;
    recurse(0);
  }
}

void FstSearch::offer(double energy) {
  int slot;
  if (found_ < selectivity_) {
    slot = found_++;
  } else {
    if (!(energy < bestEnergy_[order_[found_ - 1]])) return;  // first found wins ties
    slot = order_[found_ - 1];
  }
  bestEnergy_[slot] = energy;
  std::memcpy(bestPath_.data() + std::size_t(slot) * count_, path_.data(),
              sizeof(JointChoice) * count_);
  // Insertion into the sorted order (stable: equal energies keep discovery order).
  int i = found_ - 1;
  while (i > 0 && bestEnergy_[order_[i - 1]] > energy) {
    order_[i] = order_[i - 1];
    --i;
  }
  order_[i] = slot;
}

namespace {

template <class M>
bool sameBits(const M& a, const M& b) {
  return std::memcmp(a.data(), b.data(), sizeof(typename M::Scalar) * a.size()) == 0;
}

}  // namespace

std::uint64_t newFilterMemoId() {
  static std::atomic<std::uint64_t> last{0};
  return ++last;
}

namespace {

// Remembered geometry filter answers of one thread: direct-mapped slots keyed
// by the filter's inputs, bit for bit, and the memo id (a slot of another id
// is empty). A depth of the continuous insertion asks ~300 distinct links, a
// quarter of its filter calls again (the v trees' straight links, the hint's
// seed search, a rerun without the hint).
class FilterMemo {
 public:
  // The slot for a key of N doubles: its answer if remembered (`known`), else where to store it.
  template <int N>
  struct Slot {
    std::uint64_t id = 0;
    double key[N];
    bool inside = false;
  };
  template <int N>
  static Slot<N>& find(Slot<N>* slots, std::uint64_t id, const double (&key)[N], bool& known) {
    std::uint64_t h = id, b;
    for (int i = 0; i < N; ++i) {
      std::memcpy(&b, &key[i], sizeof b);
      h = (h ^ b) * 0x9E3779B97F4A7C15ull;
    }
    Slot<N>& s = slots[(h >> 40) & (kSlots - 1)];
    known = s.id == id && std::memcmp(s.key, key, sizeof key) == 0;
    return s;
  }
  static constexpr int kSlots = 1024;
  Slot<8> shaft[kSlots];  // base, axis, length, radius
  Slot<14> tip[kSlots];   // base, frame (the flat face needs x and y), length, radius
};

FilterMemo& threadMemo() {
  thread_local std::unique_ptr<FilterMemo> memo = std::make_unique<FilterMemo>();
  return *memo;
}

template <int N, class Test>
bool remembered(FilterMemo::Slot<N>* slots, std::uint64_t id, const double (&key)[N],
                const Test& test) {
  bool known;
  FilterMemo::Slot<N>& s = FilterMemo::find(slots, id, key, known);
  if (known) return s.inside;
  s.inside = test();
  s.id = id;
  std::memcpy(s.key, key, sizeof key);
  return s.inside;
}

}  // namespace

bool FstSearch::fits(int link, const Eigen::Vector3d& top, const Eigen::Matrix3d& rotation) const {
  const FstProblem& pr = *problem_;
  const LinkLayout& L = *pr.layout;
  const double length = L.length[link], radius = L.radius[link];
  if (link + 1 == L.links()) {  // the distal link ends in a flat face (Def. 1.4.7)
    auto test = [&] { return pr.geometry.insideFlatEnd(top, rotation, length, radius); };
    if (pr.memo == 0) return test();
    const double* R = rotation.data();
    const double key[14] = {top[0], top[1], top[2], R[0], R[1], R[2],   R[3],
                            R[4],   R[5],   R[6],   R[7], R[8], length, radius};
    return remembered(threadMemo().tip, pr.memo, key, test);
  }
  const Eigen::Vector3d z = rotation.col(2);
  auto test = [&] { return pr.geometry.inside(top, z, length, radius); };
  if (pr.memo == 0) return test();
  const double key[8] = {top[0], top[1], top[2], z[0], z[1], z[2], length, radius};
  return remembered(threadMemo().shaft, pr.memo, key, test);
}

bool FstSearch::onStraightChain(int r, const Eigen::Matrix3d& rotation,
                                const Eigen::Vector3d& top) const {
  return chainFrom_ >= 0 && r >= chainFrom_ && r < chainEnd_ && sameBits(top, chainTop_[r]) &&
         sameBits(rotation, chainRotation_[r]);
}

bool FstSearch::straightFails(int r) {
  // From a frame of the kept chain the walk would repeat the chain's from
  // there on: the same links, the same filters, the same first failure (a
  // failure at link chainEnd_ > r, tube or lumen, is checked there again).
  if (onStraightChain(r, frames_[r].rotation, frames_[r].top)) return chainFails_;
  const FstProblem& pr = *problem_;
  const LinkLayout& L = *pr.layout;
  Eigen::Matrix3d rotation = frames_[r].rotation, next;
  Eigen::Vector3d top = frames_[r].top;
  chainFrom_ = r;
  chainFails_ = true;
  for (int q = r; q < count_; ++q) {
    chainEnd_ = q;  // until link q passes
    chainRotation_[q] = rotation;
    chainTop_[q] = top;
    const int link = pr.first + q;
    if (q > r && pr.tube && !pr.tube->contains(top)) return true;
    const JointTable& t = *pr.joints->table[L.table[link]];
    next.noalias() = rotation * t.rotation[0];
    const Eigen::Vector3d z = next.col(2);
    if (!fits(link, top, next)) return true;
    top = top + L.length[link] * z;
    rotation = next;
  }
  chainEnd_ = count_;
  chainRotation_[count_] = rotation;
  chainTop_[count_] = top;
  chainFails_ = pr.tubeAtLastTop && pr.tube && !pr.tube->contains(top);
  return chainFails_;
}

bool FstSearch::recurse(int r) {
  if (++calls_ > cap_) {
    exceeded_ = true;
    return false;
  }
  const FstProblem& pr = *problem_;
  const int link = pr.first + r;
  const ChainFrame& f = frames_[r];
  // Bounding tube filter on the link's origin (Alg. 1.7): the same for all sons.
  if (pr.tube && !pr.tube->contains(f.top)) return false;
  // Every leaf below bends once more if going straight fails: then its energy
  // is at least f.energy + leastBend_ (sums of non-negative terms round
  // monotonically, so the float comparison is safe).
  if (leastBend_ > 0 && closed(f.energy + leastBend_) && straightFails(r)) return false;
  const LinkLayout& L = *pr.layout;
  const int tableIndex = L.table[link];
  const JointTable& t = *pr.joints->table[tableIndex];
  const std::vector<JointChoice>& choices = pr.joints->choices[tableIndex];
  const double length = L.length[link];
  const Eigen::Vector3d z0 = f.rotation.col(2);
  const bool last = r + 1 == count_;
  bool attached = false;
  for (const JointChoice c : choices) {
    const double bent = f.energy + pr.alpha * t.kappa2[c];
    if (closed(bent)) break;  // choices come by increasing kappa^2: the rest are worse
    ChainFrame& g = frames_[r + 1];
    g.rotation.noalias() = f.rotation * t.rotation[c];
    const Eigen::Vector3d z = g.rotation.col(2);
    g.torsion = f.torsion;
    g.energy = bent + pr.beta * torsionSquared(z0, z, c != 0, g.torsion);
    if (closed(g.energy)) continue;  // energy filter (Alg. 1.6)
    // The straight link from a frame of the kept chain, with the chain's
    // rotation bit for bit, passed there: the same test, not run again.
    const bool known = c == 0 && onStraightChain(r, f.rotation, f.top) &&
                       sameBits(g.rotation, chainRotation_[r + 1]);
    if (!known && !fits(link, f.top, g.rotation)) continue;  // geometry filter (Alg. 1.8)
    g.top = f.top + length * z;
    path_[r] = c;
    if (last) {
      if (pr.tubeAtLastTop && pr.tube && !pr.tube->contains(g.top)) continue;
      offer(g.energy);
      attached = true;
    } else if (recurse(r + 1)) {
      attached = true;
    }
    if (exceeded_) return false;
  }
  return attached;
}

}  // namespace endoguide
