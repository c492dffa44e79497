#include <array>
#include <utility>

#include "pbvo/scene.hpp"

namespace pbvo {

namespace {
// Indexed by the enum's value; the static_assert keeps the table and RenderSpec::Mode in step.
constexpr std::array<std::pair<RenderSpec::Mode, std::string_view>, 2> kModes{{
    {RenderSpec::Mode::Dvr, "dvr"},
    {RenderSpec::Mode::Iso, "iso"},
}};
static_assert(static_cast<std::size_t>(RenderSpec::Mode::Iso) + 1 == kModes.size());
}  // namespace

const std::vector<std::string>& renderModeNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (const auto& m : kModes)
      v.emplace_back(m.second);
    return v;
  }();
  return names;
}

std::optional<RenderSpec::Mode> parseRenderMode(std::string_view name) {
  for (const auto& [mode, n] : kModes)
    if (n == name) return mode;
  return std::nullopt;
}

std::string_view toString(RenderSpec::Mode mode) {
  return kModes[static_cast<std::size_t>(mode)].second;
}

}  // namespace pbvo
