// The staging order of several targets (planning/protocol_order.h): the N
// level against the IASLC rules, mirror symmetry, and the order against a
// brute-force check of its definition.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "planning/protocol_order.h"

namespace endoguide {
namespace {

const std::vector<std::string> kStations = {"1R",  "1L",  "2R",  "2L",  "3p",   "4R",   "4L",
                                            "7",   "8",   "10R", "10L", "11Rs", "11Ri", "11R",
                                            "11L", "12R", "12L", "13R", "14L"};

std::string mirrored(std::string s) {
  for (char& c : s) c = c == 'R' ? 'L' : c == 'L' ? 'R' : c;
  return s;
}

TEST(ProtocolOrder, NodalLevelFollowsTheIaslcRules) {
  for (const std::string side : {"right", "left"}) {
    const char own = side == "right" ? 'R' : 'L';
    for (const std::string& st : kStations) {
      const std::string level = nodalLevel(st, side);
      const int number = std::stoi(st);
      const bool hasSide = st.find('R') != std::string::npos || st.find('L') != std::string::npos;
      const bool ipsilateral = !hasSide || st.find(own) != std::string::npos;
      SCOPED_TRACE(st + " " + side);
      if (number == 1)
        EXPECT_EQ(level, "N3");
      else if (number <= 9)
        EXPECT_EQ(level, ipsilateral ? "N2" : "N3");
      else
        EXPECT_EQ(level, ipsilateral ? "N1" : "N3");
      // Mirror symmetry: the mirrored station with the primary on the other side.
      EXPECT_EQ(nodalLevel(mirrored(st), side == "right" ? "left" : "right"), level);
    }
  }
  EXPECT_EQ(nodalLevel("7", ""), "");
  EXPECT_EQ(nodalLevel("", "right"), "");
}

// The order is a permutation sorted by (rank, carina distance), ties in the given order.
TEST(ProtocolOrder, OrderIsRankThenCarinaDistanceBruteForce) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<std::size_t> pick(0, kStations.size());
  std::uniform_int_distribution<int> dist(0, 6);  // few values: ties happen
  for (const std::string side : {"", "right", "left"})
    for (int trial = 0; trial < 200; ++trial) {
      std::vector<TargetOrderKey> keys(1 + trial % 6);
      for (auto& k : keys) {
        const std::size_t i = pick(rng);
        k.station = i < kStations.size() ? kStations[i] : "";
        k.carinaDistanceMm = 5.0 * dist(rng);
      }
      const std::vector<TargetOrder> o = targetOrders(keys, side);
      const std::vector<int> order = stagingOrder(keys, side);
      std::vector<int> sorted = order;
      std::sort(sorted.begin(), sorted.end());
      for (int i = 0; i < int(keys.size()); ++i) ASSERT_EQ(sorted[i], i);
      for (std::size_t i = 0; i + 1 < order.size(); ++i) {
        const int a = order[i], b = order[i + 1];
        ASSERT_LE(o[a].rank, o[b].rank);
        if (o[a].rank == o[b].rank) {
          ASSERT_LE(keys[a].carinaDistanceMm, keys[b].carinaDistanceMm);
          if (keys[a].carinaDistanceMm == keys[b].carinaDistanceMm) ASSERT_LT(a, b);
        }
      }
      for (std::size_t i = 0; i < keys.size(); ++i) {
        EXPECT_FALSE(o[i].reason.empty());
        EXPECT_EQ(o[i].level, nodalLevel(keys[i].station, side));
        if (keys[i].station.empty()) EXPECT_EQ(o[i].rank, 3);
      }
    }
}

TEST(ProtocolOrder, WithoutThePrimarySideByStationLevel) {
  const std::vector<TargetOrderKey> keys = {{"10R", 20}, {"7", 15}, {"4L", 25},
                                            {"2R", 60},  {"", 1},   {"11L", 30}};
  const std::vector<int> order = stagingOrder(keys, "");
  EXPECT_EQ(order, (std::vector<int>{3, 1, 2, 0, 5, 4}));
  // A left primary: 10R and 2R are N3 (10R nearer the carina), 7 and 4L N2, 11L N1.
  EXPECT_EQ(stagingOrder(keys, "left"), (std::vector<int>{0, 3, 1, 2, 5, 4}));
  EXPECT_NE(stagingOrderBasis("").find("assumed"), std::string::npos);
}

}  // namespace
}  // namespace endoguide
