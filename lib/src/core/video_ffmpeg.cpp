// The video module: FFmpeg's libraries behind the interface of video_codec.hpp.
extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}

#include <string>

#include "core/video_codec.hpp"

namespace pbvo::detail {

struct VideoStream {
  AVFormatContext* format = nullptr;
  AVCodecContext* codec = nullptr;
  AVStream* stream = nullptr;
  AVFrame* frame = nullptr;
  AVPacket* packet = nullptr;
  SwsContext* scale = nullptr;
  std::int64_t next = 0;  // the next frame's presentation time, in frames
};

}  // namespace pbvo::detail

namespace {

using pbvo::detail::VideoParams;
using pbvo::detail::VideoStream;

std::string reason(const char* what, int err) {
  char text[AV_ERROR_MAX_STRING_SIZE] = {};
  av_strerror(err, text, sizeof text);
  return std::string(what) + ": " + text;
}

// The encoder with its options: constant quality, BT.709 limited-range 4:2:0 tagged as sRGB.
std::string openEncoder(VideoStream& v, const VideoParams& p) {
  const AVCodec* encoder = avcodec_find_encoder_by_name(p.encoder.c_str());
  if (encoder == nullptr) return "this FFmpeg has no encoder " + p.encoder;
  v.codec = avcodec_alloc_context3(encoder);
  if (v.codec == nullptr) return "out of memory";
  AVCodecContext& c = *v.codec;
  c.width = p.width;
  c.height = p.height;
  c.framerate = AVRational{p.rateNum, p.rateDen};
  c.time_base = AVRational{p.rateDen, p.rateNum};
  c.pix_fmt = AV_PIX_FMT_YUV420P;
  c.color_range = AVCOL_RANGE_MPEG;
  c.colorspace = AVCOL_SPC_BT709;
  c.color_primaries = AVCOL_PRI_BT709;
  c.color_trc = AVCOL_TRC_IEC61966_2_1;
  c.bit_rate = 0;  // constant quality: VP9's CRF mode needs a zero target rate
  c.thread_count = 0;
  if (v.format->oformat->flags & AVFMT_GLOBALHEADER) c.flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  AVDictionary* options = nullptr;
  av_dict_set_int(&options, "crf", p.crf, 0);
  if (p.encoder == "libx264") av_dict_set(&options, "preset", "medium", 0);
  if (p.encoder == "libvpx-vp9") {
    av_dict_set(&options, "row-mt", "1", 0);
    av_dict_set(&options, "deadline", "good", 0);
    av_dict_set(&options, "cpu-used", "2", 0);
  }
  const int err = avcodec_open2(v.codec, encoder, &options);
  av_dict_free(&options);
  if (err < 0) return reason(("opening the encoder " + p.encoder).c_str(), err);
  return "";
}

std::string writePackets(VideoStream& v) {
  for (;;) {
    int err = avcodec_receive_packet(v.codec, v.packet);
    if (err == AVERROR(EAGAIN) || err == AVERROR_EOF) return "";
    if (err < 0) return reason("encoding", err);
    av_packet_rescale_ts(v.packet, v.codec->time_base, v.stream->time_base);
    v.packet->stream_index = v.stream->index;
    err = av_interleaved_write_frame(v.format, v.packet);  // takes the packet's data
    if (err < 0) return reason("writing", err);
  }
}

std::string openStream(const std::string& file, const VideoParams& p, VideoStream& v) {
  int err = avformat_alloc_output_context2(&v.format, nullptr, nullptr, file.c_str());
  if (err < 0) return reason("choosing the container", err);
  if (std::string e = openEncoder(v, p); !e.empty()) return e;
  v.stream = avformat_new_stream(v.format, nullptr);
  if (v.stream == nullptr) return "out of memory";
  v.stream->time_base = v.codec->time_base;
  v.stream->avg_frame_rate = v.codec->framerate;
  if ((err = avcodec_parameters_from_context(v.stream->codecpar, v.codec)) < 0)
    return reason("setting the stream", err);
  if ((err = avio_open(&v.format->pb, file.c_str(), AVIO_FLAG_WRITE)) < 0)
    return reason("cannot create the file", err);
  AVDictionary* options = nullptr;
  av_dict_set(&options, "movflags", "+faststart", 0);  // MP4: the index first, for streaming
  err = avformat_write_header(v.format, &options);
  av_dict_free(&options);
  if (err < 0) return reason("writing the header", err);
  v.frame = av_frame_alloc();
  v.packet = av_packet_alloc();
  if (v.frame == nullptr || v.packet == nullptr) return "out of memory";
  v.frame->format = AV_PIX_FMT_YUV420P;
  v.frame->width = p.width;
  v.frame->height = p.height;
  if ((err = av_frame_get_buffer(v.frame, 0)) < 0) return reason("allocating a frame", err);
  v.scale = sws_getContext(p.width, p.height, AV_PIX_FMT_RGB24, p.width, p.height,
                           AV_PIX_FMT_YUV420P, SWS_LANCZOS | SWS_ACCURATE_RND | SWS_FULL_CHR_H_INP, nullptr, nullptr,
                           nullptr);
  if (v.scale == nullptr) return "libswscale cannot convert RGB to Y'CbCr 4:2:0";
  const int* bt709 = sws_getCoefficients(SWS_CS_ITU709);
  sws_setColorspaceDetails(v.scale, bt709, 1, bt709, 0, 0, 1 << 16, 1 << 16);
  return "";
}

void close(VideoStream* v) {
  if (v == nullptr) return;
  if (v->format && v->format->pb) avio_closep(&v->format->pb);
  avformat_free_context(v->format);
  avcodec_free_context(&v->codec);
  av_frame_free(&v->frame);
  av_packet_free(&v->packet);
  sws_freeContext(v->scale);
  delete v;
}

std::string open(const std::string& file, const VideoParams& p, VideoStream** out) {
  av_log_set_level(AV_LOG_ERROR);  // the encoders' banners are not the renderer's output
  auto* v = new VideoStream;
  *out = v;
  return openStream(file, p, *v);
}

std::string add(VideoStream* v, const unsigned char* rgb) {
  int err = av_frame_make_writable(v->frame);
  if (err < 0) return reason("allocating a frame", err);
  const int stride = 3 * v->codec->width;
  sws_scale(v->scale, &rgb, &stride, 0, v->codec->height, v->frame->data, v->frame->linesize);
  v->frame->pts = v->next++;
  if ((err = avcodec_send_frame(v->codec, v->frame)) < 0) return reason("encoding", err);
  return writePackets(*v);
}

std::string finish(VideoStream* v) {
  const int err = avcodec_send_frame(v->codec, nullptr);
  if (err < 0) return reason("flushing the encoder", err);
  if (std::string e = writePackets(*v); !e.empty()) return e;
  if (const int e = av_write_trailer(v->format); e < 0) return reason("writing the index", e);
  if (const int e = avio_closep(&v->format->pb); e < 0) return reason("closing the file", e);
  return "";
}

const pbvo::detail::VideoCodec kCodec{open, add, finish, close};

}  // namespace

extern "C" __attribute__((visibility("default"))) const pbvo::detail::VideoCodec* pbvo_video_codec() {
  return &kCodec;
}
