#include "render/shaders.h"

#include <string>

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
uniform float pushMm;  // depth only: pushed back along the eye ray (the coarse level's seams)
out vec3 vcolor;
void main() {
  gl_Position = viewProj * vec4(pushMm > 0.0 ? pos + pushMm * normalize(pos - eye) : pos, 1);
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

// The wet look (issue 13), lit per fragment in linear light: Blinn-Phong
// highlight from the headlight (at the eye, so the half vector is the light
// direction), red light wrapping further round than green and blue (a
// subsurface-like warm tint), value-noise colour variation and fine
// vessel-like lines, cartilage rings as a bump along the branch axis
// (`ring`: axis times weight, arc length; render/cartilage_rings), the
// headlight's falloff, the scope's vignetting, then gamma 2.2.
namespace {

// Value noise on a hashed integer lattice, shared by the wet look's two
// stages (the vertex shader's blotches, the fragment shader's vessels). The
// hash is the fraction of the product of the three scrambled coordinates (no
// extra factor of their sum: 3 instructions fewer a lattice corner, 16 a
// noise, 4.4 M instructions a 512 x 512 real-tree frame; the same kind of
// pattern, other lines).
const char* const kValueNoise = R"(
float hash(vec3 p) {
  p = fract(p * 0.3183099 + 0.1) * 17.0;
  return fract(p.x * p.y * p.z);
}
float vnoise(vec3 x) {
  vec3 i = floor(x), f = fract(x);
  f = f * f * (3.0 - 2.0 * f);
  return mix(mix(mix(hash(i), hash(i + vec3(1, 0, 0)), f.x),
                 mix(hash(i + vec3(0, 1, 0)), hash(i + vec3(1, 1, 0)), f.x), f.y),
             mix(mix(hash(i + vec3(0, 0, 1)), hash(i + vec3(1, 0, 1)), f.x),
                 mix(hash(i + vec3(0, 1, 1)), hash(i + vec3(1, 1, 1)), f.x), f.y), f.z);
}
)";

// "#version" first, RINGS (1: the stage draws cartilage rings), the noise, the stage's own code.
std::string withNoise(const char* stage, bool rings = true) {
  return std::string("#version 450 core\n#define RINGS ") + (rings ? "1" : "0") + "\n" +
         kValueNoise + stage;
}

}  // namespace

const char* const kWetVsSource = R"(
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 nrm;
#if RINGS
layout(location = 2) in vec4 ring;
out vec4 vring;
#endif
uniform mat4 viewProj;
uniform vec3 eye;
uniform float pushMm;  // depth only: pushed back along the eye ray (the coarse level's seams)
out vec3 wpos;
out vec3 wnrm;
out float vblotch;
void main() {
  gl_Position = viewProj * vec4(pushMm > 0.0 ? pos + pushMm * normalize(pos - eye) : pos, 1);
  wpos = pos;
  wnrm = nrm;
#if RINGS
  vring = ring;
#endif
  // The ~3 mm colour blotches, per vertex (the mesh is far finer: 0.5-1 mm).
  vblotch = vnoise(pos * 0.35);
})";
const std::string kWetVsText = withNoise(kWetVsSource),
                  kWetRinglessVsText = withNoise(kWetVsSource, false);
const char* const kWetVs = kWetVsText.c_str();
const char* const kWetRinglessVs = kWetRinglessVsText.c_str();

