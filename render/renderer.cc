#include "render/renderer.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iterator>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <string_view>
#include <unordered_map>

#include "model/base/check.h"
#include "model/base/error.h"
#include "render/airway_lod.h"
#include "render/depth_buffer.h"
#include "render/distortion.h"
#include "render/fxaa.h"
#include "render/gl_context.h"
#include "render/gl_resources.h"
#include "render/lumen_camera.h"
#include "render/shaders.h"

namespace endoguide {

namespace {

struct Instance {
  float model[16];
  float color[4];
  float params[4];
};

struct UnitMesh {
  GlVertexArray vao;
  GlBuffer vertices, indices;
  int indexCount = 0;
};

void uploadUnitMesh(UnitMesh& m, const std::vector<float>& verts, const std::vector<GLuint>& idx,
                    GLuint instanceBuffer) {
  glBindVertexArray(m.vao.id);
  glBindBuffer(GL_ARRAY_BUFFER, m.vertices.id);
  glBufferData(GL_ARRAY_BUFFER, verts.size() * sizeof(float), verts.data(), GL_STATIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), reinterpret_cast<void*>(12));
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, m.indices.id);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, idx.size() * sizeof(GLuint), idx.data(), GL_STATIC_DRAW);
  m.indexCount = int(idx.size());
  glBindBuffer(GL_ARRAY_BUFFER, instanceBuffer);
  for (int c = 0; c < 6; ++c) {
    const int loc = 2 + c;
    glEnableVertexAttribArray(loc);
    glVertexAttribPointer(loc, 4, GL_FLOAT, GL_FALSE, sizeof(Instance),
                          reinterpret_cast<void*>(std::size_t(16 * c)));
    glVertexAttribDivisor(loc, 1);
  }
  glBindVertexArray(0);
}

// Radius 1, z from 0 to 1, with caps.
void cylinderMesh(std::vector<float>& v, std::vector<GLuint>& idx) {
  const int n = 24;
  auto add = [&](float x, float y, float z, float nx, float ny, float nz) {
    v.insert(v.end(), {x, y, z, nx, ny, nz});
    return GLuint(v.size() / 6 - 1);
  };
  for (int i = 0; i <= n; ++i) {
    const float a = 2 * float(M_PI) * i / n, c = std::cos(a), s = std::sin(a);
    add(c, s, 0, c, s, 0);
    add(c, s, 1, c, s, 0);
  }
  for (int i = 0; i < n; ++i)
    idx.insert(idx.end(), {GLuint(2 * i), GLuint(2 * i + 2), GLuint(2 * i + 1), GLuint(2 * i + 1),
                           GLuint(2 * i + 2), GLuint(2 * i + 3)});
  for (int cap = 0; cap < 2; ++cap) {
    const float z = float(cap), nz = cap ? 1.f : -1.f;
    const GLuint center = add(0, 0, z, 0, 0, nz);
    for (int i = 0; i <= n; ++i) {
      const float a = 2 * float(M_PI) * i / n;
      add(std::cos(a), std::sin(a), z, 0, 0, nz);
    }
    for (int i = 0; i < n; ++i) idx.insert(idx.end(), {center, center + 1 + i, center + 2 + i});
  }
}

void sphereMesh(std::vector<float>& v, std::vector<GLuint>& idx) {
  const int stacks = 16, slices = 24;
  for (int i = 0; i <= stacks; ++i) {
    const float t = float(M_PI) * i / stacks;
    for (int j = 0; j <= slices; ++j) {
      const float p = 2 * float(M_PI) * j / slices;
      const float x = std::sin(t) * std::cos(p), y = std::sin(t) * std::sin(p), z = std::cos(t);
      v.insert(v.end(), {x, y, z, x, y, z});
    }
  }
  for (int i = 0; i < stacks; ++i)
    for (int j = 0; j < slices; ++j) {
      const GLuint a = i * (slices + 1) + j, b = a + slices + 1;
      idx.insert(idx.end(), {a, b, a + 1, a + 1, b, b + 1});
    }
}

