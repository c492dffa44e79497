// Test support: a video (or an image file) decoded by FFmpeg's libraries, independently of pbvo's
// encoder, into 8-bit RGB frames, with what its container says of the stream.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace pbvo::test {

struct DecodedVideo {
  int width = 0, height = 0;
  int rateNum = 0, rateDen = 0;  ///< the stream's frame rate (FFmpeg's r_frame_rate)
  std::string codec;             ///< FFmpeg's decoder name ("h264", "vp9", "png")
  bool bt709 = false, limitedRange = false;  ///< the stream's colour tags
  std::vector<std::vector<std::uint8_t>> frames;  ///< RGB triplets, top row first
  std::vector<double> seconds;                    ///< each frame's presentation time
};

/// Every frame of `path`, converted to RGB with the matrix and range the stream is tagged with
/// (BT.601 when it is untagged). Throws std::runtime_error on a decoding error.
DecodedVideo decodeVideo(const std::string& path);

/// The PSNR of b against a in dB over all samples (infinity when equal).
double psnr(const std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b);

}  // namespace pbvo::test
