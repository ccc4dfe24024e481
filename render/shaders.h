#pragma once
// The renderer's GLSL 4.50 sources: airway (plain: lit per vertex, opaque
// tissue under the headlight, or translucent; wet: lit per fragment),
// instanced links and spheres, lines (FXAA runs on the CPU: render/fxaa.h).
namespace endoguide {

extern const char* const kAirwayVs;
extern const char* const kAirwayFs;
extern const char* const kWetVs;
extern const char* const kWetFs;
extern const char* const kWetRinglessVs;  // the wet look without cartilage rings (smaller bronchi)
extern const char* const kWetRinglessFs;
extern const char* const kInstanceVs;
extern const char* const kInstanceFs;
extern const char* const kLineVs;
extern const char* const kLineFs;

}  // namespace endoguide
