#include "model/instrument/model_params.h"

#include "model/base/error.h"

namespace endoguide {

EffectiveJoint effectiveJoint(const EndoscopeSpec& spec, const ModelParams& p) {
  EffectiveJoint j;
  j.u = p.u > 0 ? p.u : spec.jointU;
  j.v = p.v > 0 ? p.v : spec.jointV;
  j.thetaDeg = spec.jointThetaDeg(p.v, p.thetaDeg);
  return j;
}

int segmentSelectivity(const ModelParams& p) {
  return p.workspace == Workspace::Beam ? p.p : 1;
}
int closureSelectivity(const ModelParams& p) {
  return p.pLastSegment > 0 ? p.pLastSegment : p.p;
}

void checkModelParams(const ModelParams& p, const EndoscopeSpec& spec, const std::string& file) {
  auto bad = [&](const std::string& key, const std::string& message) {
    throw inputError(file.empty() ? (spec.file.empty() ? spec.name : spec.file) : file, 0,
                     "field 'model." + key + "': " + message);
  };
  auto within = [&](const char* key, long value, long lo, long hi) {
    if (value < lo || value > hi)
      bad(key, "must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  };
  if (p.u != 0) within("u", p.u, 1, 64);
  if (p.v != 0) within("v", p.v, 1, 64);
  if (p.thetaDeg < 0) bad("theta_deg", "must be > 0");
  within("n_prime", p.nPrime, 1, 64);
  if (p.k < 1 || p.k > p.nPrime) bad("k", "must be an integer in [1, n_prime]");
  within("p", p.p, 1, 100000);
  if (p.pLastSegment != 0) within("p_last_segment", p.pLastSegment, 1, 100000);
  if (p.closureLinks != 0) within("closure_links", p.closureLinks, 1, p.nPrime);
  if (p.maxRecursiveCalls < 1) bad("max_recursive_calls", "must be an integer >= 1");
  if (p.sampleSpacingMm < 0) bad("sample_spacing_mm", "must be > 0");
  within("threads", p.threads, 0, 64);
  if (p.activeBending && !spec.hasBendingSection)
    bad("active_bending", "the instrument has no bending section");
  const EffectiveJoint j = effectiveJoint(spec, p);
  if (!(j.v * j.thetaDeg < kMaxJointRangeDeg))
    bad(p.thetaDeg > 0 ? "theta_deg" : "v",
        "the joint range v * theta_deg = " + std::to_string(j.v * j.thetaDeg) + " deg must be < " +
            std::to_string(int(kMaxJointRangeDeg)) + " deg");
}

nlohmann::json modelParamsToJson(const ModelParams& p, const EndoscopeSpec& spec) {
  const EffectiveJoint j = effectiveJoint(spec, p);
  return {{"method", p.method == ModelMethod::Exact ? "exact" : "approx"},
          {"u", j.u},
          {"v", j.v},
          {"theta_deg", j.thetaDeg},
          {"n_prime", p.nPrime},
          {"k", p.k},
          {"p", p.p},
          {"p_last_segment", closureSelectivity(p)},
          {"workspace", p.workspace == Workspace::Beam ? "beam" : "last_segment"},
          {"closure_links", p.closureLinks > 0 ? p.closureLinks : p.nPrime},
          {"bending_joints", p.bendingJoints == BendingJoints::Same ? "same" : "flexibility"},
          {"uv_approx", p.uvApprox},
          {"active_bending", p.activeBending},
          {"max_recursive_calls", p.maxRecursiveCalls},
          {"alpha", spec.alpha},
          {"beta", spec.beta}};
}

}  // namespace endoguide