Instance instanceOf(const Eigen::Isometry3d& frame, const Eigen::Vector3d& scale,
                    const Eigen::Vector3f& color, float alpha, bool stripe) {
  Instance in;
  Eigen::Matrix4f m = Eigen::Matrix4f::Identity();
  m.topLeftCorner<3, 3>() = (frame.linear() * scale.asDiagonal()).cast<float>();
  m.topRightCorner<3, 1>() = frame.translation().cast<float>();
  std::copy(m.data(), m.data() + 16, in.model);
  in.color[0] = color.x(), in.color[1] = color.y(), in.color[2] = color.z(), in.color[3] = alpha;
  in.params[0] = stripe ? 1.f : 0.f, in.params[1] = in.params[2] = in.params[3] = 0;
  return in;
}

void addShape(const InstrumentShape& s, float diameterScale, const Eigen::Vector3f* color,
              float alpha, bool stripe, std::vector<Instance>& out) {
  for (int i = 0; i < s.links(); ++i) {
    const double r = 0.5 * s.diameter[i] * diameterScale;
    out.push_back(instanceOf(s.worldFromLink[i], {r, r, s.length[i]},
                             color ? *color : partColor(s.part[i]), alpha, stripe));
  }
}

// Coincident instances as one each, its alpha 1 - (1 - a)^m for m bitwise-equal copies of
// alpha a: what m layers of one colour make blended over each other. The workspace's shapes
// share their shaft links (the demo's 150 shapes: 973 links in view, 395 places), and fill is
// what a translucent overlay costs on llvmpipe (the demo's overview: 174 ms for the 973, 4x
// MSAA). Only where another translucent link overlaps between two copies (at the joints) are
// the layers blended in another order than before.
void mergeCoincident(std::vector<Instance>& list) {
  auto bytes = [](const Instance& in) {
    return std::string_view(reinterpret_cast<const char*>(&in), sizeof(Instance));
  };
  std::unordered_multimap<std::size_t, int> seen;  // hash of the bytes -> index in `merged`
  std::vector<Instance> merged;
  std::vector<int> copies;
  for (const Instance& in : list) {
    const std::size_t h = std::hash<std::string_view>()(bytes(in));
    auto [it, end] = seen.equal_range(h);
    while (it != end && std::memcmp(&merged[it->second], &in, sizeof(Instance)) != 0) ++it;
    if (it != end) {
      ++copies[it->second];
      continue;
    }
    seen.emplace(h, int(merged.size()));
    merged.push_back(in);
    copies.push_back(1);
  }
  for (std::size_t i = 0; i < merged.size(); ++i)
    if (copies[i] > 1)
      merged[i].color[3] = float(1 - std::pow(1 - double(merged[i].color[3]), copies[i]));
  list = std::move(merged);
}

}  // namespace

struct Renderer::Impl {
  GlProgram airway{kAirwayVs, kAirwayFs};
  GlProgram wet{kWetVs, kWetFs};
  GlProgram wetRingless{kWetRinglessVs, kWetRinglessFs};
  GlProgram instance{kInstanceVs, kInstanceFs};
  GlProgram line{kLineVs, kLineFs};
  GlBuffer instances;
  UnitMesh cylinder, sphere;
  GlVertexArray lineVao;
  GlBuffer lineVertices;
  GLuint fbo = 0, colorRb = 0, depthRb = 0;        // single-sampled, read back
  GLuint msFbo = 0, msColorRb = 0, msDepthRb = 0;  // multisampled, resolved into fbo
  int msSamples = 0;
  std::vector<int> chunks, fineChunks, coarseChunks, seamChunks, coarseOnly, ringChunks,
      ringlessChunks;
  // The wet look: chunks of the trachea and main bronchi drawn with `ringed`, the others with
  // `ringless` (0: one program for all).
  GLuint ringed = 0, ringless = 0;
  std::vector<GLsizei> counts;
  std::vector<const void*> offsets;
  cv::Mat rgba;
  std::optional<cv::Rect> window;                // pixels: draw and read back only this
  std::vector<Eigen::AlignedBox2d> windowParts;  // NDC: the airway chunks drawn must overlap one
  // renderOverCachedAirway's picture of the bare airway and what it was drawn for.
  cv::Mat cache;
  const RenderAirway* cacheAirway = nullptr;
  Eigen::Matrix4f cacheViewProj = Eigen::Matrix4f::Zero();
  AirwayStyle cacheStyle = AirwayStyle::Hidden;

