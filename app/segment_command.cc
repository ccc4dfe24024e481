// endoguide segment: a CT volume to the airway's surface, centerline and
// summary (issue 6); endoguide synthetic-ct: the test CTs made from a tree.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "app/commands.h"
#include "model/anatomy/branch_table.h"
#include "model/anatomy/centerline_io.h"
#include "model/anatomy/mesh_airway.h"
#include "model/anatomy/phantoms.h"
#include "model/base/atomic_file.h"
#include "model/base/error.h"
#include "model/base/json_fields.h"
#include "model/ct/ct_airway.h"
#include "model/ct/ct_dicom.h"
#include "model/ct/ct_dicom_write.h"
#include "model/ct/ct_io.h"
#include "model/ct/ct_lesion.h"
#include "model/ct/synthetic_ct.h"

namespace endoguide::app {

namespace fs = std::filesystem;

namespace {

// "X,Y,Z" (or N numbers) -> numbers; InputError naming the option.
std::vector<double> parseNumbers(const std::string& text, std::size_t n, const std::string& source,
                                 const char* option) {
  std::vector<double> v;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    try {
      std::size_t used = 0;
      v.push_back(std::stod(item, &used));
      if (item.find_first_not_of(" \t", used) != std::string::npos)
        throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw inputError(source, 0,
                       std::string("option '") + option + "': not a number: '" + item + "'");
    }
    if (!std::isfinite(v.back()))
      throw inputError(source, 0, std::string("option '") + option + "': not finite");
  }
  if (v.size() != n)
    throw inputError(source, 0,
                     std::string("option '") + option + "': expected " + std::to_string(n) +
                         " comma-separated numbers");
  return v;
}

Eigen::Vector3d vec3(const std::string& text, const std::string& source, const char* option) {
  const auto v = parseNumbers(text, 3, source, option);
  return {v[0], v[1], v[2]};
}

std::string pointsCsv(const std::vector<Eigen::Vector3d>& points) {
  std::string text = "x,y,z\n";
  char row[96];
  for (const auto& p : points) {
    std::snprintf(row, sizeof row, "%.3f,%.3f,%.3f\n", p.x(), p.y(), p.z());
    text += row;
  }
  return text;
}

// The clinical look, for the options not given on the command line.
void applyClinical(const CLI::App& sub, SyntheticCtOptions& ct) {
  auto unset = [&](const char* option) { return sub.count(option) == 0; };
  if (unset("--spacing")) ct.spacing = 0.7;
  if (unset("--slice-factor")) ct.sliceFactor = 2;
  if (unset("--generations")) ct.maxGeneration = 6;
  if (unset("--crop-above-carina")) ct.cropAboveCarina = 60;
  if (unset("--fov")) ct.fovWidth = 170;
  if (unset("--tissue-hu")) ct.tissueHu = -100;  // mediastinal fat
  if (unset("--lesion-radius")) ct.lesionRadius = 5;
  ct.vessels = true;
  ct.station7 = true;
  ct.lesionHu = 45;
}

DicomCodec dicomCodec(const std::string& name, const std::string& source) {
  const std::pair<const char*, DicomCodec> codecs[] = {{"raw", DicomCodec::Raw},
                                                       {"jpeg2000", DicomCodec::Jpeg2000},
                                                       {"jpeg-lossless", DicomCodec::JpegLossless},
                                                       {"jpeg-ls", DicomCodec::JpegLs},
                                                       {"rle", DicomCodec::Rle},
                                                       {"deflate", DicomCodec::Deflate}};
  for (const auto& [n, c] : codecs)
    if (name == n) return c;
  throw inputError(source, 0,
                   "option '--dicom-codec': '" + name +
                       "' (raw, jpeg2000, jpeg-lossless, jpeg-ls, rle, deflate)");
}

}  // namespace