const char* const kWetFsSource = R"(
in vec3 wpos;
in vec3 wnrm;
#if RINGS
in vec4 vring;
#endif
in float vblotch;
uniform vec3 eye;
uniform vec3 viewDir;
uniform int ortho;
uniform int headlight;
uniform float lightDistance;
uniform float ringPeriod;
uniform vec2 viewport;
out vec4 color;
// cos and sin of 2 pi t: Taylor polynomials in u = fract(t) - 1/2 (|error| < 1.1e-4;
// llvmpipe's cos and sin reduce the range at length).
vec2 cosSin2Pi(float t) {
  float u = fract(t) - 0.5, v = u * u;
  float c = 1.0 + v * (-19.7392088 + v * (64.9393940 + v * (-85.4568172 + v * (60.2446087 + v * (-26.4262377 + v * 7.90353442)))));
  float s = u * (6.28318531 + v * (-41.3417022 + v * (81.6052492 + v * (-76.7058597 + v * (42.0586939 + v * (-15.0946425 + v * 3.81995775))))));
  return -vec2(c, s);
}
// x^(1/2.2) for x in [0, 1] as x^(1/4 + 1/8 + 1/16 + 1/64 + 1/1024) (exponent 0.4541 for
// 0.4545: under 0.1 grey levels off): square roots are one instruction, pow is two
// polynomials.
vec3 gammaEncode(vec3 x) {
  vec3 a = sqrt(sqrt(x)), b = sqrt(a), c = sqrt(b), d = sqrt(sqrt(c));
  return a * b * c * d * sqrt(sqrt(sqrt(sqrt(d))));
}
void main() {
  vec3 l = ortho == 1 ? -viewDir : eye - wpos;
  float d = length(l);
  l /= max(d, 1e-6);
  vec3 n = normalize(wnrm);
  if (dot(n, l) < 0.0) n = -n;  // the inner wall faces the camera
  // Cartilage: a raised band every ringPeriod mm, its slope tilting the normal along the axis
  // (only where rings are; llvmpipe runs both sides of a branch, so the bronchi beyond the
  // main ones are drawn by the program compiled without: RINGS 0).
  float ridge = 0.0;
#if RINGS
  float w = length(vring.xyz);
  if (w > 0.0) {
    vec3 axis = vring.xyz / w;
    vec2 cs = cosSin2Pi(vring.w / ringPeriod);
    float cp = 0.5 + 0.5 * cs.x;
    ridge = w * cp * cp;
    float slope = -w * 0.7 * cp * cs.y;
    n = normalize(n - slope * (axis - dot(axis, n) * n));
  }
#endif
  // Mucosa colour (linear): blotches of ~3 mm, paler over cartilage, fine dark-red vessels.
  float blotch = vblotch;
  vec3 albedo = mix(vec3(0.62, 0.12, 0.09), vec3(0.80, 0.25, 0.19), blotch);
  albedo = mix(albedo, vec3(0.85, 0.55, 0.45), 0.5 * ridge);
  float vein = vnoise(wpos * 0.8 + vec3(3.1)) + 0.5 * vnoise(wpos * 2.3);
  // The vessel line box-filtered over the pixel: wider by the noise's change
  // across it, fainter by as much (far walls would speckle otherwise).
  float fw = fwidth(vein);
  float line = (1.0 - smoothstep(0.0, 0.03 + fw, abs(vein - 0.75))) * 0.03 / (0.03 + fw);
  albedo = mix(albedo, vec3(0.30, 0.015, 0.02), 0.6 * line);
  float ndl = max(dot(n, l), 0.0);
  vec3 wrap = vec3(0.45, 0.12, 0.08);
  float fall = headlight == 1 ? min(lightDistance * lightDistance / (d * d), 3.0) : 1.0;
  float ambient = headlight == 1 ? 0.0 : 0.15;
  vec3 c = albedo * ((vec3(ndl) + wrap) / (1.0 + wrap) * fall + ambient);
  // Tone map by the brightest channel, so that near walls keep their hue.
  float peak = max(c.r, max(c.g, c.b));
  c *= (1.0 - exp(-1.6 * peak)) / max(peak, 1e-6);
  // The wet highlight: small and sharp, with a faint sheen around it.
  // ndl^220 and ndl^12 by squaring (pow is two polynomials in llvmpipe).
  float n2 = ndl * ndl, n4 = n2 * n2, n8 = n4 * n4, n16 = n8 * n8, n32 = n16 * n16;
  float n64 = n32 * n32, n128 = n64 * n64;
  c += vec3(0.85 * (n128 * n64 * n16 * n8 * n4) + 0.05 * (n8 * n4)) * min(fall, 1.2);
  vec2 q = gl_FragCoord.xy / viewport * 2.0 - 1.0;
  c = min(c * (1.0 - 0.22 * dot(q, q)), vec3(1.0));
  color = vec4(gammaEncode(c), 1.0);
})";
const std::string kWetFsText = withNoise(kWetFsSource),
                  kWetRinglessFsText = withNoise(kWetFsSource, false);
const char* const kWetFs = kWetFsText.c_str();
const char* const kWetRinglessFs = kWetRinglessFsText.c_str();

const char* const kInstanceVs = R"(#version 450 core
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 nrm;
layout(location = 2) in mat4 model;
layout(location = 6) in vec4 icolor;
layout(location = 7) in vec4 params;
uniform mat4 viewProj;
uniform vec4 clipPlane;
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
  gl_ClipDistance[0] = dot(clipPlane, vec4(w.xyz, 1.0));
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
