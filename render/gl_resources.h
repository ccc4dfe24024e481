#pragma once
// Small RAII owners of OpenGL objects (render/ internal; needs the current
// shared context). Program compiles and links GLSL 4.50 core shaders.
#include <string>
#include <vector>

#include "render/gl.h"
#include "render/scene.h"

namespace endoguide {

struct GlBuffer {
  GLuint id = 0;
  GlBuffer() { glGenBuffers(1, &id); }
  ~GlBuffer() { glDeleteBuffers(1, &id); }
  GlBuffer(const GlBuffer&) = delete;
  GlBuffer& operator=(const GlBuffer&) = delete;
};

struct GlVertexArray {
  GLuint id = 0;
  GlVertexArray() { glGenVertexArrays(1, &id); }
  ~GlVertexArray() { glDeleteVertexArrays(1, &id); }
  GlVertexArray(const GlVertexArray&) = delete;
  GlVertexArray& operator=(const GlVertexArray&) = delete;
};

class GlProgram {
 public:
  GlProgram(const char* vertexSource, const char* fragmentSource);
  ~GlProgram() { glDeleteProgram(id_); }
  GlProgram(const GlProgram&) = delete;
  GlProgram& operator=(const GlProgram&) = delete;
  GLuint id() const { return id_; }
  GLint uniform(const char* name) const { return glGetUniformLocation(id_, name); }

 private:
  GLuint id_ = 0;
};

// The airway's vertex and index buffers (positions and normals interleaved,
// indices in chunk order) and its contour lines.
struct RenderAirway::Gpu {
  GlVertexArray vao;
  GlBuffer vertices, indices;
  GlVertexArray contourVao;
  GlBuffer contourVertices;
  int contourCount = 0;  // vertices
  // Level of detail (render/airway_lod.h), for large meshes with an SDF only:
  // the coarse surface's chunks line up with cells()'s.
  bool lod = false;
  float lodSpacingMm = 0;  // the coarse surface's voxel
  AirwayCells coarseCells;
  std::vector<std::vector<int>> touching;  // fine chunks whose bounds overlap
  GlVertexArray coarseVao;
  GlBuffer coarseVertices, coarseIndices;
};

}  // namespace endoguide
