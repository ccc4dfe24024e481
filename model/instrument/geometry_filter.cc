#include "model/instrument/geometry_filter.h"

#include <array>
#include <mutex>

namespace endoguide {

namespace {

std::vector<CosSin> circle(int n) {
  std::vector<CosSin> t(std::size_t(std::max(n, 0)));
  for (int a = 0; a < n; ++a) {
    const double phi = 2 * M_PI * a / n;  // the expression the loops had
    t[a] = {std::cos(phi), std::sin(phi)};
  }
  return t;
}

}  // namespace

const std::vector<CosSin>& unitCircle(int n) {
  constexpr int kTabled = 1024;  // rings of up to 80 mm radius at kPointMm
  if (n < 0 || n > kTabled) {
    thread_local std::vector<CosSin> once;
    once = circle(n);
    return once;
  }
  static std::array<std::once_flag, kTabled + 1> made;
  static std::array<std::vector<CosSin>, kTabled + 1> table;
  std::call_once(made[n], [n] { table[n] = circle(n); });
  return table[n];
}

}  // namespace endoguide
