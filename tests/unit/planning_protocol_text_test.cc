// Figure 3.7's instructions: both variants of lines 6-7 with the values.
#include <gtest/gtest.h>

#include "planning/protocol.h"

namespace endoguide {
namespace {

Protocol depths(double touch, double site) {
  Protocol p;
  p.carinaTouchDepthMm = touch;
  p.rotationSiteDepthMm = touch - 30;
  p.biopsyDepthMm = site;
  p.insertionDepthMm = std::abs(site - touch);
  p.distal = site >= touch - 30;
  p.site.description = "branch 7, 20 mm from its start";
  p.needles.push_back({1, -35, 20, 24, 12, 0.6, 0.6, 60, 0});
  p.needles.push_back({2, 15, 10, 11, 6, 0.3, 0.9, 30, 5});
  writeInstructions(p);
  return p;
}

bool has(const std::vector<std::string>& lines, int line, const std::string& text) {
  return lines.at(line - 1).find(text) != std::string::npos;
}

TEST(PlanningProtocolText, DistalSiteMovesTheStopperLPlus30) {
  const Protocol p = depths(250, 290);    // l = 40 mm beyond the carina
  ASSERT_EQ(p.instructions.size(), 12u);  // lines 1-10 and one per needle
  EXPECT_TRUE(has(p.instructions, 1, "250 mm"));
  EXPECT_TRUE(has(p.instructions, 3, "30 mm"));
  EXPECT_TRUE(has(p.instructions, 6, "Move the stopper 70 mm away"));
  EXPECT_TRUE(has(p.instructions, 6, "l = 40 mm"));
  EXPECT_TRUE(has(p.instructions, 7, "branch 7, 20 mm"));
  EXPECT_TRUE(has(p.instructions, 11, "-35 deg"));
  EXPECT_TRUE(has(p.instructions, 11, "+24 deg"));
  EXPECT_TRUE(has(p.instructions, 11, "12 mm"));
  EXPECT_TRUE(has(p.instructions, 12, "cumulative 90.0 %"));
  EXPECT_EQ(p.instructions[5].find('<'), std::string::npos);  // plain text: no markup left
  EXPECT_NE(p.instructionMarkup[5].find("<b>70 mm</b>"), std::string::npos);
}

TEST(PlanningProtocolText, ProximalSiteWithdrawsLMinus30) {
  const Protocol p =
      depths(250, 180);  // 70 mm proximal of the carina, 40 mm proximal of the rotation site
  EXPECT_FALSE(p.distal);
  EXPECT_TRUE(has(p.instructions, 6, "Withdraw the bronchoscope 40 mm"));
  EXPECT_TRUE(has(p.instructions, 6, "l = 70 mm"));
  EXPECT_TRUE(has(p.instructions, 7, "Move the stopper back to the mouthpiece and lock"));
}

TEST(PlanningProtocolText, SiteBetweenRotationSiteAndCarina) {
  const Protocol p =
      depths(250, 240);  // 10 mm before the carina: still distal of the rotation site
  EXPECT_TRUE(p.distal);
  EXPECT_TRUE(has(p.instructions, 6, "Move the stopper 20 mm away"));
  EXPECT_TRUE(has(p.instructions, 6, "30 mm - l"));
}

}  // namespace
}  // namespace endoguide
