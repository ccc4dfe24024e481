#pragma once
// A CT volume in the world frame: LPS, mm (DICOM's patient frame: +x toward
// the patient's left, +y posterior, +z superior), the frame every anatomy
// source shares (the Schmidt tree's coordinates are taken as LPS: +z superior).
// Voxel (i,j,k)'s centre is at origin + direction * (spacing .* (i,j,k)).
#include <Eigen/Core>
#include <Eigen/LU>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace endoguide {

// What the CT's header says about the study, for the protocol sheet's
// records; "" / nullopt = not in the header. DICOM: PatientID (0010,0020),
// StudyID (0020,0010), StudyDate (0008,0020), SliceThickness (0018,0050),
// ContrastBolusAgent (0018,0010) of the stack's first slice. NIfTI: descrip
// only (it has no patient, study, date or contrast fields; pixdim[3] is the
// slice spacing, not the thickness). NRRD / MetaImage: none.
struct CtMetadata {
  std::string format;                      // "DICOM", "NIfTI", "NRRD", "MetaImage"
  std::string patientId;                   // (0010,0020)
  std::string studyId;                     // (0020,0010)
  std::string studyDate;                   // (0008,0020) as YYYY-MM-DD (as given if not a date)
  std::optional<double> sliceThicknessMm;  // (0018,0050), mm
  std::string contrast;                    // (0018,0010) contrast / bolus agent
  std::string description;                 // NIfTI descrip
};

struct CtVolume {
  std::string source;                                 // file or directory it came from
  Eigen::Vector3i dims = Eigen::Vector3i::Zero();     // voxels along i, j, k
  Eigen::Vector3d spacing = Eigen::Vector3d::Ones();  // mm between voxel centres along i, j, k
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();   // world (LPS) centre of voxel (0,0,0), mm
  Eigen::Matrix3d direction =
      Eigen::Matrix3d::Identity();  // columns: unit world directions of i, j, k
  std::vector<std::int16_t> hu;     // (dims.prod()) HU, i fastest, then j, k
  std::vector<std::string> notes;   // what reading did: files skipped, resampling
  CtMetadata metadata;              // the study as the header gives it (written by the writers)

  std::int64_t voxels() const { return std::int64_t(dims.x()) * dims.y() * dims.z(); }
  std::int64_t index(int i, int j, int k) const {
    return i + std::int64_t(dims.x()) * (j + std::int64_t(dims.y()) * k);
  }
  Eigen::Vector3i ijk(std::int64_t index) const {
    const std::int64_t nxy = std::int64_t(dims.x()) * dims.y();
    return {int(index % dims.x()), int((index % nxy) / dims.x()), int(index / nxy)};
  }
  // World point of a (continuous) voxel index, mm.
  Eigen::Vector3d world(const Eigen::Vector3d& ijk) const {
    return origin + direction * spacing.cwiseProduct(ijk);
  }
  // Continuous voxel index of a world point (inverse of world()).
  Eigen::Vector3d continuousIndex(const Eigen::Vector3d& p) const {
    return (direction.inverse() * (p - origin)).cwiseQuotient(spacing);
  }
  // The voxel nearest to a world point, and whether it lies inside the volume.
  bool nearestVoxel(const Eigen::Vector3d& p, Eigen::Vector3i* v) const {
    const Eigen::Vector3d c = continuousIndex(p);
    *v = c.array().round().cast<int>();
    return (v->array() >= 0).all() && (v->array() < dims.array()).all();
  }
  // The voxel axis most aligned with world z (superior), and its sign.
  int superiorAxis(int* sign = nullptr) const;
};

// Checks that a volume is a CT that can hold airways: 3D (>= 8 voxels per
// axis), positive finite spacing, an orthonormal direction, some air.
// Throws InputError naming the source.
void checkCtVolume(const CtVolume& ct);

}  // namespace endoguide
