#pragma once
// What a picture shows: the airway, the instrument (links as cylinders
// coloured by part, Figure 1.25), a workspace overlay (Figure 1.28),
// tentacles (Figure 1.27), bounding-tube rings (Figure 1.29) and the target
// lesion, plus how it is drawn.
#include <Eigen/Core>
#include <memory>
#include <optional>
#include <vector>

#include "model/anatomy/airway.h"
#include "model/instrument/bounding_tube.h"
#include "model/instrument/instrument_shape.h"
#include "render/airway_cells.h"

namespace endoguide {

// The airway prepared for drawing: culling cells, slice contours, and (on
// first draw) its GPU buffers. Build once per airway; the Airway must outlive it.
// With the anatomy cache on and an Airway that came through it (Airway::cacheKey),
// the whole setup (cells, contours, both levels' vertex arrays) is read from the
// cache folder (render/render_cache.h) and uploaded from there, or stored there
// after its first build.
class RenderAirway {
 public:
  explicit RenderAirway(const Airway& airway, double contourStep = 3.0);
  ~RenderAirway();
  RenderAirway(const RenderAirway&) = delete;
  RenderAirway& operator=(const RenderAirway&) = delete;

  const Airway& airway() const { return airway_; }
  const AirwayCells& cells() const { return cells_; }
  const std::vector<Eigen::Vector3f>& contours() const {
    return contours_;
  }  // (2 k) line end points, mm
  int triangles() const { return int(airway_.surface.triangles.size()); }

  struct Gpu;  // GL objects, created lazily in the shared context
  Gpu& gpu() const;

  // True if the setup was read from the render cache (not built here).
  bool fromCache() const { return fromCache_; }

  struct Levels;  // the vertex arrays and the coarse level, until gpu() uploads them

 private:
  const Airway& airway_;
  double contourStep_;
  AirwayCells cells_;
  std::vector<Eigen::Vector3f> contours_;
  bool fromCache_ = false;
  mutable std::unique_ptr<Levels> levels_;  // from the cache (else made by gpu())
  mutable std::unique_ptr<Gpu> gpu_;
};

// Slice contours: the mesh cut by the planes z = k * step (world z, the CT
// slice axis), as line segments (Figure 1.25's style).
std::vector<Eigen::Vector3f> sliceContours(const TriangleMesh& mesh, double step);

struct Lesion {
  Eigen::Vector3d center;  // mm
  double radius = 5;       // mm
};

enum class AirwayStyle { Tissue, Translucent, Contours, Hidden };

// How tissue looks: wet mucosa with cartilage rings (lit per fragment), or
// plain (lit per vertex, no texture: the look before issue 13, for tests and figures).
enum class TissueLook { Wet, Plain };

struct ViewStyle {
  AirwayStyle airway = AirwayStyle::Tissue;
  bool xray = false;             // show the lesion through the wall
  bool headlight = true;         // light at the camera with inverse-square falloff (tip views)
  double lightDistance = 15;     // headlight: full brightness at this distance, mm
  bool instrumentStripe = true;  // the white line on every link (torsion, Figure 1.25)
  Eigen::Vector3f background = Eigen::Vector3f::Zero();  // RGB in [0, 1]
  int samples = 0;                                       // multisampling (0 = off)
  bool fxaa = false;  // anti-aliasing by a post pass over the picture (FXAA), not multisampling
  TissueLook look = TissueLook::Plain;  // AirwayStyle::Tissue only
  double ringPeriodMm = 4;              // wet: cartilage ring period, mm
  bool fromLumen = true;  // perspective tip views: the camera kept inside the lumen (lumen_camera)
};

ViewStyle tipViewStyle();       // wet tissue, headlight, black background, FXAA
ViewStyle plainTipViewStyle();  // tipViewStyle() with the plain look, no multisampling
ViewStyle externalViewStyle();  // translucent airway, white background, 4x multisampling

struct Scene {
  const RenderAirway* airway = nullptr;     // not owned; may be null
  std::vector<InstrumentShape> instrument;  // opaque, coloured by part
  std::vector<InstrumentShape> workspace;   // translucent overlay (p shapes)
  std::vector<InstrumentShape> tentacles;   // thin grey chains
  std::vector<TubeRing> rings;              // bounding-tube rings
  std::optional<Lesion> lesion;
};

// RGB colour of a link part: shaft blue, sleeve 1 red, bending yellow, sleeve 2 green.
Eigen::Vector3f partColor(LinkPart part);

}  // namespace endoguide
