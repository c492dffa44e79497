// The render-mode registry: the names of RenderSpec::Mode (their integrators are the renderer's).
#include "pbvo/scene/render_spec.hpp"

#include "pbvo/core/error.hpp"

namespace pbvo {

const Registry<RenderModeRow>& renderModes() {
  static const Registry<RenderModeRow> registry(
      "render mode",
      {{"dvr", "direct volume rendering, samples composited front to back", RenderSpec::Mode::Dvr},
       {"iso", "direct iso-surface rendering, the first crossing of O = iso, shaded",
        RenderSpec::Mode::Iso},
       {"project", "column integrals of a point object's field along the rays, colour-mapped",
        RenderSpec::Mode::Project, true}});
  return registry;
}

const std::vector<std::string>& renderModeNames() {
  return renderModes().names();
}

std::optional<RenderSpec::Mode> parseRenderMode(std::string_view name) {
  if (const RenderModeRow* row = renderModes().find(name)) return row->mode;
  return std::nullopt;
}

std::string_view toString(RenderSpec::Mode mode) {
  for (const RenderModeRow& row : renderModes())
    if (row.mode == mode) return row.name;
  throw Error("render: mode " + std::to_string(static_cast<int>(mode)) + " has no registry row");
}

}  // namespace pbvo
