// The integrator of each render mode. The modes and their names are the scene floor's registry
// (renderModes(), render_spec.hpp); this table adds what the renderer makes for each, and is
// checked against that registry on first use: one factory for every ray-marched mode, none for
// another (an object-order mode, RenderModeRow::objectOrder, is drawn by its own loop).
// A new mode is its value in RenderSpec::Mode, its row in renderModes() (render_spec.cpp), its
// integrator in a file of its own (a LatticeIntegrator, integrator.hpp) listed in
// lib/CMakeLists.txt, and its row here.
#include <algorithm>
#include <array>
#include <string>

#include "pbvo/core/error.hpp"
#include "render/integrator.hpp"

namespace pbvo {

// Each defined in its integrator's file.
std::unique_ptr<Integrator> makeDvrIntegrator(const IntegratorSetup& setup);
std::unique_ptr<Integrator> makeIsoIntegrator(const IntegratorSetup& setup);

namespace {

struct IntegratorRow {
  RenderSpec::Mode mode;
  std::unique_ptr<Integrator> (*make)(const IntegratorSetup&);
};

constexpr std::array kIntegrators{
    IntegratorRow{RenderSpec::Mode::Dvr, makeDvrIntegrator},
    IntegratorRow{RenderSpec::Mode::Iso, makeIsoIntegrator},
};

const IntegratorRow* findIntegrator(RenderSpec::Mode mode) {
  const auto row = std::find_if(kIntegrators.begin(), kIntegrators.end(),
                                [&](const IntegratorRow& r) { return r.mode == mode; });
  return row == kIntegrators.end() ? nullptr : &*row;
}

// Throws unless every ray-marched mode of the registry has exactly one integrator and the table
// no other (object-order modes have none: render() hands them to renderProjection).
bool checkComplete() {
  std::size_t rayMarched = 0;
  for (const RenderModeRow& m : renderModes()) {
    if (m.objectOrder) continue;
    ++rayMarched;
    if (!findIntegrator(m.mode))
      throw Error("render: mode '" + m.name + "' has no integrator (kIntegrators)");
  }
  if (kIntegrators.size() != rayMarched)
    throw Error("render: kIntegrators has " + std::to_string(kIntegrators.size()) + " rows for " +
                std::to_string(rayMarched) + " ray-marched render modes");
  return true;
}

}  // namespace

std::unique_ptr<Integrator> makeIntegrator(const IntegratorSetup& setup) {
  [[maybe_unused]] static const bool complete = checkComplete();
  const IntegratorRow* row = findIntegrator(setup.render.mode);
  if (!row)
    throw Error("render: mode " + std::to_string(static_cast<int>(setup.render.mode)) +
                " has no integrator");
  return row->make(setup);
}

}  // namespace pbvo
