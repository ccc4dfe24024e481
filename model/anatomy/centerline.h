#pragma once
// The airway's centerline graph: branches as polylines with a radius
// profile, linked to parent and children. Branch 0 of `branches` is the root
// (the trachea); a branch starts where its parent ends.
#include <Eigen/Core>
#include <string>
#include <vector>

namespace endoguide {

struct Branch {
  int id = 0;                           // the source's branch id
  int parent = -1;                      // index into CenterlineGraph::branches, -1 for the root
  std::vector<int> children;            // indices into CenterlineGraph::branches
  int generation = 0;                   // 0 trachea, 1 main bronchi, ...
  int lobe = -1, segment = -1;          // anatomical labels, -1 where the source has none
  std::vector<Eigen::Vector3d> points;  // (>= 2) centerline polyline, proximal to distal, mm
  std::vector<double> radii;            // (points.size()) lumen radius at each point, mm

  double length() const;              // polyline length, mm
  Eigen::Vector3d direction() const;  // unit, first point -> last point
};

struct CenterlineGraph {
  std::vector<Branch> branches;  // root first; parents before children

  int root() const { return branches.empty() ? -1 : 0; }
  int indexOfId(int id) const;  // -1 if no branch has this id
  int generations() const;      // deepest generation (17 for the real tree), -1 if empty
  // Branch indices from the root down to `branch`, inclusive.
  std::vector<int> pathTo(int branch) const;
  // The branch whose centerline passes closest to p, and that distance (mm).
  int nearestBranch(const Eigen::Vector3d& p, double* distance = nullptr,
                    std::size_t* segment = nullptr) const;
  // Fills children from parent links; checks the graph is a tree rooted at 0.
  void linkChildren();
};

// A route along the centerline: the polyline from the root's start to a
// point, with the lumen radius at every vertex.
struct Route {
  std::vector<int> branches;            // branch indices, root first
  std::vector<Eigen::Vector3d> points;  // (n) polyline, mm
  std::vector<double> radii;            // (n) lumen radius, mm
  double length() const;                // mm
};

// Route from the entry (root start) to the end of `branch`.
Route routeToBranch(const CenterlineGraph& graph, int branch);
// Route from the entry to the centerline point nearest to `target`.
Route routeToPoint(const CenterlineGraph& graph, const Eigen::Vector3d& target);

}  // namespace endoguide
