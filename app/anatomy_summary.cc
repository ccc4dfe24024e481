#include "app/anatomy_summary.h"

#include <Eigen/Geometry>
#include <cstdio>

#include "model/anatomy/airway_labels.h"
#include "model/base/json_fields.h"
#include "model/base/text_format.h"

namespace endoguide::app {

nlohmann::json anatomySummary(const Airway& airway) {
  const Landmarks& lm = airway.landmarks;
  Eigen::AlignedBox3d box;
  for (const Branch& b : airway.centerline.branches)
    for (std::size_t i = 0; i < b.points.size(); ++i)
      box.extend(b.points[i] - Eigen::Vector3d::Constant(b.radii[i]))
          .extend(b.points[i] + Eigen::Vector3d::Constant(b.radii[i]));
  nlohmann::json bronchi = nlohmann::json::array();
  for (int i = 0; i < 2 && lm.hasCarina; ++i)
    bronchi.push_back({{"branch", airway.centerline.branches[lm.mainBronchi[i]].id},
                       {"direction", toJson(lm.mainBronchusDirection[i])}});
  return {
      {"source", airway.source},
      {"branches", airway.centerline.branches.size()},
      {"generations", airway.centerline.generations()},
      {"bbox_mm", {toJson(box.min()), toJson(box.max())}},
      {"entry_mm", toJson(lm.entry)},
      {"trachea_axis", toJson(lm.tracheaAxis)},
      {"carina_mm", toJson(lm.carina)},
      {"carina_ridge_mm", toJson(lm.carinaRidge)},
      {"has_carina", lm.hasCarina},
      {"proximal_extension_mm", airway.proximal.lengthMm},
      {"proximal_extension_note", airway.proximalNote},
      {"main_bronchi", bronchi},
      {"labels", labelsToJson(airway.centerline, labelAirway(airway.centerline))},
      {"sdf",
       {{"spacing_mm", airway.sdf.spacing},
        {"dims", {airway.sdf.dims.x(), airway.sdf.dims.y(), airway.sdf.dims.z()}},
        {"band_mm", airway.sdf.band}}},
      {"mesh",
       {{"vertices", airway.surface.vertices.size()},
        {"triangles", airway.surface.triangles.size()}}},
      {"build_ms", airway.buildMs},
  };
}

std::string anatomySummaryText(const Airway& airway) {
  const Landmarks& lm = airway.landmarks;
  const SdfGrid& s = airway.sdf;
  char buf[1024];
  std::snprintf(buf, sizeof buf,
                "anatomy      %s\n"
                "branches     %zu in %d generations\n"
                "entry        %s mm\n"
                "carina       %s mm, ridge %s mm\n"
                "above r      %s\n"
                "sdf          %d x %d x %d voxels at %.2f mm\n"
                "surface      %zu vertices, %zu triangles\n"
                "built in     %.0f ms\n",
                airway.source.c_str(), airway.centerline.branches.size(),
                airway.centerline.generations(), formatPoint(lm.entry).c_str(),
                lm.hasCarina ? formatPoint(lm.carina).c_str() : "none (unbranched)",
                formatPoint(lm.carinaRidge).c_str(),
                airway.proximalNote.empty() ? "nothing added (the source reaches r)"
                                            : airway.proximalNote.c_str(),
                s.dims.x(), s.dims.y(), s.dims.z(), s.spacing, airway.surface.vertices.size(),
                airway.surface.triangles.size(), airway.buildMs);
  return buf;
}

}  // namespace endoguide::app