  const int width, height;  // pixels
  // The frame's instruments are clipped by this plane (world, kept where
  // dot(plane, (p, 1)) >= 0): behind the asked tip when the camera was pulled back.
  Eigen::Vector4f clipPlane{0, 0, 0, 1};
  bool twoSided = false;  // the frame's camera is outside the lumen: draw both faces of the wall

  Impl(int w, int h) : width(w), height(h) {
    std::vector<float> v;
    std::vector<GLuint> idx;
    cylinderMesh(v, idx);
    uploadUnitMesh(cylinder, v, idx, instances.id);
    v.clear(), idx.clear();
    sphereMesh(v, idx);
    uploadUnitMesh(sphere, v, idx, instances.id);
    glBindVertexArray(lineVao.id);
    glBindBuffer(GL_ARRAY_BUFFER, lineVertices.id);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 3 * sizeof(float), nullptr);
    glBindVertexArray(0);
    makeFramebuffer(fbo, colorRb, depthRb, w, h, 0);
    checkGl("creating the renderer");
  }

  ~Impl() {
    glDeleteFramebuffers(1, &fbo);
    glDeleteRenderbuffers(1, &colorRb);
    glDeleteRenderbuffers(1, &depthRb);
    if (msFbo) {
      glDeleteFramebuffers(1, &msFbo);
      glDeleteRenderbuffers(1, &msColorRb);
      glDeleteRenderbuffers(1, &msDepthRb);
    }
  }

  static void makeFramebuffer(GLuint& f, GLuint& c, GLuint& d, int w, int h, int samples) {
    glGenFramebuffers(1, &f);
    glBindFramebuffer(GL_FRAMEBUFFER, f);
    glGenRenderbuffers(1, &c);
    glBindRenderbuffer(GL_RENDERBUFFER, c);
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_RGBA8, w, h);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, c);
    glGenRenderbuffers(1, &d);
    glBindRenderbuffer(GL_RENDERBUFFER, d);
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_DEPTH_COMPONENT32F, w, h);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, d);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      throw std::runtime_error("OpenGL framebuffer incomplete");
  }

  void drawInstances(const UnitMesh& mesh, const std::vector<Instance>& list) {
    if (list.empty()) return;
    glBindBuffer(GL_ARRAY_BUFFER, instances.id);
    glBufferData(GL_ARRAY_BUFFER, list.size() * sizeof(Instance), list.data(), GL_STREAM_DRAW);
    glBindVertexArray(mesh.vao.id);
    glEnable(GL_CLIP_DISTANCE0);  // only the instance shader writes gl_ClipDistance
    glDrawElementsInstanced(GL_TRIANGLES, mesh.indexCount, GL_UNSIGNED_INT, nullptr,
                            GLsizei(list.size()));
    glDisable(GL_CLIP_DISTANCE0);
  }

  void drawLines(const std::vector<Eigen::Vector3f>& pts, const Eigen::Vector4f& color,
                 const Eigen::Matrix4f& viewProj) {
    if (pts.empty()) return;
    glUseProgram(line.id());
    glUniformMatrix4fv(line.uniform("viewProj"), 1, GL_FALSE, viewProj.data());
    glUniform4fv(line.uniform("lineColor"), 1, color.data());
    glBindBuffer(GL_ARRAY_BUFFER, lineVertices.id);
    glBufferData(GL_ARRAY_BUFFER, pts.size() * sizeof(Eigen::Vector3f), pts.data(), GL_STREAM_DRAW);
    glBindVertexArray(lineVao.id);
    glDrawArrays(GL_LINES, 0, GLsizei(pts.size()));
  }

  void setLighting(GLuint prog, const Camera& cam, const ViewStyle& style,
                   const Eigen::Matrix4f& viewProj) {
    glUseProgram(prog);
    glUniformMatrix4fv(glGetUniformLocation(prog, "viewProj"), 1, GL_FALSE, viewProj.data());
    const Eigen::Vector3f eye = cam.position().cast<float>(), dir = cam.forward().cast<float>();
    glUniform3fv(glGetUniformLocation(prog, "eye"), 1, eye.data());
    glUniform3fv(glGetUniformLocation(prog, "viewDir"), 1, dir.data());
    glUniform1i(glGetUniformLocation(prog, "ortho"), cam.orthoHeight > 0);
    glUniform1i(glGetUniformLocation(prog, "headlight"), style.headlight);
    glUniform1f(glGetUniformLocation(prog, "lightDistance"), float(style.lightDistance));
    const GLint clip = glGetUniformLocation(prog, "clipPlane");
    if (clip >= 0) glUniform4fv(clip, 1, clipPlane.data());
  }

  // The visible chunks (near ones fine, far ones coarse where the airway has two levels).
  // `portals`: a perspective tip view, culled by portals from inside the lumen (by the
  // frustum if the camera found no lumen: twoSided).
  int drawAirway(const RenderAirway& ra, const Camera& cam, int w, int h, bool cull, bool portals) {
    RenderAirway::Gpu& gpu = ra.gpu();
    const AirwayCells& cells = ra.cells();
    chunks.clear();
    if (!cull) {
      for (int k = 0; k < int(cells.chunks.size()); ++k) chunks.push_back(k);
    } else if (portals && !twoSided) {
      visibleChunks(cells, cam, w, h, chunks);
    } else if (window) {
      frustumChunks(cells, cam, w, h, chunks, windowParts);
    } else {
      frustumChunks(cells, cam, w, h, chunks);
    }
    std::sort(chunks.begin(), chunks.end());
    chunks.erase(std::unique(chunks.begin(), chunks.end()), chunks.end());
    if (!portals || !gpu.lod) return drawChunks(cells, chunks, gpu.vao.id);
    // Level of detail (render/airway_lod.h): the coarse surface for branches at least
    // kCoarseRadiusMm wide (their walls are smooth on the coarse voxels: the same picture
    // within a grey level on average, tests/bench/bench_render) and beyond the distance where
    // a coarse voxel spans kLodPixels pixels; small bronchi near the camera stay fine (their
    // walls, and the lumen camera's SDF, need the fine voxels). 8 px, not 2.5: most chunks the
    // portal walk finds are hidden behind nearer walls, so on the bench's 30 real-tree frames
    // 0.16% of the pixels change (mean 0.006 grey levels), for 41% fewer triangles (58.8k ->
    // 34.7k a 512 x 512 frame) and 32% less work on the thread that feeds llvmpipe.
    constexpr double kLodPixels = 8;
    const Eigen::Vector2d tanHalf = tanHalfExtents(cam, w, h);
    const double pixel = 2 * std::min(tanHalf.x() / w, tanHalf.y() / h);  // radians, about
    const float fineMm = float(gpu.lodSpacingMm / (kLodPixels * pixel));
    constexpr float kCoarseRadiusMm = 3;  // wide branches: coarse at any distance
    splitByDetail(cells, gpu.touching, chunks, cam.position().cast<float>(), fineMm,
                  kCoarseRadiusMm, fineChunks, coarseChunks);
    // The seams, chunks drawn at both levels: their coarse depth pushed back by a quarter of a
    // coarse voxel (the same pixels: along the eye ray), so the fine surface shows there, the
    // coarse one only through the cracks it covers, and llvmpipe skips shading the coarse
    // fragments the depth test rejects. The coarse-only chunks keep their depth.
    seamChunks.clear(), coarseOnly.clear();
    std::set_intersection(coarseChunks.begin(), coarseChunks.end(), fineChunks.begin(),
                          fineChunks.end(), std::back_inserter(seamChunks));
    std::set_difference(coarseChunks.begin(), coarseChunks.end(), fineChunks.begin(),
                        fineChunks.end(), std::back_inserter(coarseOnly));
    int triangles = drawChunks(cells, fineChunks, gpu.vao.id) +
                    drawChunks(gpu.coarseCells, coarseOnly, gpu.coarseVao.id);
    setPush(0.25f * gpu.lodSpacingMm);
    triangles += drawChunks(gpu.coarseCells, seamChunks, gpu.coarseVao.id);
    setPush(0);
    return triangles;
  }

  // Sets pushMm in the airway's programs for this frame (and leaves the one drawChunks expects).
  void setPush(float mm) {
    GLint current = 0;
    glGetIntegerv(GL_CURRENT_PROGRAM, &current);
    for (const GLuint p : {wet.id(), wetRingless.id(), airway.id()}) {
      glUseProgram(p);
      glUniform1f(glGetUniformLocation(p, "pushMm"), mm);
    }
    glUseProgram(GLuint(current));
  }

  // `list`'s chunks of `cells` from `vao` (in two programs: ringed, ringless).
  int drawChunks(const AirwayCells& cells, const std::vector<int>& list, GLuint vao) {
    if (!ringless || !cells.graph) return multiDraw(cells, list, vao);
    // Rings only in generations 0 and 1 (render/cartilage_rings: the weight fades to 0 at a
    // main bronchus's end and the carina, where the next cells' triangles join).
    ringChunks.clear();
    ringlessChunks.clear();
    for (int k : list)
      (cells.graph->branches[cells.chunks[k].cell].generation <= 1 ? ringChunks : ringlessChunks)
          .push_back(k);
    glUseProgram(ringed);
    int triangles = multiDraw(cells, ringChunks, vao);
    glUseProgram(ringless);
    triangles += multiDraw(cells, ringlessChunks, vao);
    return triangles;
  }

  // `list`'s chunks of `cells` as one multi-draw from `vao`, adjacent index ranges merged.
  int multiDraw(const AirwayCells& cells, const std::vector<int>& list, GLuint vao) {
    counts.clear(), offsets.clear();
    int triangles = 0;
    std::uint32_t end = ~0u;
    for (int k : list) {
      const AirwayChunk& c = cells.chunks[k];
      if (c.indexCount == 0) continue;
      triangles += int(c.indexCount / 3);
      if (c.firstIndex == end) {
        counts.back() += GLsizei(c.indexCount);
      } else {
        counts.push_back(GLsizei(c.indexCount));
        offsets.push_back(reinterpret_cast<const void*>(std::size_t(c.firstIndex) * 4));
      }
      end = c.firstIndex + c.indexCount;
    }
    glBindVertexArray(vao);
    glMultiDrawElements(GL_TRIANGLES, counts.data(), GL_UNSIGNED_INT, offsets.data(),
                        GLsizei(counts.size()));
    return triangles;
  }

  // Binds the (multisampled) framebuffer, clears it and sets the fixed state.
  void beginFrame(const ViewStyle& style) {
    const int w = width, h = height;
    if (style.samples > 0 && msSamples != style.samples) {
      if (msFbo) {
        glDeleteFramebuffers(1, &msFbo);
        glDeleteRenderbuffers(1, &msColorRb);
        glDeleteRenderbuffers(1, &msDepthRb);
      }
      makeFramebuffer(msFbo, msColorRb, msDepthRb, w, h, style.samples);
      msSamples = style.samples;
    }
    glBindFramebuffer(GL_FRAMEBUFFER, style.samples > 0 ? msFbo : fbo);
    glViewport(0, 0, w, h);
    if (window) {
      glEnable(GL_SCISSOR_TEST);
      glScissor(window->x, window->y, window->width, window->height);  // GL y = image row
    }
    glClearColor(style.background.x(), style.background.y(), style.background.z(), 1);
    glClearDepth(1.0);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDepthMask(GL_TRUE);
    glDisable(GL_BLEND);
    glFrontFace(GL_CW);  // rows are flipped: counter-clockwise in the world is clockwise on screen
  }

  // The opaque pass: tissue airway, instruments, tentacles, lesion. Returns
  // the lesion's instance (the x-ray pass draws it again).
  std::vector<Instance> drawOpaque(const Scene& scene, const Camera& camera, const ViewStyle& style,
                                   const Eigen::Matrix4f& viewProj, bool cull, RenderedImage& out) {
    const bool ortho = camera.orthoHeight > 0;
    // From inside, the walls' inner (back) faces face the camera.
    if (scene.airway && style.airway == AirwayStyle::Tissue) {
      if (style.look == TissueLook::Wet) {
        for (const GlProgram* p : {&wetRingless, &wet}) {
          setLighting(p->id(), camera, style, viewProj);
          glUniform1f(p->uniform("ringPeriod"), float(style.ringPeriodMm));
          glUniform2f(p->uniform("viewport"), float(width), float(height));
        }
        ringed = wet.id(), ringless = wetRingless.id();
      } else {
        setLighting(airway.id(), camera, style, viewProj);
        glUniform1i(airway.uniform("mode"), 0);
      }
      if (!twoSided) glEnable(GL_CULL_FACE);
      glCullFace(ortho ? GL_BACK : GL_FRONT);
      out.triangles = drawAirway(*scene.airway, camera, width, height, cull, !ortho);
      ringed = ringless = 0;
      glDisable(GL_CULL_FACE);
    }
    std::vector<Instance> cyl, sph;
    for (const InstrumentShape& s : scene.instrument)
      addShape(s, 1, nullptr, 1, style.instrumentStripe, cyl);
    const Eigen::Vector3f grey(0.55f, 0.55f, 0.6f), lesionColor(0.85f, 0.15f, 0.85f);
    for (const InstrumentShape& s : scene.tentacles) addShape(s, 0.35f, &grey, 1, false, cyl);
    if (scene.lesion) {
      const double r = scene.lesion->radius;
      Eigen::Isometry3d f = Eigen::Isometry3d::Identity();
      f.translation() = scene.lesion->center;
      sph.push_back(instanceOf(f, {r, r, r}, lesionColor, 1, false));
    }
    setLighting(instance.id(), camera, style, viewProj);
    glUniform1f(instance.uniform("alphaScale"), 1.0f);
    drawInstances(cylinder, cyl);
    drawInstances(sphere, sph);
    return sph;
  }

  // Lines over the opaque picture: the airway's slice contours, the bounding-tube rings.
  void drawOverlays(const Scene& scene, const Eigen::Matrix4f& viewProj, const ViewStyle& style) {
    if (scene.airway && style.airway == AirwayStyle::Contours) {
      const RenderAirway::Gpu& gpu = scene.airway->gpu();
      glUseProgram(line.id());
      glUniformMatrix4fv(line.uniform("viewProj"), 1, GL_FALSE, viewProj.data());
      const Eigen::Vector4f c(0.25f, 0.25f, 0.3f, 1);
      glUniform4fv(line.uniform("lineColor"), 1, c.data());
      glBindVertexArray(gpu.contourVao.id);
      glDrawArrays(GL_LINES, 0, gpu.contourCount);
    }
    if (scene.rings.empty()) return;
    std::vector<Eigen::Vector3f> pts;
    for (const TubeRing& ring : scene.rings) {
      const Eigen::Vector3d u = ring.normal.unitOrthogonal(), v = ring.normal.cross(u);
      const int n = 40;
      for (int i = 0; i < n; ++i)
        for (int j : {i, i + 1}) {
          const double a = 2 * M_PI * j / n;
          pts.push_back(
              (ring.center + ring.radius * (std::cos(a) * u + std::sin(a) * v)).cast<float>());
        }
    }
    drawLines(pts, {0.1f, 0.55f, 0.85f, 1}, viewProj);
  }

  // Translucent layers without depth writes: the workspace, a translucent
  // airway (multiplied in, order free), the x-ray lesion through every wall.
  void drawTranslucent(const Scene& scene, const Camera& camera, const ViewStyle& style,
                       const Eigen::Matrix4f& viewProj, const std::vector<Instance>& lesion,
                       bool cull, RenderedImage& out) {
    glDepthMask(GL_FALSE);
    glEnable(GL_BLEND);
    if (!scene.workspace.empty()) {
      std::vector<Instance> ws;
      for (const InstrumentShape& s : scene.workspace) addShape(s, 1, nullptr, 0.15f, false, ws);
      mergeCoincident(ws);
      setLighting(instance.id(), camera, style, viewProj);
      glUniform1f(instance.uniform("alphaScale"), 1.0f);
      glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
      drawInstances(cylinder, ws);
    }
    if (scene.airway && style.airway == AirwayStyle::Translucent) {
      setLighting(airway.id(), camera, style, viewProj);
      glUniform1i(airway.uniform("mode"), 1);
      glBlendFunc(GL_ZERO, GL_SRC_COLOR);
      out.triangles = drawAirway(*scene.airway, camera, width, height, cull, false);
    }
    if (style.xray && scene.lesion) {
      setLighting(instance.id(), camera, style, viewProj);
      glUniform1f(instance.uniform("alphaScale"), 0.55f);
      glUniform1i(instance.uniform("headlight"), 0);
      glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
      glDisable(GL_DEPTH_TEST);  // through every wall, unlit by the falloff
      drawInstances(sphere, lesion);
      glEnable(GL_DEPTH_TEST);
    }
    glDepthMask(GL_TRUE);
    glDisable(GL_BLEND);
  }

  // Resolves the multisampled picture, reads colour (the window, if any) and depth back, filters
  // the colour (FXAA, on the CPU: render/fxaa.h) and applies the lens distortion.
  void readBack(const Camera& camera, const ViewStyle& style, bool withDepth, RenderedImage& out) {
    const int w = width, h = height;
    if (style.samples > 0) {
      glBindFramebuffer(GL_READ_FRAMEBUFFER, msFbo);
      glBindFramebuffer(GL_DRAW_FRAMEBUFFER, fbo);
      glBlitFramebuffer(0, 0, w, h, 0, 0, w, h, GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT,
                        GL_NEAREST);
    }
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    const cv::Rect rect = window ? *window : cv::Rect(0, 0, w, h);
    CHECK(rect.x >= 0 && rect.y >= 0 && rect.x + rect.width <= w && rect.y + rect.height <= h);
    rgba.create(rect.height, rect.width, CV_8UC4);
    // RGBA, the renderbuffer's own order in llvmpipe: a copy (BGRA was converted pixel by pixel
    // on this thread: ~0.3 ms, 0.85 M instructions, a 512 x 512 frame).
    glReadPixels(rect.x, rect.y, rect.width, rect.height, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data);
    if (style.fxaa)
      fxaaRgbaToBgr(rgba, out.color);  // the window's pixels only, its edges clamped
    else
      cv::cvtColor(rgba, out.color, cv::COLOR_RGBA2BGR);
    glDisable(GL_SCISSOR_TEST);
    if (withDepth && !window) {
      out.depth.create(h, w, CV_32F);
      glReadPixels(0, 0, w, h, GL_DEPTH_COMPONENT, GL_FLOAT, out.depth.data);
      linearizeDepth(out.depth, camera.nearMm, camera.farMm, camera.orthoHeight > 0);
    }
    checkGl("rendering");
    if (camera.distortion > 0 && !window) {
      out.color = applyDistortion(out.color, camera, false);
      if (withDepth) out.depth = applyDistortion(out.depth, camera, true);
    }
  }
};

