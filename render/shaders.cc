#include "render/shaders.h"

namespace endoguide {

// Lit per vertex (the mesh is finer than the pixels it covers): mode 0
// tissue under the headlight (or a light at the camera without falloff);
// mode 1 translucent, multiplied into the picture (order free).
const char* const kAirwayVs = R"(#version 450 core
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 nrm;
uniform mat4 viewProj;
uniform vec3 eye;
uniform vec3 viewDir;
uniform int ortho;
uniform int mode;
uniform int headlight;
uniform float lightDistance;
out vec3 vcolor;
void main() {
  gl_Position = viewProj * vec4(pos, 1);
  vec3 l = ortho == 1 ? -viewDir : eye - pos;
  float d = length(l);
  float ndl = abs(dot(nrm, l)) / max(d, 1e-6);
  if (mode == 0) {
    // Tone-map the light, not the colour, so the tissue keeps its hue.
    vec3 tissue = vec3(0.90, 0.46, 0.40);
    float fall = headlight == 1 ? min(lightDistance * lightDistance / (d * d), 3.0) : 1.0;
    float ambient = headlight == 1 ? 0.0 : 0.15;
    float light = pow(1.0 - exp(-1.6 * (ambient + 0.85 * ndl) * fall), 1.0 / 2.2);
    float gloss = 0.25 * pow(ndl, 24.0) * min(fall, 1.0);
    vcolor = min(tissue * light + vec3(gloss), vec3(1.0));
  } else {
    float rim = 1.0 - ndl;
    float a = 0.05 + 0.6 * rim * rim * rim;
    vcolor = mix(vec3(1.0), vec3(0.78, 0.42, 0.40), a);
  }
})";

const char* const kAirwayFs = R"(#version 450 core
in vec3 vcolor;
out vec4 color;
void main() { color = vec4(vcolor, 1.0); })";

const char* const kInstanceVs = R"(#version 450 core
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 nrm;
layout(location = 2) in mat4 model;
layout(location = 6) in vec4 icolor;
layout(location = 7) in vec4 params;
uniform mat4 viewProj;
out vec3 wpos;
out vec3 wnrm;
out vec3 lpos;
out vec3 lnrm;
out vec4 vcolor;
out vec4 vparams;
void main() {
  vec4 w = model * vec4(pos, 1);
  wpos = w.xyz;
  wnrm = mat3(model) * nrm;
  lpos = pos;
  lnrm = nrm;
  vcolor = icolor;
  vparams = params;
  gl_Position = viewProj * w;
})";

// params.x > 0: the white line along the link's local +x side.
const char* const kInstanceFs = R"(#version 450 core
in vec3 wpos;
in vec3 wnrm;
in vec3 lpos;
in vec3 lnrm;
in vec4 vcolor;
in vec4 vparams;
uniform vec3 eye;
uniform vec3 viewDir;
uniform int ortho;
uniform int headlight;
uniform float lightDistance;
uniform float alphaScale;
out vec4 color;
void main() {
  vec3 n = normalize(wnrm);
  vec3 l = ortho == 1 ? -viewDir : eye - wpos;
  float d = length(l);
  l /= max(d, 1e-6);
  float ndl = abs(dot(n, l));
  vec3 base = vcolor.rgb;
  if (vparams.x > 0.0 && abs(lnrm.z) < 0.5 && lpos.x > 0.0 && abs(lpos.y) < 0.2) base = vec3(1.0);
  float fall = headlight == 1 ? min(lightDistance * lightDistance / (d * d), 6.0) : 1.0;
  vec3 c = (base * (0.25 + 0.75 * ndl) + vec3(0.3) * pow(ndl, 40.0)) * fall;
  color = vec4(min(c, vec3(1.0)), vcolor.a * alphaScale);
})";

const char* const kLineVs = R"(#version 450 core
layout(location = 0) in vec3 pos;
uniform mat4 viewProj;
void main() { gl_Position = viewProj * vec4(pos, 1); })";

const char* const kLineFs = R"(#version 450 core
uniform vec4 lineColor;
out vec4 color;
void main() { color = lineColor; })";

}  // namespace endoguide
