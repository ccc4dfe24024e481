#pragma once
// The instrument model's parameters (Chapter 1: the joint u, v, theta, the
// ~FST's n', k, the selectivity p) and the one place they are checked.
#include <nlohmann/json.hpp>
#include <string>

#include "model/instrument/endoscope_spec.h"

namespace endoguide {

enum class ModelMethod { Approx, Exact };  // ~FST (Alg. 1.9) or createFST (Alg. 1.3)

// The candidate set P of the ~FST: Section 1.5.2 keeps p = 1 through the
// segments and relaxes the selectivity on the last segment only
// (LastSegment, the default); Beam keeps the p best partial instruments
// in every segment.
enum class Workspace { LastSegment, Beam };

// The bending section's passive joints (Section 1.4.2): the same
// maneuverability as the shaft's (Same, the default), or as many
// increments as f~(l_b, r) allows for their shorter links (Flexibility).
enum class BendingJoints { Same, Flexibility };

struct ModelParams {
  ModelMethod method = ModelMethod::Approx;
  int u = 0;             // rotation axes per joint; 0 = the spec's
  int v = 0;             // rotation increments per axis; 0 = the spec's
  double thetaDeg = 0;   // increment, deg; 0 = the spec's (or f~(l, r) / v)
  int nPrime = 6;        // ~FST: sub-instrument ("tentacle") length n', links
  int k = 2;             // ~FST: segment length k < n', links
  int p = 1;             // selectivity: the workspace size |P| (shapes returned)
  int pLastSegment = 0;  // selectivity of the last (closure) segment; 0 = p. Shapes returned.
  Workspace workspace = Workspace::LastSegment;  // where p applies (above)
  int closureLinks = 0;  // ~FST: the closure sub-instrument's longest length; 0 = n' (Eq. 1.9)
  BendingJoints bendingJoints = BendingJoints::Same;  // passive bending-section joints
  bool uvApprox = true;  // ~FST: the (u, v)-approximation (Alg. 1.1): v trees of u + 1 sons
  bool activeBending =
      false;  // bending-section joints get the spec's activeJointRangeDeg (Fig. 1.32)
  long maxRecursiveCalls = 200'000'000;  // budget; exceeded -> InfeasibleError
  double sampleSpacingMm = 0;            // geometry filter: axis samples every this, mm; 0 = auto
  int threads = 0;  // worker threads for the v trees; 0 = hardware; results do not depend on it
  // FST pruning by the bend still needed and, at p = 1, the previous tentacle as
  // a hint (FstProblem::hint): exact (tests compare with off).
  bool bendBound = true;
  // Keep ~FST's sub-instruments in SimulationResult::tentacles (pictures
  // only: Figures 1.24/1.27); no effect on the shapes.
  bool keepTentacles = false;
};

// The joint a simulation uses (Def. 1.4.4-1.4.6): the parameters'
// overrides, else the spec's.
struct EffectiveJoint {
  int u = 0, v = 0;     // axes, increments per axis
  double thetaDeg = 0;  // increment, deg (EndoscopeSpec::jointThetaDeg)
};
EffectiveJoint effectiveJoint(const EndoscopeSpec& spec, const ModelParams& params);

// Selectivity of the segments before the closure and of the closure.
int segmentSelectivity(const ModelParams& params);
int closureSelectivity(const ModelParams& params);

// Checks every parameter against its range and the joint range v theta
// against kMaxJointRangeDeg; InputError "file: field 'model.<key>': ...".
// `file` is where the parameters were read ("" = the spec's file).
void checkModelParams(const ModelParams& params, const EndoscopeSpec& spec,
                      const std::string& file = "");

nlohmann::json modelParamsToJson(const ModelParams& params, const EndoscopeSpec& spec);

}  // namespace endoguide
