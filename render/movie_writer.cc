#include "render/movie_writer.h"

#include <unistd.h>

#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <system_error>

#include "model/base/atomic_file.h"
#include "model/base/check.h"
#include "model/base/error.h"
#include "model/base/resource_limits.h"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/cpu.h>
#include <libavutil/log.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}

namespace endoguide {

namespace fs = std::filesystem;

struct MovieWriter::Encoder {
  AVFormatContext* format = nullptr;
  AVCodecContext* codec = nullptr;
  AVStream* stream = nullptr;
  AVFrame* frame = nullptr;
  AVPacket* packet = nullptr;
  SwsContext* sws = nullptr;
  bool headerWritten = false;

  ~Encoder() {
    sws_freeContext(sws);
    av_packet_free(&packet);
    av_frame_free(&frame);
    avcodec_free_context(&codec);
    if (format) {
      if (format->pb) avio_closep(&format->pb);
      avformat_free_context(format);
    }
  }
};

namespace {

std::string averrorText(int error) {
  char text[AV_ERROR_MAX_STRING_SIZE] = {};
  av_strerror(error, text, sizeof text);
  return text;
}

const AVCodec* h264Encoder() {
  if (const AVCodec* x264 = avcodec_find_encoder_by_name("libx264")) return x264;
  return avcodec_find_encoder(AV_CODEC_ID_H264);
}

}  // namespace

MovieWriter::MovieWriter(const fs::path& path, cv::Size size, double fps)
    : path_(path), size_(size), av_(std::make_unique<Encoder>()) {
  CHECK(size.width > 0 && size.height > 0 && fps > 0 && fps <= 240);
  const fs::path parent = path.has_parent_path() ? path.parent_path() : fs::path(".");
  if (!fs::is_directory(parent))
    throw inputError(path.string(), 0, "output directory does not exist");
  removeStaleTemps(parent);
  tmp_ = atomicTempPath(path);
  padded_ = {size.width + size.width % 2, size.height + size.height % 2};

  av_log_set_level(AV_LOG_ERROR);  // x264's statistics are not the user's business
  const AVCodec* codec = h264Encoder();
  if (!codec) throw std::runtime_error("no H.264 encoder in FFmpeg's libavcodec: " + path.string());
  encoder_ = codec->name;
  int e = avformat_alloc_output_context2(&av_->format, nullptr, "mp4", tmp_.c_str());
  if (e < 0) fail("cannot set up the MP4 muxer", e);
  av_->format->flags |= AVFMT_FLAG_BITEXACT;  // no library version strings in the file
  av_->stream = avformat_new_stream(av_->format, nullptr);
  av_->codec = avcodec_alloc_context3(codec);
  av_->frame = av_frame_alloc();
  av_->packet = av_packet_alloc();
  CHECK(av_->stream && av_->codec && av_->frame && av_->packet);

  AVCodecContext& c = *av_->codec;
  c.width = padded_.width;
  c.height = padded_.height;
  c.pix_fmt = AV_PIX_FMT_YUV420P;
  const AVRational rate = av_d2q(fps, 100000);
  c.framerate = rate;
  c.time_base = av_inv_q(rate);
  c.gop_size = 12;
  c.thread_count = 1;  // x264's frame threads make the bytes vary between runs
  c.flags |= AV_CODEC_FLAG_BITEXACT;
  if (av_->format->oformat->flags & AVFMT_GLOBALHEADER) c.flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  if (encoder_ == "libx264") {
    av_opt_set(c.priv_data, "preset", "medium", 0);
    // x264's AVX-512 code reads memory it never wrote: on an AVX-512 CPU the
    // bytes then follow the heap's old contents (3 variants in 24 flythroughs
    // of one route; MALLOC_PERTURB_ made them one). AVX2 is clean (valgrind).
    if (av_get_cpu_flags() & AV_CPU_FLAG_AVX512)
      av_opt_set(c.priv_data, "x264-params", "asm=AVX2,Cache64", 0);
  }
  if ((e = avcodec_open2(&c, codec, nullptr)) < 0) fail("cannot open the H.264 encoder", e);
  if ((e = avcodec_parameters_from_context(av_->stream->codecpar, &c)) < 0)
    fail("cannot set up the video stream", e);
  av_->stream->time_base = c.time_base;

  if ((e = avio_open(&av_->format->pb, tmp_.c_str(), AVIO_FLAG_WRITE)) < 0)
    fail("cannot write file", e);
  if ((e = avformat_write_header(av_->format, nullptr)) < 0) fail("cannot write file", e);
  av_->headerWritten = true;

  av_->frame->format = c.pix_fmt;
  av_->frame->width = c.width;
  av_->frame->height = c.height;
  if ((e = av_frame_get_buffer(av_->frame, 0)) < 0) fail("cannot allocate a frame", e);
  av_->sws =
      sws_getContext(c.width, c.height, AV_PIX_FMT_BGR24, c.width, c.height, c.pix_fmt,
                     SWS_BILINEAR | SWS_ACCURATE_RND | SWS_BITEXACT, nullptr, nullptr, nullptr);
  CHECK(av_->sws);
}

MovieWriter::~MovieWriter() {
  if (finished_) return;
  av_.reset();
  std::error_code ignored;
  fs::remove(tmp_, ignored);
}

void MovieWriter::fail(const std::string& what, int averror) const {
  const int error = AVUNERROR(averror);
  // A file system error keeps errno's words, as the other writers say it.
  const std::string reason = averror < 0 && error > 0 && error < 4096
                                 ? std::generic_category().message(error)
                                 : averrorText(averror);
  throw inputError(path_.string(), 0, what + ": " + reason);
}

void MovieWriter::write(const cv::Mat& bgr) {
  checkLimit(path_.string(), "movie frames", frames_ + 1, kMaxMovieFrames);
  CHECK(!finished_ && bgr.size() == size_ && bgr.type() == CV_8UC3);
  cv::Mat padded = bgr;
  if (padded_ != size_)
    cv::copyMakeBorder(bgr, padded, 0, padded_.height - size_.height, 0,
                       padded_.width - size_.width, cv::BORDER_REPLICATE);
  if (!padded.isContinuous()) padded = padded.clone();
  int e = av_frame_make_writable(av_->frame);
  if (e < 0) fail("cannot allocate a frame", e);
  const uint8_t* src[1] = {padded.data};
  const int stride[1] = {int(padded.step[0])};
  sws_scale(av_->sws, src, stride, 0, padded.rows, av_->frame->data, av_->frame->linesize);
  av_->frame->pts = frames_;
  ++frames_;
  encode(false);
}

// Sends the current frame (or, flushing, the end of the stream) and writes
// every packet the encoder has ready.
void MovieWriter::encode(bool flush) {
  int e = avcodec_send_frame(av_->codec, flush ? nullptr : av_->frame);
  if (e < 0) fail("cannot encode a frame", e);
  while ((e = avcodec_receive_packet(av_->codec, av_->packet)) >= 0) {
    av_->packet->duration = 1;  // one frame: without it the mp4 muxer drops the last one
    av_packet_rescale_ts(av_->packet, av_->codec->time_base, av_->stream->time_base);
    av_->packet->stream_index = av_->stream->index;
    if ((e = av_interleaved_write_frame(av_->format, av_->packet)) < 0)
      fail("cannot write file", e);
  }
  if (e != AVERROR(EAGAIN) && e != AVERROR_EOF) fail("cannot encode a frame", e);
}

void MovieWriter::finish() {
  CHECK(!finished_);
  encode(true);
  int e = av_write_trailer(av_->format);
  if (e < 0) fail("cannot write file", e);
  if (av_->format->pb->error < 0) fail("cannot write file", av_->format->pb->error);
  if ((e = avio_closep(&av_->format->pb)) < 0) fail("cannot write file", e);
  av_.reset();
  fs::rename(tmp_, path_);
  noteRunOutput(path_);
  finished_ = true;
}

}  // namespace endoguide
