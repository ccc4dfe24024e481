#include "model/instrument/link_layout.h"

#include <cmath>
#include <sstream>

#include "model/base/error.h"

namespace endoguide {

int shaftLinksFor(double shaftMm, double linkLength) {
  return std::max(1, int(std::ceil(shaftMm / linkLength - 0.02)));
}

LinkLayout layoutForDepth(const EndoscopeSpec& spec, double depthMm, const char* field) {
  const std::string where = spec.file.empty() ? spec.name : spec.file;
  if (!std::isfinite(depthMm) || depthMm > spec.shaftLength + 1e-9) {
    std::ostringstream s;
    s << "field '" << field << "': insertion depth " << depthMm << " mm is beyond the instrument's "
      << spec.shaftLength << " mm working length";
    throw inputError(where, 0, s.str());
  }
  const double bs = spec.hasBendingSection ? spec.bendingSectionLength() : 0;
  if (!(depthMm > bs + 1e-6)) {
    std::ostringstream s;
    s << "field '" << field << "': insertion depth " << depthMm << " mm must exceed "
      << (spec.hasBendingSection ? "the bending section's " : "") << bs << " mm";
    throw inputError(where, 0, s.str());
  }
  LinkLayout L;
  L.depth = depthMm;
  const double shaft = depthMm - bs, l = spec.shaftLinkLength;
  L.shaftLinks = shaftLinksFor(shaft, l);
  L.fixedLinks = L.shaftLinks - 1;
  auto add = [&](double length, double diameter, LinkPart part, std::uint8_t table) {
    L.length.push_back(length);
    L.radius.push_back(diameter / 2);
    L.part.push_back(part);
    L.table.push_back(table);
  };
  for (int i = 0; i + 1 < L.shaftLinks; ++i) add(l, spec.shaftDiameter, LinkPart::Shaft, 0);
  add(shaft - l * (L.shaftLinks - 1), spec.shaftDiameter, LinkPart::Shaft, 0);
  if (spec.hasBendingSection) {
    const std::uint8_t inner = 1;
    add(spec.sleeve1Length, spec.bendingDiameter, LinkPart::Sleeve1, 0);
    for (int i = 0; i < spec.bendingLinks; ++i)
      add(spec.bendingLinkLength(), spec.bendingDiameter, LinkPart::Bending, inner);
    add(spec.sleeve2Length, spec.bendingDiameter, LinkPart::Sleeve2, inner);
  }
  return L;
}

}  // namespace endoguide
