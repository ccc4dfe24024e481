// The protocol's overview drawn with only the workspace links in view
// (workspaceLinksInView) against the whole workspace: the same pixels, and
// every link left out makes no pixel of its own.
#include <gtest/gtest.h>

#include <random>

#include "model/geometry/rotation_between.h"
#include "planning/protocol_views.h"
#include "render/render_settings.h"
#include "render/renderer.h"
#include "tests/unit/render_fixtures.h"

namespace endoguide {
namespace {

// A shape of 5 mm links along `points` (the scope's diameter 5 mm, the last three links its
// tip parts), each link's base jittered by up to `jitter` mm.
InstrumentShape shapeAlong(const std::vector<Eigen::Vector3d>& points, double jitter,
                           std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-jitter, jitter);
  InstrumentShape s;
  Eigen::Vector3d at = points.front();
  for (std::size_t i = 1; i < points.size(); ++i) {
    const Eigen::Vector3d next = points[i] + Eigen::Vector3d(u(rng), u(rng), u(rng));
    const Eigen::Vector3d d = next - at;
    if (d.norm() < 1) continue;
    Eigen::Isometry3d f = Eigen::Isometry3d::Identity();
    f.linear() = rotationBetween(Eigen::Vector3d::UnitZ(), d).toRotationMatrix();
    f.translation() = at;
    s.worldFromLink.push_back(f);
    s.length.push_back(d.norm());
    s.diameter.push_back(5);
    s.part.push_back(LinkPart::Shaft);
    at = next;
  }
  const int n = s.links();
  for (int k = 0; k < 3 && k < n; ++k)
    s.part[n - 1 - k] = k == 0 ? LinkPart::Sleeve2 : k == 1 ? LinkPart::Bending : LinkPart::Sleeve1;
  return s;
}

// Points every 5 mm from the trachea's entry to the end of branch `b` (down its ancestors).
std::vector<Eigen::Vector3d> pathTo(const CenterlineGraph& g, int b) {
  std::vector<int> chain;
  for (int i = b; i >= 0; i = g.branches[i].parent) chain.insert(chain.begin(), i);
  std::vector<Eigen::Vector3d> pts;
  for (int i : chain)
    for (const Eigen::Vector3d& p : g.branches[i].points)
      if (pts.empty() || (p - pts.back()).norm() >= 5) pts.push_back(p);
  return pts;
}

TEST(PlanningViews, OverviewWithTheLinksInViewHasTheSamePixels) {
  const Airway& a = test::realTree();
  const RenderAirway ra(a);
  Renderer r(192, 160);
  const RenderSettings settings;
  std::mt19937 rng(17);
  std::uniform_int_distribution<int> branch(1, int(a.centerline.branches.size()) - 1);
  int dropped = 0, kept = 0;
  for (int trial = 0; trial < 4; ++trial) {
    // A workspace: 40 shapes to a few branches, framed as the overview frames its shapes' tips.
    std::vector<InstrumentShape> ws;
    const int to = branch(rng);
    for (int i = 0; i < 40; ++i) ws.push_back(shapeAlong(pathTo(a.centerline, to), 1.5, rng));
    Eigen::AlignedBox3d box;
    for (const InstrumentShape& s : ws)
      for (int i = std::max(0, s.links() - 3); i < s.links(); ++i)
        box.extend(s.worldFromLink[i].translation());
    box.min().array() -= 15;
    box.max().array() += 15;
    const Camera cam = externalCamera(a.landmarks, box, r.width(), r.height(),
                                      trial % 2 ? std::optional<Eigen::Vector3d>()
                                                : std::optional<Eigen::Vector3d>({1, 0.3, -0.2}));
    const std::vector<InstrumentShape> shown = workspaceLinksInView(ws, cam, r.width(), r.height());
    ASSERT_EQ(shown.size(), ws.size());
    Scene all, some;
    all.airway = some.airway = &ra;
    all.instrument = some.instrument = {ws.front()};
    all.workspace = ws;
    some.workspace = shown;
    const ViewStyle style = externalStyle(settings);
    const RenderedImage full = r.render(all, cam, style, true),
                        part = r.render(some, cam, style, true);
    EXPECT_EQ(cv::norm(full.color, part.color, cv::NORM_INF), 0) << "trial " << trial;
    EXPECT_EQ(cv::norm(full.depth, part.depth, cv::NORM_INF), 0) << "trial " << trial;
    // Each link left out, drawn alone and opaque, covers no pixel (brute force).
    Scene empty;
    const ViewStyle bare = externalStyle(settings);
    const cv::Mat background = r.render(empty, cam, bare).color;
    for (std::size_t s = 0; s < ws.size(); s += 7) {
      std::size_t j = 0;
      for (int i = 0; i < ws[s].links(); ++i) {
        if (j < std::size_t(shown[s].links()) &&
            shown[s].worldFromLink[j].matrix() == ws[s].worldFromLink[i].matrix()) {
          ++j, ++kept;
          continue;
        }
        ++dropped;
        InstrumentShape one;
        one.worldFromLink = {ws[s].worldFromLink[i]};
        one.length = {ws[s].length[i]};
        one.diameter = {ws[s].diameter[i]};
        one.part = {ws[s].part[i]};
        Scene alone;
        alone.instrument = {one};
        EXPECT_EQ(cv::norm(r.render(alone, cam, bare).color, background, cv::NORM_INF), 0)
            << "trial " << trial << ", shape " << s << ", link " << i << " left out but visible";
      }
      EXPECT_EQ(j, std::size_t(shown[s].links())) << "kept links out of order";
    }
  }
  EXPECT_GT(dropped, 0) << "nothing left out: the test shows nothing";
  EXPECT_GT(kept, 0);
}

// Workspace shapes that share links (as the FST's shapes share their shaft prefix) blend each
// shared link once, at the alpha of its copies together: the picture depends on which links
// are there and how often, not on the order the copies come in, and a copy is not dropped.
TEST(PlanningViews, CoincidentWorkspaceLinksBlendOnceInAnyOrder) {
  const Airway& a = test::realTree();
  const RenderAirway ra(a);
  Renderer r(192, 160);
  std::mt19937 rng(5);
  const std::vector<Eigen::Vector3d> path = pathTo(a.centerline, 40);
  const InstrumentShape s = shapeAlong(path, 1.5, rng), t = shapeAlong(path, 1.5, rng);
  Eigen::AlignedBox3d box;
  for (const InstrumentShape& shape : {s, t})
    for (int i = std::max(0, shape.links() - 4); i < shape.links(); ++i)
      box.extend(shape.worldFromLink[i].translation());
  box.min().array() -= 10;
  box.max().array() += 10;
  const Camera cam = externalCamera(a.landmarks, box, r.width(), r.height(), std::nullopt);
  const ViewStyle style = externalStyle(RenderSettings());
  auto draw = [&](std::vector<InstrumentShape> workspace) {
    Scene scene;
    scene.airway = &ra;
    scene.workspace = std::move(workspace);
    return r.render(scene, cam, style).color;
  };
  const cv::Mat interleaved = draw({s, t, s, t, s}), grouped = draw({s, s, s, t, t});
  EXPECT_EQ(cv::norm(interleaved, grouped, cv::NORM_INF), 0);
  EXPECT_GT(cv::norm(draw({s, t}), grouped, cv::NORM_INF), 10) << "copies dropped";
}

}  // namespace
}  // namespace endoguide
