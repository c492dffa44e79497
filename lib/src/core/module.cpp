#include "core/module.hpp"

#include "core/vtk_module.hpp"
#include "pbvo/core/error.hpp"

#include <dlfcn.h>

#include <filesystem>

namespace pbvo::detail {

namespace {

/// An object of this library, for dladdr to name the file it was loaded from.
const int kThisLibrary = 0;

}  // namespace

void* moduleSymbol(const char* module, const char* symbol, std::string& error) {
  Dl_info self{};
  if (dladdr(&kThisLibrary, &self) == 0 || self.dli_fname == nullptr) {
    error = std::string("cannot find the folder of libpbvo to load ") + module + " from";
    return nullptr;
  }
  const std::string path =
      (std::filesystem::path(self.dli_fname).parent_path() / module).string();
  void* handle = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (handle == nullptr) {
    error = std::string("cannot load ") + module + ": " + ::dlerror();
    return nullptr;
  }
  void* entry = ::dlsym(handle, symbol);
  if (entry == nullptr) error = path + " lacks " + symbol;
  return entry;
}

const VtkReaders& vtkReaders(const std::string& path) {
  static std::string error;
  static const VtkReaders* readers = [] {
    using Entry = const VtkReaders* (*)();
    const auto entry = reinterpret_cast<Entry>(moduleSymbol(kVtkModule, kVtkModuleSymbol, error));
    return entry ? entry() : nullptr;
  }();
  if (readers == nullptr) throw Error(FileLoc{path}, error);
  return *readers;
}

}  // namespace pbvo::detail
