// Render mode project (project.cpp): column integrals of a point object's field, drawn object
// by object, and their colour map. Private to the renderer.
#pragma once

#include "pbvo/render/render.hpp"

namespace pbvo {

/// The image of column integrals (Image::column, rgba their colour map) of render(); `strata`
/// per axis as the tile loop takes them. @throws Error as Scene::projectionSource,
/// RenderCancelled.
Image renderProjection(const Scene& scene, const RenderSettings& settings, int strata,
                       RenderStats* stats);

}  // namespace pbvo