Action addSegmentCommand(CLI::App& cli) {
  struct Options {
    std::string input, out, seed, lesionSeed, lesionWindow = "-400,400";
  };
  auto o = std::make_shared<Options>();
  CLI::App* sub = cli.add_subcommand(
      "segment", "Segment the airways (and a lesion) of a CT: surface, centerline, summary");
  sub->add_option("ct", o->input,
                  "CT: DICOM series directory, .nii, .nii.gz, .nrrd, .nhdr, .mha, .mhd")
      ->required();
  sub->add_option("--seed", o->seed,
                  "trachea seed X,Y,Z (mm, LPS world frame); found automatically if omitted");
  sub->add_option("--lesion-seed", o->lesionSeed, "lesion seed X,Y,Z (mm)");
  sub->add_option("--lesion-window", o->lesionWindow, "lesion HU window LO,HI (default -400,400)");
  sub->add_option("--out", o->out, "output directory (created)")->required();
  return [o] {
    const auto start = std::chrono::steady_clock::now();
    CtAirwayOptions options;
    if (!o->seed.empty()) options.seed = vec3(o->seed, o->input, "--seed");
    LesionOptions lesionOptions;
    const auto window = parseNumbers(o->lesionWindow, 2, o->input, "--lesion-window");
    lesionOptions.loHu = window[0], lesionOptions.hiHu = window[1];
    if (!(window[0] < window[1]))
      throw inputError(o->input, 0, "option '--lesion-window': LO must be < HI");
    const std::optional<Eigen::Vector3d> lesionSeed =
        o->lesionSeed.empty() ? std::nullopt
                              : std::optional(vec3(o->lesionSeed, o->input, "--lesion-seed"));
    if (fs::exists(o->out) && !fs::is_directory(o->out))
      throw inputError(o->out, 0, "option '--out': not a directory");

    const CtVolume ct = readCtVolume(o->input);
    const CtAirway result = airwayFromCt(ct, options);
    std::optional<SegmentedLesion> lesion;
    if (lesionSeed) lesion = segmentLesion(ct, *lesionSeed, lesionOptions);
    const Airway& airway = result.airway;

    nlohmann::json j;
    j["source"] = o->input;
    j["dims"] = {ct.dims.x(), ct.dims.y(), ct.dims.z()};
    j["spacing_mm"] = toJson(ct.spacing);
    j["threshold_hu"] = result.thresholdHu;
    j["voxels"] = result.voxels;
    j["volume_mm3"] = double(result.voxels) * ct.spacing.prod();
    j["branches"] = airway.centerline.branches.size();
    j["generations"] = airway.centerline.generations();
    j["carina_mm"] = toJson(airway.landmarks.carina);
    j["entry_mm"] = toJson(airway.landmarks.entry);
    j["proximal_extension_mm"] = airway.proximal.lengthMm;
    j["proximal_extension_note"] = airway.proximalNote;
    j["checks"] = result.checks.toJson();
    j["notes"] = ct.notes;
    j["seed_mm"] = toJson(result.seed);
    j["seed_found"] = result.seedFound;
    j["leak_stopped"] = result.leakStopped;
    j["triangles"] = airway.surface.triangles.size();
    j["lesion"] = lesion
                      ? nlohmann::json{{"center_mm", toJson(lesion->center)},
                                       {"volume_mm3", lesion->volumeMm3},
                                       {"radius_mm", std::cbrt(3 * lesion->volumeMm3 / (4 * M_PI))},
                                       {"voxels", lesion->voxels.size()}}
                      : nlohmann::json(nullptr);
    j["stages_ms"] = {{"segment", result.segmentMs},
                      {"sdf", result.sdfMs},
                      {"surface", result.surfaceMs},
                      {"centerline", result.centerlineMs}};
    // Everything is computed; only now is anything written.
    makeOutputDirectories(o->out);
    const fs::path dir(o->out);
    writeSurfaceMesh(airway.surface, (dir / "airway.stl").string());
    writeSurfaceMesh(airway.surface, (dir / "airway.vtp").string());
    writeCenterline(airway.centerline, (dir / "centerline.csv").string());
    if (lesion) {
      writeSurfaceMesh(lesion->mesh, (dir / "lesion.stl").string());
      writeTextAtomically(dir / "lesion_points.csv", pointsCsv(lesion->points));
    }
    j["elapsed_ms"] =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    writeTextAtomically(dir / "segment.json", j.dump(2) + "\n");
    std::printf(
        "segment: %s: %dx%dx%d, threshold %.0f HU%s, %ld voxels, %zu branches, %d generations, "
        "%.0f ms\n",
        o->input.c_str(), ct.dims.x(), ct.dims.y(), ct.dims.z(), result.thresholdHu,
        result.leakStopped ? " (leak stopped)" : "", long(result.voxels),
        airway.centerline.branches.size(), airway.centerline.generations(),
        j["elapsed_ms"].get<double>());
    for (const std::string& note : ct.notes) std::printf("segment: %s\n", note.c_str());
    if (!airway.proximalNote.empty()) std::printf("segment: %s\n", airway.proximalNote.c_str());
  };
}

