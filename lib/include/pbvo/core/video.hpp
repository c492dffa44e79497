/// @file video.hpp
/// @brief Movies: rendered frames encoded into a video file through FFmpeg's libraries
/// (libavcodec, libavformat, libswscale), in a module loaded when the first video is written.
///
/// Each frame is the PNG's colour (compositeRgb8, image.hpp) converted to Y'CbCr 4:2:0 with the
/// BT.709 matrix in limited range, the stream tagged so (primaries BT.709, transfer sRGB), which
/// players and browsers show as the PNG within the codec's loss. Containers and codecs:
/// - `.mp4`, `.mov`, `.mkv`: H.264 (libx264, preset medium), quality = CRF, default 16;
/// - `.webm`: VP9 (libvpx-vp9, constant quality, row multithreading), quality = CRF, default 24.
/// 4:2:0 needs an even width and height. The file is written beside `path` and renamed onto it
/// when finished (PendingFile, atomic_file.hpp): an interrupted movie leaves no file behind.
#pragma once

#include <memory>
#include <string>

#include "pbvo/core/color.hpp"
#include "pbvo/core/image.hpp"

namespace pbvo {

/// @brief How a video is encoded. Unset fields take the defaults of the file's container.
struct VideoSettings {
  double rate = 24;    ///< frames per second, in (0, 1000]
  int quality = -1;    ///< CRF: 0 (lossless for H.264) to 51 (H.264) or 63 (VP9); -1: default
  std::string codec;   ///< "h264" or "vp9"; empty: by the file's extension
};

/// @brief Whether `path` names a video (by extension: .mp4, .mov, .mkv, .webm).
bool namesVideo(const std::string& path);

/// @brief Encodes frames of one size into a video file, in order (see the file comment).
class VideoWriter {
 public:
  /// @throws Error naming `path`: an unknown container or codec, an odd or zero size, a bad rate
  /// or quality, a missing folder, or FFmpeg's reason (the module or encoder cannot be loaded).
  VideoWriter(const std::string& path, int width, int height, const VideoSettings& settings);
  ~VideoWriter();  ///< unfinished: the partial file is removed
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  /// @brief Appends one frame, composited over `background` as a PNG is.
  /// @throws Error naming the file for another size or an encoder error.
  void add(const Image& image, const Rgbd& background);
  /// @brief Flushes the encoder, writes the container's index and renames the file onto `path`.
  void finish();
  /// @brief The codec chosen ("h264" or "vp9") and the CRF used.
  const std::string& codec() const;
  int quality() const;
  int framesWritten() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace pbvo
