// The interface between libpbvo and the video module (libpbvo_video.so), which alone links
// FFmpeg's libraries: with their codecs (x264, x265, libvpx, libaom, ...) about 120 shared
// libraries that a process rendering stills should not load. Private to core/.
#pragma once

#include <string>

namespace pbvo::detail {

/// What the module encodes: an 8-bit RGB frame size, the codec's FFmpeg encoder name
/// ("libx264", "libvpx-vp9"), its CRF, and the rate as a fraction of frames per second.
struct VideoParams {
  int width = 0, height = 0;
  std::string encoder;
  int crf = 0;
  int rateNum = 24, rateDen = 1;
};

struct VideoStream;

/// The module's functions; each returns "" or FFmpeg's reason. open writes `file` (the
/// container by its extension), add takes width × height RGB triplets (rows of 3·width bytes,
/// top first), finish flushes and writes the trailer; close frees the stream, finished or not.
struct VideoCodec {
  std::string (*open)(const std::string& file, const VideoParams& params, VideoStream** out);
  std::string (*add)(VideoStream* stream, const unsigned char* rgb);
  std::string (*finish)(VideoStream* stream);
  void (*close)(VideoStream* stream);
};

/// The module's one export: its functions.
inline constexpr const char* kVideoModuleSymbol = "pbvo_video_codec";
inline constexpr const char* kVideoModule = "libpbvo_video.so";

}  // namespace pbvo::detail
