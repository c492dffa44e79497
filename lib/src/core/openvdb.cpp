#include "core/openvdb.hpp"

#include <mutex>

#include "pbvo/core/error.hpp"

namespace pbvo {

void initializeOpenVdb() {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
}

void forEachVdbGrid(const std::string& path,
                    const std::function<void(openvdb::io::File& file, const std::string& name,
                                             const openvdb::GridBase& metadata)>& visit) {
  initializeOpenVdb();
  try {
    openvdb::io::File file(path);
    file.open(false);
    for (auto it = file.beginName(); it != file.endName(); ++it)
      visit(file, it.gridName(), *file.readGridMetadata(it.gridName()));
    file.close();
  } catch (const openvdb::Exception& e) {
    throw Error(FileLoc{path}, std::string("cannot read the OpenVDB file: ") + e.what());
  }
}

}  // namespace pbvo