Renderer::Renderer(int width, int height) : width_(width), height_(height) {
  if (width <= 0 || height <= 0 || width > kMaxImageSize || height > kMaxImageSize)
    throw inputError("--size", 0,
                     std::to_string(width) + "x" + std::to_string(height) +
                         ": each side must be 1.." + std::to_string(kMaxImageSize) + " pixels");
  GlContext::shared();
  impl_ = std::make_unique<Impl>(width, height);
}

Renderer::~Renderer() = default;

RenderedImage Renderer::render(const Scene& scene, const Camera& asked, const ViewStyle& style,
                               bool withDepth) {
  Impl& im = *impl_;
  RenderedImage image;
  Camera camera = asked;
  im.clipPlane = {0, 0, 0, 1};
  im.twoSided = false;
  if (style.fromLumen && scene.airway && asked.orthoHeight <= 0) {
    const LumenCamera lc = cameraInLumen(asked, scene.airway->airway().sdf, width_, height_);
    camera = lc.camera;
    image.pulledBackMm = lc.pulledBackMm;
    im.twoSided = !lc.clear;  // no lumen behind the tip: the outside of the wall, lit, not black
    if (lc.pulledBackMm > 0) {
      // Component-wise: GCC 12 -O3 reads `<< Vector3f, w` as an out-of-bounds
      // 16-byte load (-Werror=array-bounds, a false positive).
      const Eigen::Vector3d f = asked.forward();
      im.clipPlane = Eigen::Vector4f(float(f.x()), float(f.y()), float(f.z()),
                                     float(-f.dot(asked.position())));
    }
  }
  image.camera = camera;
  im.beginFrame(style);
  const Eigen::Matrix4f viewProj = projectionMatrix(camera, width_, height_) * viewMatrix(camera);
  const std::vector<Instance> lesion =
      im.drawOpaque(scene, camera, style, viewProj, culling, image);
  im.drawOverlays(scene, viewProj, style);
  im.drawTranslucent(scene, camera, style, viewProj, lesion, culling, image);
  im.readBack(camera, style, withDepth, image);
  return image;
}

}  // namespace endoguide

