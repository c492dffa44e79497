#include "pbvo/core/atomic_file.hpp"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "pbvo/core/error.hpp"

namespace pbvo {

namespace {

// ".NAME.tmp-PID-N.EXT" beside `path`, EXT everything from the name's first dot (".nii.gz"):
// hidden, unique, and with the same endings so that writers choosing the format by them still
// see it.
std::string temporaryPathFor(const std::string& path) {
  static std::atomic<unsigned> counter{0};
  const std::filesystem::path p(path);
  const std::string file = p.filename().string();
  const std::size_t dot = file.find('.', 1);
  const std::string stem = file.substr(0, dot), ext = dot == std::string::npos ? "" : file.substr(dot);
  const std::string name = "." + stem + ".tmp-" + std::to_string(::getpid()) + "-" +
                           std::to_string(counter++) + ext;
  return (p.parent_path() / name).string();
}

// A file in a folder that does not exist is refused naming the file and the folder (not the
// temporary file a writer would fail to create there).
void checkFolder(const std::string& path) {
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  std::error_code ec;
  if (!folder.empty() && !std::filesystem::is_directory(folder, ec))
    throw Error(FileLoc{path}, "cannot create the file: the folder '" + folder.string() +
                                   "' does not exist");
}

void discardTemporary(const std::string& temporary) noexcept {
  std::remove(temporary.c_str());
}

void commitTemporary(const std::string& temporary, const std::string& path) {
  if (std::rename(temporary.c_str(), path.c_str()) != 0) {
    const int err = errno;
    discardTemporary(temporary);
    throw Error(FileLoc{path}, std::string("cannot write the file: ") + std::strerror(err));
  }
}

}  // namespace

void writeFileAtomically(const std::string& path, const std::function<void(std::ostream&)>& write,
                         bool binary) {
  const auto mode = binary ? std::ios::out | std::ios::binary : std::ios::out;
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (!ec && std::filesystem::exists(status) && !std::filesystem::is_regular_file(status)) {
    // A device or pipe such as /dev/stdout or /dev/null: nothing to replace, write straight to it
    // (renaming a temporary onto it would replace the device node itself).
    std::ofstream os(path, mode);
    if (!os) throw Error(FileLoc{path}, "cannot open for writing");
    write(os);
    os.flush();
    if (!os) throw Error(FileLoc{path}, "write failed");
    return;
  }
  checkFolder(path);
  const std::string tmp = temporaryPathFor(path);
  {
    std::ofstream os(tmp, mode);
    if (!os) {
      const int err = errno;
      throw Error(FileLoc{path}, std::string("cannot create the file: ") + std::strerror(err));
    }
    try {
      write(os);
      os.flush();
    } catch (...) {
      os.close();
      discardTemporary(tmp);
      throw;
    }
    if (!os) {
      os.close();
      discardTemporary(tmp);
      throw Error(FileLoc{path}, "write failed (disk full?)");
    }
  }
  commitTemporary(tmp, path);
}

void writeFileViaTemporary(const std::string& path,
                           const std::function<void(const std::string&)>& write) {
  checkFolder(path);
  const std::string tmp = temporaryPathFor(path);
  try {
    write(tmp);
  } catch (...) {
    discardTemporary(tmp);
    throw;
  }
  commitTemporary(tmp, path);
}

PendingFile::PendingFile(const std::string& path) : path_(path) {
  checkFolder(path);
  temporary_ = temporaryPathFor(path);
}

PendingFile::~PendingFile() {
  if (!committed_) discardTemporary(temporary_);
}

void PendingFile::commit() {
  committed_ = true;  // commitTemporary removes the temporary file if the rename fails
  commitTemporary(temporary_, path_);
}

}  // namespace pbvo
