// endoguide validate: simulated shapes against measured markers (Section 1.5.2, Appendix A.2).
#include <cstdio>
#include <iostream>

#include "app/commands.h"
#include "model/base/error.h"
#include "planning/experiment_validation.h"

namespace endoguide::app {

Action addValidateCommand(CLI::App& cli) {
  struct Options {
    std::string shapes, markers, out;
    int shape = -1;
  };
  auto o = std::make_shared<Options>();
  CLI::App* sub = cli.add_subcommand(
      "validate",
      "Register measured markers of a real instrument to simulated shapes (Umeyama, then "
      "Levenberg-Marquardt) and report the modified Hausdorff distance");
  sub->add_option("shapes", o->shapes, "SHAPES.json written by `endoguide simulate`")->required();
  sub->add_option("markers", o->markers,
                  "MARKERS.csv: one marker x,y,z (mm, any frame) per line, ordered along the "
                  "instrument (either direction)")
      ->required();
  sub->add_option("--shape", o->shape, "validate only this shape (index; default: all, best wins)");
  sub->add_option("--out", o->out,
                  "output directory: validation.json, markers.csv, validation.png/.svg")
      ->required();
  return [o] {
    const Points3 markers = readMarkersCsv(o->markers);
    const SimulatedShapes shapes = readSimulatedShapes(o->shapes);
    if (o->shape >= int(shapes.curves.size()) || o->shape < -1)
      throw inputError(o->shapes, 0,
                       "option '--shape': " + std::to_string(o->shape) + " is not a shape index (" +
                           std::to_string(shapes.curves.size()) + " shapes)");
    const ValidationResult r = validateShapes(shapes, markers, o->shape);
    const nlohmann::json json = validationJson(r, shapes, markers, o->shapes, o->markers);
    writeValidationOutputs(r, shapes, markers, json, o->out);
    const ShapeValidation& best = r.shapes[r.best];
    std::printf(
        "%zu markers, %zu shapes: best shape %d, MHD %.3f mm (Hausdorff %.3f, rms %.3f mm)\n",
        markers.size(), r.shapes.size(), best.shape, best.mhd.modified, best.mhd.classic,
        best.registration.rmsMm);
    std::printf("markers cover %.1f-%.1f mm of the shape; marker plane rms %.3f mm\n",
                best.coveredFromMm, best.coveredToMm, r.markerPlane.rmsMm);
  };
}

}  // namespace endoguide::app
