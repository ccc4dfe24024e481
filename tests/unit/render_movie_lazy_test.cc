// FFmpeg (~134 libraries, ~80 ms of every start) loads with the first
// MovieWriter, from libendoguide_movie.so beside the binary (issue 17).
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "render/movie_writer.h"
#include "tests/unit/lazy_module_util.h"
#include "tests/unit/model_test_util.h"

namespace endoguide {
namespace {

using testing::libraryMapped;

TEST(LazyMovie, FfmpegIsMappedOnlyOnceAMovieIsWritten) {
  if (!testing::inFreshProcess()) {
    EXPECT_EQ(testing::runAlone("LazyMovie.FfmpegIsMappedOnlyOnceAMovieIsWritten"), 0);
    return;
  }
  ASSERT_TRUE(libraryMapped("libc.so"));  // the check sees what is loaded
  EXPECT_FALSE(libraryMapped("libavformat.so"));
  EXPECT_FALSE(libraryMapped("libavcodec.so"));
  EXPECT_FALSE(libraryMapped("libendoguide_movie.so"));
  testing::TempDir d;
  MovieWriter w(d.path / "m.mp4", {32, 24}, 10);
  w.write(cv::Mat(24, 32, CV_8UC3, cv::Scalar(40, 90, 160)));
  w.finish();
  EXPECT_TRUE(std::filesystem::file_size(d.path / "m.mp4") > 0);
  EXPECT_TRUE(libraryMapped("libendoguide_movie.so"));
  EXPECT_TRUE(libraryMapped("libavformat.so"));
  EXPECT_TRUE(libraryMapped("libavcodec.so"));
}

}  // namespace
}  // namespace endoguide
