// The render modes: one table row per RenderSpec::Mode with its name and its integrator. The
// scene loader and cvg-render take the names from here (parseRenderMode, renderModeNames).
// A new mode is its value in RenderSpec::Mode (scene.hpp), its integrator in a file of its own
// (a LatticeIntegrator, integrator.hpp) listed in lib/CMakeLists.txt, and its row here.
#include <array>
#include <string>

#include "core/row_names.hpp"
#include "pbvo/core/error.hpp"
#include "render/integrator.hpp"

namespace pbvo {

// Each defined in its integrator's file.
std::unique_ptr<Integrator> makeDvrIntegrator(const IntegratorSetup& setup);
std::unique_ptr<Integrator> makeIsoIntegrator(const IntegratorSetup& setup);

namespace {

struct RenderMode {
  RenderSpec::Mode mode;
  std::string_view name;
  std::unique_ptr<Integrator> (*makeIntegrator)(const IntegratorSetup&);
};

constexpr std::array kRenderModes{
    RenderMode{RenderSpec::Mode::Dvr, "dvr", makeDvrIntegrator},
    RenderMode{RenderSpec::Mode::Iso, "iso", makeIsoIntegrator},
};

// The table is indexed by the enum's value.
constexpr bool rowsInDeclarationOrder() {
  for (std::size_t i = 0; i < kRenderModes.size(); ++i)
    if (static_cast<std::size_t>(kRenderModes[i].mode) != i) return false;
  return true;
}
static_assert(rowsInDeclarationOrder(),
              "kRenderModes: one row per RenderSpec::Mode, in declaration order");

const RenderMode& row(RenderSpec::Mode mode) {
  const auto i = static_cast<std::size_t>(mode);
  if (i >= kRenderModes.size())
    throw Error("render: mode " + std::to_string(i) + " has no row in kRenderModes");
  return kRenderModes[i];
}

}  // namespace

const std::vector<std::string>& renderModeNames() {
  static const std::vector<std::string> names = detail::rowNames(kRenderModes);
  return names;
}

std::optional<RenderSpec::Mode> parseRenderMode(std::string_view name) {
  for (const RenderMode& m : kRenderModes)
    if (m.name == name) return m.mode;
  return std::nullopt;
}

std::string_view toString(RenderSpec::Mode mode) {
  return row(mode).name;
}

std::unique_ptr<Integrator> makeIntegrator(const IntegratorSetup& setup) {
  return row(setup.render.mode).makeIntegrator(setup);
}

}  // namespace pbvo
