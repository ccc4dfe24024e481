#pragma once
// Pictures of the instrument at one insertion depth: the shapes from the
// instrument model, and where the scope got stuck if it cannot get there.
#include <string>

#include "model/instrument/instrument_model.h"
#include "render/camera.h"
#include "render/render_settings.h"

namespace endoguide {

// The tip camera's field of view: the render section's, else the spec's, else 120 deg.
double tipFovDeg(const RenderSettings& settings, const EndoscopeSpec& spec);

// A box around the shapes and the lesion with a margin (mm), for external cameras.
Eigen::AlignedBox3d sceneBox(const std::vector<InstrumentShape>& shapes,
                             const std::optional<Lesion>& lesion, double marginMm = 20);

}  // namespace endoguide
