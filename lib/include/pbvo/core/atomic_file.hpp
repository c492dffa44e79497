/// @file atomic_file.hpp
/// @brief Writing output files so that a failure never leaves a half-written file behind.
#pragma once

#include <functional>
#include <iosfwd>
#include <string>

namespace pbvo {

/// @brief Calls `write` on a stream to a temporary file beside `path`, then renames it to `path`.
///
/// If `write` throws or the stream fails, the temporary file is removed and `path` is untouched.
/// When `path` names an existing non-regular file (/dev/stdout, /dev/null, a pipe), the data is
/// written to it directly.
/// @throws Error naming `path` when the file cannot be created, written or renamed.
void writeFileAtomically(const std::string& path, const std::function<void(std::ostream&)>& write,
                         bool binary = false);

/// @brief For writers that need a file name (OpenImageIO, OpenVDB files): calls `write` with a
/// temporary path in the folder of `path` that keeps its extension, then renames it onto `path`.
/// On an exception the temporary file is removed and `path` is untouched.
void writeFileViaTemporary(const std::string& path,
                           const std::function<void(const std::string&)>& write);

/// @brief A temporary file beside `path` for a writer that fills it over many calls (a video's
/// frames): commit() renames it onto `path`; destroyed before that, it is removed, so `path` is
/// either the whole file or untouched.
class PendingFile {
 public:
  /// @throws Error naming `path` when its folder does not exist.
  explicit PendingFile(const std::string& path);
  ~PendingFile();
  PendingFile(const PendingFile&) = delete;
  PendingFile& operator=(const PendingFile&) = delete;
  const std::string& temporary() const { return temporary_; }
  /// @throws Error naming `path` when the rename fails (the temporary file is removed).
  void commit();

 private:
  std::string path_, temporary_;
  bool committed_ = false;
};

}  // namespace pbvo
