// libendoguide_movie.so: the only code that touches FFmpeg's libraries
// (render/movie/movie_encoder.h). One encoder thread and bit-exact flags,
// so the same frames give the same bytes on every run.
#include "render/movie/movie_encoder.h"

#include <exception>
#include <new>
#include <system_error>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/cpu.h>
#include <libavutil/log.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}

namespace endoguide {

namespace {

std::string averrorText(int error) {
  char text[AV_ERROR_MAX_STRING_SIZE] = {};
  av_strerror(error, text, sizeof text);
  return text;
}

// "what: why"; a file system error keeps errno's words, as the other writers say it.
ModuleError failure(const std::string& what, int averror) {
  const int error = AVUNERROR(averror);
  const std::string reason = averror < 0 && error > 0 && error < 4096
                                 ? std::generic_category().message(error)
                                 : averrorText(averror);
  return {ModuleError::kInput, what + ": " + reason, ""};
}

ModuleError internal(const std::string& what) {
  return {ModuleError::kRuntime, what, ""};
}

const AVCodec* h264Encoder() {
  if (const AVCodec* x264 = avcodec_find_encoder_by_name("libx264")) return x264;
  return avcodec_find_encoder(AV_CODEC_ID_H264);
}

class AvEncoder final : public MovieEncoder {
 public:
  ~AvEncoder() override {
    sws_freeContext(sws_);
    av_packet_free(&packet_);
    av_frame_free(&frame_);
    avcodec_free_context(&codec_);
    if (format_) {
      if (format_->pb) avio_closep(&format_->pb);
      avformat_free_context(format_);
    }
  }

  ModuleError open(const std::string& file, int width, int height, double fps) override try {
    av_log_set_level(AV_LOG_ERROR);  // x264's statistics are not the user's business
    const AVCodec* codec = h264Encoder();
    if (!codec) return internal("no H.264 encoder in FFmpeg's libavcodec");
    encoder_ = codec->name;
    int e = avformat_alloc_output_context2(&format_, nullptr, "mp4", file.c_str());
    if (e < 0) return failure("cannot set up the MP4 muxer", e);
    format_->flags |= AVFMT_FLAG_BITEXACT;  // no library version strings in the file
    stream_ = avformat_new_stream(format_, nullptr);
    codec_ = avcodec_alloc_context3(codec);
    frame_ = av_frame_alloc();
    packet_ = av_packet_alloc();
    if (!stream_ || !codec_ || !frame_ || !packet_) return internal("FFmpeg: out of memory");

    AVCodecContext& c = *codec_;
    c.width = width;
    c.height = height;
    c.pix_fmt = AV_PIX_FMT_YUV420P;
    const AVRational rate = av_d2q(fps, 100000);
    c.framerate = rate;
    c.time_base = av_inv_q(rate);
    c.gop_size = 12;
    c.thread_count = 1;  // x264's frame threads make the bytes vary between runs
    c.flags |= AV_CODEC_FLAG_BITEXACT;
    if (format_->oformat->flags & AVFMT_GLOBALHEADER) c.flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
    if (encoder_ == "libx264") {
      av_opt_set(c.priv_data, "preset", "medium", 0);
      // x264's AVX-512 code reads memory it never wrote: on an AVX-512 CPU the
      // bytes then follow the heap's old contents (3 variants in 24 flythroughs
      // of one route; MALLOC_PERTURB_ made them one). AVX2 is clean (valgrind).
      if (av_get_cpu_flags() & AV_CPU_FLAG_AVX512)
        av_opt_set(c.priv_data, "x264-params", "asm=AVX2,Cache64", 0);
    }
    if ((e = avcodec_open2(&c, codec, nullptr)) < 0)
      return failure("cannot open the H.264 encoder", e);
    if ((e = avcodec_parameters_from_context(stream_->codecpar, &c)) < 0)
      return failure("cannot set up the video stream", e);
    stream_->time_base = c.time_base;

    if ((e = avio_open(&format_->pb, file.c_str(), AVIO_FLAG_WRITE)) < 0)
      return failure("cannot write file", e);
    if ((e = avformat_write_header(format_, nullptr)) < 0) return failure("cannot write file", e);

    frame_->format = c.pix_fmt;
    frame_->width = c.width;
    frame_->height = c.height;
    if ((e = av_frame_get_buffer(frame_, 0)) < 0) return failure("cannot allocate a frame", e);
    sws_ =
        sws_getContext(c.width, c.height, AV_PIX_FMT_BGR24, c.width, c.height, c.pix_fmt,
                       SWS_BILINEAR | SWS_ACCURATE_RND | SWS_BITEXACT, nullptr, nullptr, nullptr);
    if (!sws_) return internal("FFmpeg: no BGR to YUV 4:2:0 conversion");
    return {};
  } catch (const std::exception& e) {
    return internal(e.what());
  }

  std::string encoder() const override { return encoder_; }

  ModuleError write(const std::uint8_t* bgr, int stride) override try {
    int e = av_frame_make_writable(frame_);
    if (e < 0) return failure("cannot allocate a frame", e);
    const uint8_t* src[1] = {bgr};
    const int strides[1] = {stride};
    sws_scale(sws_, src, strides, 0, codec_->height, frame_->data, frame_->linesize);
    frame_->pts = frames_++;
    return encode(false);
  } catch (const std::exception& e) {
    return internal(e.what());
  }

  ModuleError finish() override try {
    if (ModuleError error = encode(true)) return error;
    int e = av_write_trailer(format_);
    if (e < 0) return failure("cannot write file", e);
    if (format_->pb->error < 0) return failure("cannot write file", format_->pb->error);
    if ((e = avio_closep(&format_->pb)) < 0) return failure("cannot write file", e);
    return {};
  } catch (const std::exception& e) {
    return internal(e.what());
  }

 private:
  // Sends the current frame (or, flushing, the end of the stream) and writes
  // every packet the encoder has ready.
  ModuleError encode(bool flush) {
    int e = avcodec_send_frame(codec_, flush ? nullptr : frame_);
    if (e < 0) return failure("cannot encode a frame", e);
    while ((e = avcodec_receive_packet(codec_, packet_)) >= 0) {
      packet_->duration = 1;  // one frame: without it the mp4 muxer drops the last one
      av_packet_rescale_ts(packet_, codec_->time_base, stream_->time_base);
      packet_->stream_index = stream_->index;
      if ((e = av_interleaved_write_frame(format_, packet_)) < 0)
        return failure("cannot write file", e);
    }
    if (e != AVERROR(EAGAIN) && e != AVERROR_EOF) return failure("cannot encode a frame", e);
    return {};
  }

  AVFormatContext* format_ = nullptr;
  AVCodecContext* codec_ = nullptr;
  AVStream* stream_ = nullptr;
  AVFrame* frame_ = nullptr;
  AVPacket* packet_ = nullptr;
  SwsContext* sws_ = nullptr;
  std::string encoder_;
  std::int64_t frames_ = 0;
};

}  // namespace

extern "C" __attribute__((visibility("default"))) MovieEncoder* endoguide_new_movie_encoder() {
  return new (std::nothrow) AvEncoder;
}

}  // namespace endoguide
