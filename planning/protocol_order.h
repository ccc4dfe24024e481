#pragma once
// The order of several targets on one sheet, as staging asks: N3 stations
// before N2 before N1 (a positive N3 node makes the tumour unresectable, so
// it is sampled first and the needle never carries cells from N1 into N3),
// the ones nearest the main carina first within a level.
//
// N level of an IASLC station for a primary tumour on `primarySide`:
// 1 (low cervical / supraclavicular): N3 on either side; mediastinal 2-9:
// ipsilateral N2, contralateral N3, the midline stations 3p, 7, 8 N2; hilar
// and intrapulmonary 10-14: ipsilateral N1, contralateral N3. Without a
// primary side the order falls back on the station level alone: 1-3
// (upper mediastinal and supraclavicular), then 4, 7, 8 (lower mediastinal),
// then 10-14 (hilar), said on the sheet as an assumption.
#include <Eigen/Core>
#include <string>
#include <vector>

namespace endoguide {

struct TargetOrderKey {
  std::string station;          // IASLC station of the target ("" = none found)
  double carinaDistanceMm = 0;  // target centre -> main carina, mm
};

struct TargetOrder {
  int rank = 0;        // 0 is done first (N3 / upper tier), 3: no station
  std::string level;   // "N3", "N2", "N1" with a primary side; "" without
  std::string reason;  // why it sits where it is, in words (for the sheet)
};

// "N1", "N2", "N3" for `station` with the primary on `primarySide` ("right" | "left");
// "" when the station or the side is unknown.
std::string nodalLevel(const std::string& station, const std::string& primarySide);

// The rank of each key (TargetOrder) and the order to sample them in: indices
// into `keys`, by rank, then carina distance, then the given order.
std::vector<TargetOrder> targetOrders(const std::vector<TargetOrderKey>& keys,
                                      const std::string& primarySide);
std::vector<int> stagingOrder(const std::vector<TargetOrderKey>& keys,
                              const std::string& primarySide);

// How the order was decided, once for the sheet and protocol.json.
std::string stagingOrderBasis(const std::string& primarySide);

}  // namespace endoguide
