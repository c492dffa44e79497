// Evaluates a two-point PBVO through the installed pbvo package and checks it against Eq. (2)
// computed by hand; exits 1 on a mismatch.
#include <cmath>
#include <cstdio>
#include <memory>
#include <pbvo/pbvo.hpp>

int main() {
  auto points =
      std::make_shared<const pbvo::PointSet>(std::vector<pbvo::Vec3d>{{0, 0, 0}, {1, 0, 0}},
                                             std::vector<double>{1, 1}, std::vector<double>{1, 1});
  const pbvo::PointField field(pbvo::makeIndex(points, "octree"), pbvo::Kernel::parse("sk97"));
  pbvo::QueryContext ctx;
  const double v = field.value({0.5, 0, 0}, ctx);
  const double w = std::pow(1 - 0.25, 4);  // ωS at u = 0.5, twice: w_sum = 0.63 < 1, η = 1
  const double expected = 2 * w;
  std::printf("pbvo %s consumer: V(0.5, 0, 0) = %.17g (expected %.17g)\n", PBVO_VERSION_STRING, v,
              expected);
  return std::fabs(v - expected) < 1e-15 ? 0 : 1;
}
