#include "render/gl_context.h"

#include <GL/osmesa.h>

// GL/gl.h (from osmesa.h) declares what this file needs; no glcorearb.h here.

namespace endoguide {

GlContext& GlContext::shared() {
  static GlContext context;
  return context;
}

GlContext::GlContext() {
  const int attribs[] = {OSMESA_FORMAT,
                         OSMESA_RGBA,
                         OSMESA_DEPTH_BITS,
                         0,
                         OSMESA_STENCIL_BITS,
                         0,
                         OSMESA_PROFILE,
                         OSMESA_CORE_PROFILE,
                         OSMESA_CONTEXT_MAJOR_VERSION,
                         4,
                         OSMESA_CONTEXT_MINOR_VERSION,
                         5,
                         0};
  OSMesaContext c = OSMesaCreateContextAttribs(attribs, nullptr);
  if (!c)
    throw RenderUnavailable(
        "OSMesa unavailable: cannot create an OpenGL 4.5 core context (libOSMesa / llvmpipe)");
  if (!OSMesaMakeCurrent(c, dummy_, GL_UNSIGNED_BYTE, 1, 1)) {
    OSMesaDestroyContext(c);
    throw RenderUnavailable("OSMesa unavailable: OSMesaMakeCurrent failed");
  }
  context_ = c;
  version_ = reinterpret_cast<const char*>(glGetString(GL_VERSION));
  renderer_ = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
}

GlContext::~GlContext() {
  if (context_) OSMesaDestroyContext(static_cast<OSMesaContext>(context_));
}

void checkGl(const char* what) {
  const GLenum e = glGetError();
  if (e != GL_NO_ERROR)
    throw std::runtime_error(std::string("OpenGL error ") + std::to_string(e) + " in " + what);
}

}  // namespace endoguide
