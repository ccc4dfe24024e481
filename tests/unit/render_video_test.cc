// Movies and image sequences: frame count, size and codec, checked with
// ffprobe (installed by scripts/setup); nothing half-written on failure.
#include <gtest/gtest.h>
#include <malloc.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "render/video.h"

namespace endoguide {
namespace {

namespace fs = std::filesystem;

std::string run(const std::string& cmd) {
  std::array<char, 256> buf{};
  std::string out;
  std::unique_ptr<FILE, int (*)(FILE*)> p(popen(cmd.c_str(), "r"), pclose);
  while (p && fgets(buf.data(), buf.size(), p.get())) out += buf.data();
  return out;
}

fs::path scratch(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("endoguide_render_video_" + name + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

cv::Mat frameNo(int i, cv::Size size) {
  cv::Mat m(size, CV_8UC3, cv::Scalar(30, 40, 50));
  cv::circle(m, {10 + 5 * i, size.height / 2}, 20, {0, 200, 255}, cv::FILLED);
  return m;
}

TEST(RenderVideo, MovieHasTheFramesSizeAndCodec) {
  const fs::path d = scratch("movie");
  {
    MovieWriter w(d / "m.mp4", {320, 240}, 25);
    for (int i = 0; i < 17; ++i) w.write(frameNo(i, {320, 240}));
    w.finish();
    EXPECT_TRUE(w.fourcc() == "avc1" || w.fourcc() == "H264");
  }
  const std::string probe =
      run("ffprobe -v error -select_streams v:0 -count_frames -show_entries "
          "stream=codec_name,width,height,pix_fmt,nb_read_frames -of csv=p=0 " +
          (d / "m.mp4").string());
  EXPECT_EQ(probe, "h264,320,240,yuv420p,17\n");
  EXPECT_EQ(std::distance(fs::directory_iterator(d), fs::directory_iterator()), 1)
      << "no temporary left";
  fs::remove_all(d);
}

std::string bytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

// Zooming into a blurred noise texture, as a fly-through does: motion
// search and the lookahead have work to do.
std::string zoomingMovie(const fs::path& file) {
  cv::Mat scene(200, 300, CV_8UC3);
  cv::RNG rng(7);
  rng.fill(scene, cv::RNG::UNIFORM, 0, 255);
  cv::GaussianBlur(scene, scene, {0, 0}, 3);
  MovieWriter w(file, {96, 72}, 25);
  for (int i = 0; i < 16; ++i) {
    cv::Mat frame;
    cv::resize(scene(cv::Rect(4 * i, 3 * i, 300 - 8 * i, 200 - 6 * i)), frame, {96, 72});
    w.write(frame);
  }
  w.finish();
  return bytes(file);
}

// Same frames, same bytes, whatever the heap held before: x264's AVX-512
// code once read memory it had not written (render/movie_writer.cc).
// M_PERTURB fills every malloc'd block with a pattern.
TEST(RenderVideo, TheBytesDoNotFollowTheHeapsOldContents) {
  const fs::path d = scratch("heap");
  mallopt(M_PERTURB, 0x5a);
  const std::string a = zoomingMovie(d / "a.mp4");
  mallopt(M_PERTURB, 0xc3);
  const std::string b = zoomingMovie(d / "b.mp4");
  mallopt(M_PERTURB, 0);
  ASSERT_GT(a.size(), 1000u);
  EXPECT_TRUE(a == b) << "the movie's bytes depend on uninitialised memory";
  fs::remove_all(d);
}

TEST(RenderVideo, OddSizesArePaddedToEven) {
  const fs::path d = scratch("odd");
  MovieWriter w(d / "m.mp4", {161, 99}, 10);
  for (int i = 0; i < 3; ++i) w.write(frameNo(i, {161, 99}));
  w.finish();
  EXPECT_EQ(run("ffprobe -v error -show_entries stream=width,height -of csv=p=0 " +
                (d / "m.mp4").string()),
            "162,100\n");
  fs::remove_all(d);
}

TEST(RenderVideo, AnUnfinishedMovieLeavesNothing) {
  const fs::path d = scratch("unfinished");
  {
    MovieWriter w(d / "m.mp4", {64, 64}, 10);
    w.write(frameNo(0, {64, 64}));
  }
  {
    FrameSequence f(d);
    f.write(frameNo(0, {64, 64}));
  }
  EXPECT_TRUE(fs::is_empty(d));
  fs::remove_all(d);
}

TEST(RenderVideo, FrameSequencesAreNumberedFromOne) {
  const fs::path d = scratch("frames");
  FrameSequence f(d);
  for (int i = 0; i < 3; ++i) f.write(frameNo(i, {48, 32}));
  f.finish();
  for (const char* name : {"00001.png", "00002.png", "00003.png"}) {
    const cv::Mat m = cv::imread((d / "frames" / name).string());
    ASSERT_FALSE(m.empty()) << name;
    EXPECT_EQ(m.size(), cv::Size(48, 32));
  }
  EXPECT_FALSE(fs::exists(d / "frames" / "00004.png"));
  fs::remove_all(d);
}

TEST(RenderVideo, SideBySideScalesTheRightToTheLeftsHeight) {
  const cv::Mat l(100, 200, CV_8UC3, cv::Scalar::all(0)), r(50, 50, CV_8UC3, cv::Scalar::all(255));
  const cv::Mat s = sideBySide(l, r);
  EXPECT_EQ(s.size(), cv::Size(300, 100));
}

}  // namespace
}  // namespace endoguide