Action addSyntheticCtCommand(CLI::App& cli) {
  struct Options {
    std::string tree, nifti, dicomDir, json, dims, lesionCenter, codec = "raw";
    SyntheticCtOptions ct;
    DicomWriteOptions dicom;
    bool clinical = false;
    double crop = 60;
  };
  auto o = std::make_shared<Options>();
  CLI::App* sub = cli.add_subcommand(
      "synthetic-ct", "Voxelize a branch table into a synthetic chest CT (test data)");
  sub->add_option("--tree", o->tree, "branch table (.csv); default: the built-in Schmidt tree");
  sub->add_option("--nifti", o->nifti, "write the CT as NIfTI (.nii, .nii.gz)");
  sub->add_option("--dicom", o->dicomDir,
                  "write the CT as a DICOM series into this (new) directory");
  sub->add_option("--json", o->json,
                  "write the ground truth (carina, lesion, trachea point) as JSON");
  sub->add_option("--spacing", o->ct.spacing, "voxel edge, mm (default 0.8)");
  sub->add_option("--generations", o->ct.maxGeneration, "deepest generation kept");
  sub->add_option("--slice-factor", o->ct.sliceFactor,
                  "slices this many voxels thick (anisotropic CT; default 1)");
  sub->add_option("--dims", o->dims, "voxel counts X,Y,Z (default: the tree's box)");
  sub->add_option("--noise", o->ct.noiseSigma, "noise sd, HU (default 20)");
  sub->add_option("--lesion-radius", o->ct.lesionRadius, "lesion radius, mm (0: none; default 6)");
  sub->add_option("--lesion-center", o->lesionCenter,
                  "lesion centre X,Y,Z, mm (default: beside a lobar bronchus)");
  sub->add_option("--seed", o->ct.seed, "noise seed");
  sub->add_flag(
      "--clinical", o->clinical,
      "look like a clinical contrast chest CT: 0.7 mm pixels, 1.4 mm slices, cut 60 mm "
      "above the carina, 170 mm lateral field of view, contrast vessels, mediastinal fat, "
      "a 10 mm station 7 node (options given override)");
  sub->add_option("--crop-above-carina", o->crop, "the volume's top this far above the carina, mm");
  sub->add_option("--fov", o->ct.fovWidth, "lateral field of view around the carina, mm (0: all)");
  sub->add_flag("--vessels", o->ct.vessels, "contrast-enhanced aorta and pulmonary arteries");
  sub->add_flag("--station7", o->ct.station7, "the lesion at IASLC station 7 (subcarinal)");
  sub->add_option("--tissue-hu", o->ct.tissueHu, "mediastinal tissue HU (default 40; fat -100)");
  sub->add_option("--dicom-codec", o->codec,
                  "DICOM transfer syntax: raw, jpeg2000, jpeg-lossless, jpeg-ls, rle, deflate");
  sub->add_flag("--dicom-blank-uid", o->dicom.blankSeriesUid, "DICOM: empty Series Instance UID");
  sub->add_flag("--dicom-uid-names", o->dicom.namesByUid,
                "DICOM: files named by their SOP Instance UID, no extension");
  sub->add_flag("--dicom-multiframe", o->dicom.multiFrame, "DICOM: one Enhanced CT object");
  return [o, sub] {
    const std::string name = "synthetic-ct";
    if (o->clinical) applyClinical(*sub, o->ct);
    if (sub->count("--crop-above-carina")) o->ct.cropAboveCarina = o->crop;
    if (o->ct.cropAboveCarina && !(*o->ct.cropAboveCarina >= 10 && *o->ct.cropAboveCarina <= 300))
      throw inputError(name, 0, "option '--crop-above-carina': must be in [10, 300] mm");
    if (!(o->ct.fovWidth >= 0)) throw inputError(name, 0, "option '--fov': must be >= 0");
    o->dicom.codec = dicomCodec(o->codec, name);
    if (o->nifti.empty() && o->dicomDir.empty())
      throw inputError(name, 0, "give --nifti and/or --dicom");
    if (!(o->ct.spacing >= 0.2 && o->ct.spacing <= 5))
      throw inputError(name, 0, "option '--spacing': must be in [0.2, 5] mm");
    if (!(o->ct.sliceFactor >= 1 && o->ct.sliceFactor <= 8))
      throw inputError(name, 0, "option '--slice-factor': must be 1..8");
    if (!o->dims.empty()) {
      const auto d = parseNumbers(o->dims, 3, name, "--dims");
      o->ct.dims = Eigen::Vector3i(int(d[0]), int(d[1]), int(d[2]));
      if (o->ct.dims->minCoeff() < 8)
        throw inputError(name, 0, "option '--dims': need >= 8 voxels per axis");
    }
    if (!o->lesionCenter.empty())
      o->ct.lesionCenter = vec3(o->lesionCenter, name, "--lesion-center");
    const std::string treePath = o->tree.empty() ? builtinTreePath() : o->tree;
    const SyntheticCt s = makeSyntheticCt(readBranchTable(treePath), o->ct);
    if (!o->nifti.empty()) writeNifti(s.ct, o->nifti);
    if (!o->dicomDir.empty()) writeDicomSeries(s.ct, o->dicomDir, o->dicom);
    if (!o->json.empty()) {
      nlohmann::json j;
      j["tree"] = treePath;
      j["dims"] = {s.ct.dims.x(), s.ct.dims.y(), s.ct.dims.z()};
      j["spacing_mm"] = toJson(s.ct.spacing);
      j["origin_mm"] = toJson(s.ct.origin);
      j["carina_mm"] = toJson(s.tree.branches[0].points.back());
      j["trachea_point_mm"] = toJson(s.tracheaPoint);
      j["top_mm"] = s.ct.world(Eigen::Vector3d(0, 0, s.ct.dims.z() - 1)).z();
      j["generations"] = s.tree.generations();
      j["branches"] = s.tree.branches.size();
      j["lesion"] = s.lesionRadius > 0 ? nlohmann::json{{"center_mm", toJson(s.lesionCenter)},
                                                        {"radius_mm", s.lesionRadius}}
                                       : nlohmann::json(nullptr);
      writeTextAtomically(o->json, j.dump(2) + "\n");
    }
  };
}

}  // namespace endoguide::app
