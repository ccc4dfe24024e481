// The protocol sheet PDF: same bytes for the same input, no timestamp, the
// images embedded.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "planning/protocol_sheet.h"

namespace endoguide {
namespace {

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

ProtocolSheet exampleSheet(int needles) {
  ProtocolSheet s;
  s.subtitle = "unit test & <sheet>";
  for (int i = 0; i < 10; ++i)
    s.instructions.push_back("Instruction " + std::to_string(i + 1) + " with a value of 12 mm.");
  s.conventions = "alpha: clockwise as seen by the operator.";
  cv::Mat view(128, 128, CV_8UC3, cv::Scalar(40, 60, 200));
  cv::circle(view, {64, 64}, 30, cv::Scalar(10, 10, 10), -1);
  s.carinaView = {view, "carina", std::nullopt, true};
  s.overview = {view, "overview", std::nullopt, false};
  double cumulative = 0;
  for (int i = 0; i < needles; ++i) {
    const double p = 0.4 / (i + 1);
    cumulative += p;
    s.needles.push_back({i + 1, -30.0 + 10 * i, 20.0 + i, 21.0 + i, 8.0 + i, p, cumulative, 0.8 * p,
                         0.8 * cumulative, ""});
    s.tipViews.push_back(
        {view, "needle " + std::to_string(i + 1), Eigen::Vector2d(64 + 5 * i, 40), false});
  }
  s.inputs = {{"scenario", "test.json"}, {"endoscope", "GIF-100"}};
  s.version = "0.0-test";
  return s;
}

TEST(PlanningProtocolSheet, SameBytesForTheSameInputAndNoTimestamp) {
  const auto dir = std::filesystem::temp_directory_path() / "endoguide-sheet-test";
  std::filesystem::create_directories(dir);
  const ProtocolSheet sheet = exampleSheet(6);
  writeProtocolPdf(sheet, dir / "a.pdf");
  writeProtocolPdf(sheet, dir / "b.pdf");
  const std::string a = slurp(dir / "a.pdf"), b = slurp(dir / "b.pdf");
  EXPECT_EQ(a.substr(0, 5), "%PDF-");
  EXPECT_EQ(a, b);
  EXPECT_EQ(a.find("CreationDate"), std::string::npos);
  EXPECT_NE(a.find("/Subtype /Image"), std::string::npos);
  // A different input gives a different file.
  writeProtocolPdf(exampleSheet(5), dir / "c.pdf");
  EXPECT_NE(slurp(dir / "c.pdf"), a);
  std::filesystem::remove_all(dir);
}

TEST(PlanningProtocolSheet, ManyNeedlesSpillOntoAnotherPage) {
  const auto dir = std::filesystem::temp_directory_path() / "endoguide-sheet-test2";
  std::filesystem::create_directories(dir);
  writeProtocolPdf(exampleSheet(3), dir / "short.pdf");
  writeProtocolPdf(exampleSheet(24), dir / "long.pdf");
  auto pages = [](const std::string& pdf) {
    int n = 0;
    for (std::size_t at = 0; (at = pdf.find("/Type /Page\n", at)) != std::string::npos; ++at) ++n;
    for (std::size_t at = 0; (at = pdf.find("/Type /Page ", at)) != std::string::npos; ++at) ++n;
    return n;
  };
  EXPECT_EQ(pages(slurp(dir / "short.pdf")), 1);
  EXPECT_GT(pages(slurp(dir / "long.pdf")), 1);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace endoguide