namespace endoguide {

namespace {

// Pixel rectangle covering everything but the airway, 2 px wider, and the
// pieces it is made of (per link, lesion, ring) in NDC.
cv::Rect dynamicRect(const Scene& scene, const Camera& camera, int w, int h,
                     std::vector<Eigen::AlignedBox2d>& parts) {
  Eigen::AlignedBox2d box, part;
  parts.clear();
  auto add = [&](const Eigen::Vector3d& p) {
    Eigen::Vector2d q(-1e9, -1e9), r(1e9, 1e9);
    if (const auto px = projectToPixel(camera, w, h, p)) q = r = *px;
    box.extend(q), box.extend(r), part.extend(q), part.extend(r);
  };
  auto close = [&] {  // the part so far, 2 px wider, to NDC
    if (part.isEmpty()) return;
    const Eigen::Vector2d lo = part.min().array() - 2, hi = part.max().array() + 2;
    parts.emplace_back(Eigen::Vector2d(2 * lo.x() / w - 1, 1 - 2 * hi.y() / h),
                       Eigen::Vector2d(2 * hi.x() / w - 1, 1 - 2 * lo.y() / h));
    part.setEmpty();
  };
  auto addShapes = [&](const std::vector<InstrumentShape>& shapes) {
    for (const InstrumentShape& s : shapes)
      for (int i = 0; i < s.links(); ++i) {
        const double r = 0.5 * s.diameter[i];
        for (int c = 0; c < 8; ++c)
          add(s.worldFromLink[i] *
              Eigen::Vector3d(c & 1 ? r : -r, c & 2 ? r : -r, c & 4 ? s.length[i] : 0));
        close();
      }
  };
  addShapes(scene.instrument);
  addShapes(scene.workspace);
  addShapes(scene.tentacles);
  if (scene.lesion)
    for (int c = 0; c < 8; ++c)
      add(scene.lesion->center +
          scene.lesion->radius * Eigen::Vector3d(c & 1 ? 1 : -1, c & 2 ? 1 : -1, c & 4 ? 1 : -1));
  close();
  for (const TubeRing& ring : scene.rings) {
    for (int c = 0; c < 8; ++c)
      add(ring.center +
          ring.radius * Eigen::Vector3d(c & 1 ? 1 : -1, c & 2 ? 1 : -1, c & 4 ? 1 : -1));
    close();
  }
  if (box.isEmpty()) return {};
  const int x0 = std::max(0, int(std::floor(box.min().x())) - 2),
            y0 = std::max(0, int(std::floor(box.min().y())) - 2);
  const int x1 = std::min(w, int(std::ceil(box.max().x())) + 2),
            y1 = std::min(h, int(std::ceil(box.max().y())) + 2);
  return x1 > x0 && y1 > y0 ? cv::Rect(x0, y0, x1 - x0, y1 - y0) : cv::Rect();
}

}  // namespace

RenderedImage Renderer::renderOverCachedAirway(const Scene& scene, const Camera& camera,
                                               const ViewStyle& style) {
  Impl& im = *impl_;
  const Eigen::Matrix4f viewProj = projectionMatrix(camera, width_, height_) * viewMatrix(camera);
  if (im.cache.empty() || im.cacheAirway != scene.airway || im.cacheViewProj != viewProj ||
      im.cacheStyle != style.airway) {
    Scene bare;
    bare.airway = scene.airway;
    im.cache = render(bare, camera, style).color;
    im.cacheAirway = scene.airway;
    im.cacheViewProj = viewProj;
    im.cacheStyle = style.airway;
  }
  RenderedImage frame;
  frame.color = im.cache.clone();
  frame.camera = camera;
  const cv::Rect rect = dynamicRect(scene, camera, width_, height_, im.windowParts);
  if (rect.empty()) return frame;
  im.window = rect;
  try {
    const RenderedImage part = render(scene, camera, style);
    part.color.copyTo(frame.color(rect));
    frame.triangles = part.triangles;
  } catch (...) {
    im.window.reset();
    throw;
  }
  im.window.reset();
  return frame;
}

}  // namespace endoguide
