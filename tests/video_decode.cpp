#include "video_decode.hpp"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libswscale/swscale.h>
}

#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>

namespace pbvo::test {

namespace {

void check(int err, const std::string& what) {
  if (err >= 0) return;
  char text[AV_ERROR_MAX_STRING_SIZE] = {};
  av_strerror(err, text, sizeof text);
  throw std::runtime_error(what + ": " + text);
}

struct Decoder {
  AVFormatContext* format = nullptr;
  AVCodecContext* codec = nullptr;
  AVFrame* frame = av_frame_alloc();
  AVPacket* packet = av_packet_alloc();
  SwsContext* scale = nullptr;
  ~Decoder() {
    sws_freeContext(scale);
    av_packet_free(&packet);
    av_frame_free(&frame);
    avcodec_free_context(&codec);
    avformat_close_input(&format);
  }
};

// The decoder's frames so far into `out`, as RGB.
void receive(Decoder& d, AVRational timeBase, DecodedVideo& out) {
  for (;;) {
    const int err = avcodec_receive_frame(d.codec, d.frame);
    if (err == AVERROR(EAGAIN) || err == AVERROR_EOF) return;
    check(err, "decoding");
    const AVFrame& f = *d.frame;
    d.scale = sws_getCachedContext(d.scale, f.width, f.height, static_cast<AVPixelFormat>(f.format),
                                   f.width, f.height, AV_PIX_FMT_RGB24,
                                   SWS_BICUBIC | SWS_ACCURATE_RND | SWS_FULL_CHR_H_INT, nullptr,
                                   nullptr, nullptr);
    if (d.scale == nullptr) throw std::runtime_error("no conversion to RGB");
    const int* matrix = sws_getCoefficients(out.bt709 ? SWS_CS_ITU709 : SWS_CS_DEFAULT);
    sws_setColorspaceDetails(d.scale, matrix, out.limitedRange ? 0 : 1, matrix, 1, 0, 1 << 16,
                             1 << 16);
    std::vector<std::uint8_t> rgb(static_cast<std::size_t>(f.width) * f.height * 3);
    std::uint8_t* planes[1] = {rgb.data()};
    const int stride[1] = {3 * f.width};
    sws_scale(d.scale, f.data, f.linesize, 0, f.height, planes, stride);
    out.frames.push_back(std::move(rgb));
    out.seconds.push_back(static_cast<double>(f.best_effort_timestamp) * av_q2d(timeBase));
  }
}

}  // namespace

DecodedVideo decodeVideo(const std::string& path) {
  Decoder d;
  check(avformat_open_input(&d.format, path.c_str(), nullptr, nullptr), path);
  check(avformat_find_stream_info(d.format, nullptr), path);
  const AVCodec* decoder = nullptr;
  const int index = av_find_best_stream(d.format, AVMEDIA_TYPE_VIDEO, -1, -1, &decoder, 0);
  check(index, path + ": no video stream");
  const AVStream& stream = *d.format->streams[index];
  DecodedVideo out;
  out.width = stream.codecpar->width;
  out.height = stream.codecpar->height;
  out.rateNum = stream.r_frame_rate.num;
  out.rateDen = stream.r_frame_rate.den;
  out.codec = decoder->name;
  out.bt709 = stream.codecpar->color_space == AVCOL_SPC_BT709;
  out.limitedRange = stream.codecpar->color_range == AVCOL_RANGE_MPEG;
  d.codec = avcodec_alloc_context3(decoder);
  check(avcodec_parameters_to_context(d.codec, stream.codecpar), path);
  check(avcodec_open2(d.codec, decoder, nullptr), path);
  while (av_read_frame(d.format, d.packet) >= 0) {
    if (d.packet->stream_index == index) check(avcodec_send_packet(d.codec, d.packet), path);
    av_packet_unref(d.packet);
    receive(d, stream.time_base, out);
  }
  check(avcodec_send_packet(d.codec, nullptr), path);
  receive(d, stream.time_base, out);
  return out;
}

double psnr(const std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b) {
  if (a.size() != b.size() || a.empty()) throw std::runtime_error("psnr: sizes differ");
  double sum = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double e = static_cast<double>(a[i]) - b[i];
    sum += e * e;
  }
  if (sum == 0) return std::numeric_limits<double>::infinity();
  return 10 * std::log10(255.0 * 255.0 / (sum / static_cast<double>(a.size())));
}

}  // namespace pbvo::test
