#pragma once
// The renderer's GLSL 4.50 sources: airway (lit per vertex; opaque tissue
// under the headlight, or translucent), instanced links and spheres, lines.
namespace endoguide {

extern const char* const kAirwayVs;
extern const char* const kAirwayFs;
extern const char* const kInstanceVs;
extern const char* const kInstanceFs;
extern const char* const kLineVs;
extern const char* const kLineFs;

}  // namespace endoguide
