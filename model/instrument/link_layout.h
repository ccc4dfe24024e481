#pragma once
// The link filter (Alg. 1.4): length, diameter and part of every link of an
// instrument inserted `depth` mm, proximal to distal: shaft links of the
// spec's link length (the most distal shaft link takes the remainder),
// sleeve 1, the bending links, sleeve 2 (Def. 1.4.15-1.4.16, Table 1.3).
#include <cstdint>
#include <vector>

#include "model/instrument/endoscope_spec.h"
#include "model/instrument/instrument_shape.h"

namespace endoguide {

struct LinkLayout {
  double depth = 0;            // sum of the lengths, mm
  std::vector<double> length;  // (n) mm
  std::vector<double> radius;  // (n) half the diameter, mm
  std::vector<LinkPart> part;  // (n)
  std::vector<std::uint8_t>
      table;           // (n) joint before link i: 0 shaft table, 1 inside the bending section
  int shaftLinks = 0;  // of n
  int fixedLinks =
      0;  // links [0, fixedLinks) are nominal shaft links, the same at any deeper depth

  int links() const { return int(length.size()); }
};

// Shaft links for a shaft part of `shaftMm`: ceil(shaftMm / l) with 2 % slack
// (a remainder below 2 % of a link lengthens the last link instead).
int shaftLinksFor(double shaftMm, double linkLength);

// InputError (naming `field`) for a depth beyond the instrument's working
// length or not longer than its bending section. The joints before the
// bending links and before sleeve 2 use table 1 (their range follows the
// shorter bending links, or the active range, Fig. 1.32).
LinkLayout layoutForDepth(const EndoscopeSpec& spec, double depthMm,
                          const char* field = "depth_mm");

}  // namespace endoguide
