#include "pbvo/core/coordinates.hpp"

#include <cmath>

#include "pbvo/core/error.hpp"
#include "pbvo/core/format.hpp"

namespace pbvo {

BoxMap::BoxMap(const Box3d& from, const Box3d& to) : from_(from), to_(to) {
  for (const Box3d* b : {&from, &to})
    for (int a = 0; a < 3; ++a)
      if (!(std::isfinite(b->lo[a]) && std::isfinite(b->hi[a]) && b->lo[a] < b->hi[a]))
        throw Error("box [" + formatDouble(b->lo[a]) + ", " + formatDouble(b->hi[a]) +
                    "] on axis " + std::string(1, "xyz"[a]) + " must be finite with lo < hi");
  for (int a = 0; a < 3; ++a) {
    // Same extents give exactly 1, so that a default world box maps onto its data box exactly.
    const double f = from.hi[a] - from.lo[a], t = to.hi[a] - to.lo[a];
    scale_[a] = f == t ? 1.0 : t / f;
  }
  identity_ = from == to;
}

}  // namespace pbvo
