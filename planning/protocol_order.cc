#include "planning/protocol_order.h"

#include <algorithm>
#include <cctype>
#include <numeric>

namespace endoguide {

namespace {

// The station's number and side: "11Rs" -> 11, 'R'; "7" -> 7, 0; "3p" -> 3, 0.
int stationNumber(const std::string& station, char& side) {
  std::size_t i = 0;
  int n = 0;
  while (i < station.size() && std::isdigit(static_cast<unsigned char>(station[i])))
    n = 10 * n + (station[i++] - '0');
  side = i < station.size() && (station[i] == 'R' || station[i] == 'L') ? station[i] : 0;
  return i == 0 ? 0 : n;
}

}  // namespace

std::string nodalLevel(const std::string& station, const std::string& primarySide) {
  char side = 0;
  const int n = stationNumber(station, side);
  if (n == 0 || (primarySide != "right" && primarySide != "left")) return "";
  if (n == 1) return "N3";
  const bool ipsilateral = side == 0 || (side == 'R') == (primarySide == "right");
  if (n <= 9) return ipsilateral ? "N2" : "N3";
  return ipsilateral ? "N1" : "N3";
}

std::vector<TargetOrder> targetOrders(const std::vector<TargetOrderKey>& keys,
                                      const std::string& primarySide) {
  std::vector<TargetOrder> out;
  for (const TargetOrderKey& k : keys) {
    TargetOrder o;
    char side = 0;
    const int n = stationNumber(k.station, side);
    o.level = nodalLevel(k.station, primarySide);
    if (n == 0) {
      o.rank = 3, o.reason = "no IASLC station: after the staged ones";
    } else if (!o.level.empty()) {
      o.rank = o.level == "N3" ? 0 : o.level == "N2" ? 1 : 2;
      o.reason = o.level + " for a " + primarySide + " primary";
    } else {
      o.rank = n <= 3 ? 0 : n <= 9 ? 1 : 2;
      o.reason = n <= 3   ? "station 1-3 (upper mediastinal / supraclavicular)"
                 : n <= 9 ? "station 4-9 (lower mediastinal)"
                          : "station 10-14 (hilar / intrapulmonary)";
    }
    out.push_back(o);
  }
  return out;
}

std::vector<int> stagingOrder(const std::vector<TargetOrderKey>& keys,
                              const std::string& primarySide) {
  const std::vector<TargetOrder> o = targetOrders(keys, primarySide);
  std::vector<int> idx(keys.size());
  std::iota(idx.begin(), idx.end(), 0);
  std::stable_sort(idx.begin(), idx.end(), [&](int a, int b) {
    if (o[a].rank != o[b].rank) return o[a].rank < o[b].rank;
    return keys[a].carinaDistanceMm < keys[b].carinaDistanceMm;
  });
  return idx;
}

std::string stagingOrderBasis(const std::string& primarySide) {
  if (!primarySide.empty())
    return "staging order: N3 before N2 before N1 for a " + primarySide +
           " primary tumour (scenario primary_side), nearest the main carina first within a level";
  return "staging order without the primary's side (assumed unknown: scenario primary_side "
         "absent): stations 1-3 before 4-9 before 10-14, nearest the main carina first within a "
         "level";
}

}  // namespace endoguide
