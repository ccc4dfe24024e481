#pragma once
// Draws a Scene through a Camera into an offscreen framebuffer of the shared
// OSMesa context and reads it back.
#include <memory>
#include <opencv2/core.hpp>

#include "render/camera.h"
#include "render/scene.h"

namespace endoguide {

struct RenderedImage {
  cv::Mat color;      // CV_8UC3, BGR (OpenCV's order), row 0 at the top
  cv::Mat depth;      // CV_32F distance along the view axis, mm; +inf where nothing was hit; empty
                      // unless asked
  int triangles = 0;  // airway triangles drawn after culling
  double pulledBackMm = 0;  // the camera drawn with lay this far behind the asked one
                            // (lumen_camera); depth is measured from the camera drawn with
  Camera camera;            // the camera drawn with
};

class Renderer {
 public:
  // Throws InputError for a size of 0 or above 8192, RenderUnavailable
  // without OSMesa.
  Renderer(int width, int height);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  RenderedImage render(const Scene& scene, const Camera& camera, const ViewStyle& style,
                       bool withDepth = false);

  // render() for a fixed camera over an airway that does not change between
  // calls (movies, external views): the airway alone is drawn once and
  // kept; each call redraws only the rectangle the instrument, workspace,
  // lesion and rings cover (with every airway chunk that overlaps it).
  RenderedImage renderOverCachedAirway(const Scene& scene, const Camera& camera,
                                       const ViewStyle& style);

  int width() const { return width_; }
  int height() const { return height_; }
  bool culling = true;  // false draws the whole airway (for tests and comparisons)

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int width_, height_;
};

constexpr int kMaxImageSize = 8192;  // pixels per side

}  // namespace endoguide
