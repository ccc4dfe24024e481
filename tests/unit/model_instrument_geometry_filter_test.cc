// The end zone's circle table (model/instrument/geometry_filter.h): the
// same doubles as cos and sin computed in place, for every n, from any
// number of threads at once.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <thread>
#include <vector>

#include "model/instrument/geometry_filter.h"

namespace endoguide {
namespace {

bool sameBits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

TEST(ModelInstrumentGeometryFilter, UnitCircleIsCosAndSinBitForBit) {
  for (int n : {1, 2, 6, 7, 8, 13, 38, 100, 1023, 1024, 1025, 3000}) {
    const std::vector<CosSin>& t = unitCircle(n);
    ASSERT_EQ(int(t.size()), n);
    for (int a = 0; a < n; ++a) {
      const double phi = 2 * M_PI * a / n;
      EXPECT_TRUE(sameBits(t[a].c, std::cos(phi))) << n << " " << a;
      EXPECT_TRUE(sameBits(t[a].s, std::sin(phi))) << n << " " << a;
    }
  }
  EXPECT_TRUE(unitCircle(0).empty());
}

TEST(ModelInstrumentGeometryFilter, UnitCircleFromManyThreads) {
  std::vector<std::thread> threads;
  std::vector<int> bad(4, 0);
  for (int k = 0; k < 4; ++k)
    threads.emplace_back([k, &bad] {
      for (int n = 6; n < 200; ++n) {
        const std::vector<CosSin>& t = unitCircle(n);
        if (int(t.size()) != n || !sameBits(t[n - 1].c, std::cos(2 * M_PI * (n - 1) / n))) ++bad[k];
      }
    });
  for (std::thread& t : threads) t.join();
  for (int k = 0; k < 4; ++k) EXPECT_EQ(bad[k], 0);
}

}  // namespace
}  // namespace endoguide
