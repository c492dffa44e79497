// libFuzzer harness: the CVG term language (union(a, blend(b, c)) ...).
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "scene/term.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const pbvo::detail::Term t = pbvo::detail::parseTerm(text, pbvo::FileLoc{"fuzz", 1, 1}, 256);
    std::vector<const pbvo::detail::Term*> refs;
    pbvo::detail::collectRefs(t, refs);
  } catch (const pbvo::Error&) {
  }
  return 0;
}
