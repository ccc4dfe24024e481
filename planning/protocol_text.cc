// The instructions of Figure 3.7 with the patient's values (l, alpha_i,
// beta_i, d_i, p_i), both variants of lines 6-7, and the sign conventions.
#include <cstdio>
#include <string>

#include "planning/protocol.h"
#include "planning/protocol_sheet.h"
#include "planning/registration.h"

namespace endoguide {

namespace {

std::string printf1(const char* f, double a) {
  char b[256];
  std::snprintf(b, sizeof b, f, a);
  return b;
}
std::string printf2(const char* f, double a, double c) {
  char b[256];
  std::snprintf(b, sizeof b, f, a, c);
  return b;
}

std::string printf3(const char* f, double a, double c, double d) {
  char b[256];
  std::snprintf(b, sizeof b, f, a, c, d);
  return b;
}

// Plain text of a pango markup line.
std::string plain(const std::string& markup) {
  std::string out;
  bool tag = false;
  for (char c : markup) {
    if (c == '<')
      tag = true;
    else if (c == '>')
      tag = false;
    else if (!tag)
      out += c;
  }
  for (const auto& [from, to] :
       {std::pair<std::string, std::string>{"&lt;", "<"}, {"&gt;", ">"}, {"&amp;", "&"}})
    for (std::size_t at; (at = out.find(from)) != std::string::npos;)
      out.replace(at, from.size(), to);
  return out;
}

// Steps 1-5 for the first target: the carina registration (Section 3.2.3).
void registration(const Protocol& p, const std::string& right, const std::string& left,
                  std::vector<std::string>& m) {
  m.push_back(
      printf1("Touch the main carina with the bronchoscope tip (model: at %.0f mm from the "
              "reference point behind the vocal cords).",
              p.carinaTouchDepthMm));
  m.push_back("Move the stopper to the mouthpiece (zero of the insertion depth).");
  m.push_back(
      printf2("Withdraw the bronchoscope <b>%.0f mm</b> to the rotation site (model: %.0f mm).",
              kRotationSiteBackMm, p.rotationSiteDepthMm));
  m.push_back(
      "Rotate the shaft until the carina appears vertical in the bronchoscope's view: the two "
      "main-bronchus openings side by side, <b>the right main bronchus on the " +
      right + " of the image</b> (the left one on the " + left +
      "), as in the registration view (R, L). Not the twin 180° away: there every α would be "
      "180° off.");
  m.push_back(
      "Move the stopper to the mouthpiece and set its rotation pointer to <b>0°</b> (zero of the "
      "shaft rotation).");
}

// Steps 1-5 for a later target: back to the rotation site, the registration
// kept (no second carina touch), so the step numbers stay those of Figure 3.7.
void registrationKept(const Protocol& p, const std::string& right, std::vector<std::string>& m) {
  m.push_back(
      "Previous target done: retract the needle and straighten the tip. The registration of "
      "target 1 stays: no second carina touch, rotation zero and the insertion zero are kept.");
  m.push_back("Unlock the stopper.");
  m.push_back(p.previousMoveMm >= 0
                  ? printf2("Withdraw the bronchoscope <b>%.0f mm</b> (the previous target's step "
                            "6) to the rotation site (model: %.0f mm).",
                            p.previousMoveMm, p.rotationSiteDepthMm)
                  : printf2("Advance the bronchoscope <b>%.0f mm</b> (the previous target's step "
                            "6) to the rotation site (model: %.0f mm).",
                            -p.previousMoveMm, p.rotationSiteDepthMm));
  m.push_back(
      "Rotate the shaft back until the stopper's rotation pointer reads <b>0°</b>; check "
      "the carina vertical, <b>the right main bronchus on the " +
      right + " of the image</b>, as in the registration view (R, L).");
  m.push_back(
      "Move the stopper to the mouthpiece (the insertion zero at the rotation site again).");
}

}  // namespace

void writeInstructions(Protocol& p) {
  std::vector<std::string>& m = p.instructionMarkup;
  m.clear();
  const double l = p.insertionDepthMm;
  const std::string right = p.rightBronchusImageSide.empty() ? "left" : p.rightBronchusImageSide;
  const std::string left = right == "left" ? "right" : "left";
  if (p.targetIndex > 1)
    registrationKept(p, right, m);
  else
    registration(p, right, left, m);
  const double move = p.biopsyDepthMm - p.rotationSiteDepthMm;
  if (p.distal) {  // Figure 3.7, left column: the site lies distal of the rotation site
    const std::string how = p.biopsyDepthMm >= p.carinaTouchDepthMm
                                ? printf2("l + %.0f mm, l = %.0f mm", kRotationSiteBackMm, l)
                                : printf2(
                                      "%.0f mm - l, l = %.0f mm: the site lies between the "
                                      "rotation site and the carina",
                                      kRotationSiteBackMm, l);
    m.push_back(printf1("Move the stopper <b>%.0f mm</b> away from the mouthpiece (", move) + how +
                ") and lock the stopper.");
    m.push_back("Insert the bronchoscope into the branch of the biopsy site (" +
                escapeMarkup(p.site.description) + ") until the stopper hits the mouthpiece.");
  } else {  // right column: proximal of the rotation site
    m.push_back(printf3("Withdraw the bronchoscope <b>%.0f mm</b> (l - %.0f mm, l = %.0f mm).",
                        -move, kRotationSiteBackMm, l));
    m.push_back("Move the stopper back to the mouthpiece and lock the stopper.");
  }
  m.push_back(
      "Rotate the shaft until the stopper's rotation pointer points to <b>α<sub>i</sub></b> "
      "degrees (needle table; + = clockwise as seen by the operator).");
  m.push_back(
      "Set the bending wheel to <b>the wheel angle for β<sub>i</sub></b> (needle table; + = tip "
      "up, toward the top of the image).");
  m.push_back(
      "Insert the needle <b>d<sub>i</sub> mm</b> beyond the working-channel outlet and aspirate. "
      "Retract the needle, straighten the tip and repeat 8-10 with the next needle, in the table's "
      "order.");
  p.instructions.clear();
  for (const std::string& line : m) p.instructions.push_back(plain(line));
  for (const ProtocolNeedle& n : p.needles) {
    char b[320];
    std::snprintf(
        b, sizeof b,
        "Needle %d (lines 8-10): rotate the shaft to %+.0f deg, set the bending wheel to %+.0f deg "
        "(tip angle %.0f deg), insert the needle %.0f mm; probability %.1f %%, cumulative %.1f %%.",
        n.index, n.alphaDeg, n.wheelDeg, n.betaDeg, n.dMm, 100 * n.probability, 100 * n.cumulative);
    p.instructions.push_back(b);
  }
  p.conventions =
      "Shaft rotation α: degrees from rotation zero (the carina vertical, line 4), read on the "
      "mouthpiece goniometer; + = clockwise as seen by the operator looking along the scope into "
      "the "
      "patient (right-handed about the viewing direction; the video image then turns "
      "counter-clockwise). "
      "Bending wheel: degrees on the wheel's scale, + = tip up (toward the top of the video "
      "image); the "
      "tip angle β in brackets is from a straight tip. Needle length d: mm beyond the "
      "working-channel "
      "outlet (0 = just inside). Insertion: mm on the stopper from the carina zero. "
      "Probability: share of the model's candidate positions the needle hits.";
}

}  // namespace endoguide
