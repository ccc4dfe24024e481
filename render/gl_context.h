#pragma once
// The process's one OpenGL 4.5 core context, from OSMesa (llvmpipe): no X
// server, no EGL, no GPU. It renders into framebuffer objects only; the
// 1x1 buffer OSMesa insists on is never drawn to.
#include <stdexcept>
#include <string>

namespace endoguide {

// OSMesa or the OpenGL version it offers is missing (app/ maps it to exit 1).
struct RenderUnavailable : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class GlContext {
 public:
  // The shared context, created on first use and current from then on.
  // Throws RenderUnavailable naming OSMesa if it cannot be created.
  static GlContext& shared();

  GlContext(const GlContext&) = delete;
  GlContext& operator=(const GlContext&) = delete;
  ~GlContext();

  const std::string& version() const { return version_; }    // GL_VERSION
  const std::string& renderer() const { return renderer_; }  // GL_RENDERER

 private:
  GlContext();
  void* context_ = nullptr;       // OSMesaContext
  unsigned char dummy_[16] = {};  // the 1x1 RGBA buffer OSMesa binds
  std::string version_, renderer_;
};

// Throws std::runtime_error with `what` if glGetError reports an error.
void checkGl(const char* what);

}  // namespace endoguide
