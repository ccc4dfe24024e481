#pragma once
// A tip camera never looks from behind the wall (issue 13). When the tip is
// pressed against the wall or into it, the virtual camera is pulled back
// along its view axis into the lumen, and its near plane is brought close
// enough that it does not cut the wall: the picture is then the wall very
// close and bright, as a real scope shows it, instead of the black of culled
// back faces (or of what lies behind a clipped wall).
#include "model/geometry/sdf_grid.h"
#include "render/camera.h"

namespace endoguide {

// Largest distance from the camera to a point of its near-plane rectangle, mm.
double nearPlaneReach(const Camera& camera, int width, int height);

constexpr double kLumenRoomMm = 0.5;  // the least distance to the wall a camera keeps, mm

struct LumenCamera {
  Camera camera;            // the camera to draw with (position and nearMm may differ)
  double pulledBackMm = 0;  // how far it moved back along -forward from the asked one, mm
  bool clear = true;  // false: no point in the lumen within `maxPullBackMm` (asked camera kept)
};

// The first point back along the view axis from the camera (0.1 mm steps,
// up to `maxPullBackMm`) at least `kLumenRoomMm` inside the lumen (SDF), the
// near plane shortened if needed so that its rectangle stays 0.1 mm inside.
// A lumen narrower than that: the point with the most room. Orthographic
// cameras and empty SDFs are returned as they are.
LumenCamera cameraInLumen(const Camera& camera, const SdfGrid& sdf, int width, int height,
                          double maxPullBackMm = 40);

}  // namespace endoguide
