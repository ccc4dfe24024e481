#include "planning/experiment_kcp.h"

#include <algorithm>
#include <array>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "model/base/atomic_file.h"
#include "model/base/error.h"
#include "model/instrument/tip_alignment.h"
#include "model/scenario/scenario.h"
#include "planning/k_coverage.h"
#include "planning/needle_grid.h"
#include "planning/needle_scans.h"
#include "planning/plot.h"
#include "planning/protocol.h"

namespace endoguide {

namespace fs = std::filesystem;

std::vector<Eigen::Vector2d> convexHull(std::vector<Eigen::Vector2d> pts) {
  auto less = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  };
  std::sort(pts.begin(), pts.end(), less);
  pts.erase(std::unique(pts.begin(), pts.end()), pts.end());
  if (pts.size() < 3) return pts;
  auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
  };
  std::vector<Eigen::Vector2d> h(2 * pts.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {  // lower hull
    while (k >= 2 && cross(h[k - 2], h[k - 1], pts[i]) <= 0) --k;
    h[k++] = pts[i];
  }
  for (std::size_t i = pts.size() - 1, t = k + 1; i > 0; --i) {  // upper hull
    while (k >= t && cross(h[k - 2], h[k - 1], pts[i - 1]) <= 0) --k;
    h[k++] = pts[i - 1];
  }
  h.resize(k - 1);  // the last point is the first
  return h;
}

namespace {

// Experiment 2.5's table: probability and sum per needle 1-6, %.
constexpr double kTextProbability[6] = {42, 28, 16, 4, 4, 3};
constexpr double kTextSum[6] = {42, 71, 86, 90, 94, 97};
constexpr int kTextViewpoints = 283;

// The needle domain's three projections: (x axis, y axis) of (alpha, beta, d).
constexpr int kAxes[3][2] = {{0, 1}, {0, 2}, {1, 2}};
const char* const kAxisLabel[3] = {"shaft rotation alpha (deg, from rotation zero)",
                                   "bending angle beta (deg)", "needle length d (mm)"};
const char* const kAxisName[3] = {"alpha", "beta", "d"};

// Relative paths of the scenario made absolute, so the derived copy can live elsewhere.
void absolutePaths(nlohmann::json& j, const Scenario& s) {
  auto fix = [&](nlohmann::json& holder, const char* key) {
    if (holder.is_object() && holder.contains(key) && holder[key].is_string())
      holder[key] = s.resolve(holder[key].get<std::string>());
  };
  fix(j, "endoscope");
  if (j.contains("anatomy"))
    for (const char* key : {"tree", "mesh", "ct"}) fix(j["anatomy"], key);
  if (j.contains("target")) fix(j["target"], "mesh");
  if (j.contains("targets") && j["targets"].is_array())
    for (nlohmann::json& t : j["targets"])
      if (t.is_object() && t.contains("target")) fix(t["target"], "mesh");
}

// Messages about the derived copy name the user's file instead.
std::string renamePath(std::string message, const std::string& from, const std::string& to) {
  for (std::size_t at = message.find(from); at != std::string::npos;
       at = message.find(from, at + to.size()))
    message.replace(at, from.size(), to);
  return message;
}

// Per viewpoint, its rows of `scans`.
std::vector<std::vector<int>> rowsByViewpoint(const Scans& scans) {
  std::vector<std::vector<int>> rows(scans.viewpoints);
  for (std::size_t r = 0; r < scans.rows(); ++r) rows[scans.viewpoint[r]].push_back(int(r));
  return rows;
}

Eigen::Vector3d row(const Scans& s, int r) {
  return {s.alphaDeg[r], s.betaDeg[r], s.dMm[r]};
}

// hulls[v][q]: the hull of viewpoint v's scan in projection q (empty: no scan).
using Hulls = std::vector<std::array<std::vector<Eigen::Vector2d>, 3>>;

Hulls scanHulls(const Scans& scans) {
  const std::vector<std::vector<int>> rows = rowsByViewpoint(scans);
  Hulls hulls(scans.viewpoints);
  for (int v = 0; v < scans.viewpoints; ++v)
    for (int q = 0; q < 3; ++q) {
      std::vector<Eigen::Vector2d> pts;
      pts.reserve(rows[v].size());
      for (int r : rows[v]) {
        const Eigen::Vector3d n = row(scans, r);
        pts.emplace_back(n[kAxes[q][0]], n[kAxes[q][1]]);
      }
      hulls[v][q] = convexHull(std::move(pts));
    }
  return hulls;
}

void appendPolygon(PlotSeries& s, const std::vector<Eigen::Vector2d>& polygon) {
  if (polygon.empty()) return;
  if (!s.xy.empty()) s.xy.emplace_back(NAN, NAN);
  s.xy.insert(s.xy.end(), polygon.begin(), polygon.end());
}

// The cell's outline in projection q.
void appendCell(PlotSeries& s, const Eigen::Vector3d& center, const Eigen::Vector3d& cell, int q) {
  const double x = center[kAxes[q][0]], y = center[kAxes[q][1]];
  const double hx = cell[kAxes[q][0]] / 2, hy = cell[kAxes[q][1]] / 2;
  if (!s.xy.empty()) s.xy.emplace_back(NAN, NAN);
  for (const auto& [dx, dy] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}, {-1, -1}})
    s.xy.emplace_back(x + dx * hx, y + dy * hy);
}

struct Box {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
};

// An empty panel of projection q (kAxes) of the box: titles, labels, ranges.
PlotPanel projectionPanel(const Box& box, int q) {
  PlotPanel panel;
  const int ax = kAxes[q][0], ay = kAxes[q][1];
  panel.title = std::string(kAxisName[ay]) + " against " + kAxisName[ax];
  panel.xLabel = kAxisLabel[ax], panel.yLabel = kAxisLabel[ay];
  panel.xRange = {box.lo[ax], box.hi[ax]}, panel.yRange = {box.lo[ay], box.hi[ay]};
  return panel;
}

// The cell boundaries of N^Delta within the box, as a thin grey line series.
PlotSeries cellGrid(const NeedleGrid& grid, const Box& box, int q) {
  PlotSeries s =
      plotSeries("cell boundaries of N^Delta", PlotStyle::Line, {0.55, 0.72, 0.9, 1}, 0.8);
  for (int side = 0; side < 2; ++side) {
    const int a = kAxes[q][side], b = kAxes[q][1 - side];
    const double first = grid.origin[a] - grid.cell[a] / 2;
    for (double v = first + std::floor((box.lo[a] - first) / grid.cell[a]) * grid.cell[a];
         v <= box.hi[a] + 1e-9; v += grid.cell[a]) {
      Eigen::Vector2d p0, p1;
      p0[side] = p1[side] = v;
      p0[1 - side] = box.lo[b], p1[1 - side] = box.hi[b];
      if (!s.xy.empty()) s.xy.emplace_back(NAN, NAN);
      s.xy.push_back(p0), s.xy.push_back(p1);
    }
  }
  return s;
}

struct Needle {
  Eigen::Vector3d center;  // cell centre (alpha wrapped into (-180, 180]), deg, deg, mm
  int gained = 0;          // |V_i| after removing earlier needles' viewpoints
  double probability = 0, cumulative = 0;  // |V_i| / |P|, their sum
};

Eigen::Vector3d wrapped(Eigen::Vector3d c) {
  c.x() = std::remainder(c.x(), 360.0);
  if (c.x() <= -180) c.x() += 360;
  return c;
}

std::string fmt(const char* f, double a) {
  char b[64];
  std::snprintf(b, sizeof b, f, a);
  return b;
}

std::string needleText(const Needle& n) {
  return "alpha " + fmt("%.0f", n.center.x()) + " deg, beta " + fmt("%.0f", n.center.y()) +
         " deg, d " + fmt("%.0f", n.center.z()) + " mm";
}

// Figure 2.7 (a), (b), ...: the needle domain after `step` greedy picks.
PlotFigure stepFigure(const Hulls& hulls, const std::vector<char>& remaining,
                      const CoverageProblem& pr, const std::vector<int>& cells,
                      const std::vector<Needle>& needles, int step, const Box& box,
                      const std::string& setup) {
  const int P = pr.viewpoints;
  const int left = int(std::count(remaining.begin(), remaining.end(), 1));
  PlotFigure f;
  f.widthPx = 1650;
  f.heightPx = 620;
  const char letter = char('a' + std::min(step, 25));
  f.title = "Experiment 2.5, kCP_Greedy (Figure 2.7 (" + std::string(1, letter) + ")): ";
  f.title += step == 0 ? "the scans of all " + std::to_string(P) + " candidate shapes"
                       : "after needle " + std::to_string(step) + ", " + std::to_string(left) +
                             " of " + std::to_string(P) + " candidate shapes not yet covered";
  for (int q = 0; q < 3; ++q) {
    PlotPanel panel = projectionPanel(box, q);
    const int ax = kAxes[q][0], ay = kAxes[q][1];
    if (q == 0)  // room above the data for the legend and the notes
      panel.yRange[1] += 0.45 * (box.hi[ay] - box.lo[ay]);
    panel.series.push_back(cellGrid(pr.grid, box, q));
    // One series per colour of the cycle; a shape's scan keeps its colour in every frame.
    std::vector<PlotSeries> fills;
    for (int c = 0; c < 8; ++c) {
      PlotColour colour = plotColour(c);
      colour.a = 0.10;
      fills.push_back(plotSeries("", PlotStyle::Polygons, colour, 0.5));
    }
    fills[0].label = "scan of a shape not yet covered (hull)";
    for (int v = 0; v < P; ++v)
      if (remaining[v]) appendPolygon(fills[v % 8], hulls[v][q]);
    for (PlotSeries& s : fills) panel.series.push_back(std::move(s));
    const std::string before = step == 2  ? "cell of needle 1"
                               : step > 2 ? "cells of needles 1-" + std::to_string(step - 1)
                                          : "";
    PlotSeries chosen = plotSeries(before, PlotStyle::Line, {0, 0, 0, 1}, 1.5);
    PlotSeries latest = plotSeries(step > 0 ? "cell of needle " + std::to_string(step) : "",
                                   PlotStyle::Line, {0.85, 0.1, 0.1, 1}, 2.5);
    for (int i = 0; i < step; ++i) {
      appendCell(i + 1 == step ? latest : chosen, pr.center(cells[i]), pr.grid.cell, q);
      const Eigen::Vector3d c = pr.center(cells[i]);
      const Eigen::Vector2d at(c[ax], c[ay]);
      auto same = std::find_if(panel.labels.begin(), panel.labels.end(),
                               [&](const PlotLabel& l) { return (l.at - at).norm() < 1e-6; });
      const PlotColour red{0.85, 0.1, 0.1, 1};
      if (same != panel.labels.end()) {  // cells one behind the other in this projection
        same->text += ", " + std::to_string(i + 1);
        if (i + 1 == step) same->colour = red;
      } else {
        panel.labels.push_back(
            {at, std::to_string(i + 1), i + 1 == step ? red : PlotColour{}, 14, true});
      }
    }
    if (!chosen.xy.empty()) panel.series.push_back(chosen);
    if (!latest.xy.empty()) panel.series.push_back(latest);
    panel.legend = q == 0;
    if (q == 0) {
      panel.notes.push_back(setup);
      if (step > 0) {
        const Needle& n = needles[step - 1];
        panel.notes.push_back("needle " + std::to_string(step) + ": " + needleText(n));
        panel.notes.push_back("  " + std::to_string(n.gained) +
                              " shapes = " + fmt("%.1f", 100 * n.probability) + " %, sum " +
                              fmt("%.1f", 100 * n.cumulative) + " %");
      }
    }
    f.panels.push_back(std::move(panel));
  }
  return f;
}

// Figures 2.5/2.6: the scans of ten shapes, each its own colour, 0.5 alpha.
// `shown`: indices into `hulls`; `numbers`: the shapes' numbers (1-based) in P.
PlotFigure tenScans(const Hulls& hulls, const std::vector<int>& shown,
                    const std::vector<int>& numbers, const std::string& title,
                    const std::string& model, const Box& box) {
  PlotFigure f;
  f.widthPx = 1650;
  f.heightPx = 620;
  f.title = title;
  for (int q = 0; q < 3; ++q) {
    PlotPanel panel = projectionPanel(box, q);
    for (std::size_t i = 0; i < shown.size(); ++i) {
      // The plot cycle has 8 colours: two more for ten scans.
      PlotColour c = i < 8    ? plotColour(int(i))
                     : i == 8 ? PlotColour{0.55, 0.25, 0.1}
                              : PlotColour{0.1, 0.2, 0.5};
      c.a = 0.5;
      PlotSeries s = plotSeries(q == 0 ? "shape " + std::to_string(numbers[i]) : "",
                                PlotStyle::Polygons, c, 0.8);
      appendPolygon(s, hulls[shown[i]][q]);
      if (s.xy.empty()) s.xy.emplace_back(NAN, NAN), s.label += " (no scan)";
      panel.series.push_back(std::move(s));
    }
    panel.legend = q == 0;
    if (q == 0) panel.notes.push_back("tip model " + model);
    f.panels.push_back(std::move(panel));
  }
  return f;
}

// The probabilities per needle beside the text's (bars as thick segments).
PlotFigure probabilityFigure(const std::vector<Needle>& needles, int P) {
  PlotFigure f;
  f.widthPx = 1000;
  f.heightPx = 560;
  f.title = "Experiment 2.5: probability of success per needle (|V_i| / |P|)";
  PlotPanel p;
  p.title = "measured (|P| = " + std::to_string(P) + ") and the text's table (|P| = 283)";
  p.xLabel = "needle i";
  p.yLabel = "probability (%)";
  PlotSeries mine = plotSeries("measured, per needle", PlotStyle::Segments, plotColour(0), 14);
  PlotSeries text = plotSeries("text, per needle", PlotStyle::Segments, plotColour(1), 14);
  mine.buttEnds = text.buttEnds = true;
  PlotSeries mineSum = plotSeries("measured, sum", PlotStyle::LinePoints, plotColour(0), 2);
  PlotSeries textSum = plotSeries("text, sum", PlotStyle::LinePoints, plotColour(1), 2);
  for (std::size_t i = 0; i < needles.size(); ++i) {
    const double x = double(i + 1);
    mine.xy.emplace_back(x - 0.15, 0), mine.xy.emplace_back(x - 0.15, 100 * needles[i].probability);
    mineSum.xy.emplace_back(x, 100 * needles[i].cumulative);
  }
  for (int i = 0; i < 6; ++i) {
    text.xy.emplace_back(i + 1 + 0.15, 0), text.xy.emplace_back(i + 1 + 0.15, kTextProbability[i]);
    textSum.xy.emplace_back(i + 1, kTextSum[i]);
  }
  p.series = {mine, text, mineSum, textSum};
  p.yRange = {0, 105};
  p.xRange = {0.4, std::max<double>(6, double(needles.size())) + 0.6};
  f.panels = {p};
  return f;
}

}  // namespace

std::vector<fs::path> kcpExperiment(const ExperimentOptions& o, const fs::path& dir,
                                    std::string& summary) {
  const auto start = std::chrono::steady_clock::now();
  const std::string scenarioPath =
      o.scenario.empty() ? o.sourceDir + "/assets/scenarios/demo-lung-gif100.json" : o.scenario;
  const Scenario original = readScenario(scenarioPath);
  // The same scenario with the experiment's workspace: |P| = 283 shapes.
  nlohmann::json derived = original.json;
  absolutePaths(derived, original);
  if (!derived.contains("model") || !derived["model"].is_object())
    derived["model"] = nlohmann::json::object();
  if (o.workspaceSize > 0) derived["model"]["p"] = o.workspaceSize;
  if (!o.workspaceMode.empty()) derived["model"]["workspace"] = o.workspaceMode;
  if (o.threads > 0) derived["model"]["threads"] = o.threads;
  makeOutputDirectories(dir);
  const fs::path derivedPath = dir / "kcp-scenario.json";
  writeTextAtomically(derivedPath, derived.dump(1) + "\n");
  PlanOptions po;
  po.render = false;
  std::vector<Protocol> plans;
  try {
    plans = planProtocols(derivedPath.string(), po);
  } catch (const InputError& e) {
    throw InputError(renamePath(e.what(), derivedPath.string(), scenarioPath));
  } catch (const InfeasibleError& e) {
    throw InfeasibleError(renamePath(e.what(), derivedPath.string(), scenarioPath));
  }
  const Protocol& plan = plans.front();  // the first target in the staging order

  // Algorithm 2.1 on the plan's scans, until 99.9 % of P is covered (Figure 2.7 (l)).
  const CoverageProblem pr = buildCoverage(plan.scans, plan.settings.cell);
  const int P = pr.viewpoints, coverable = coverableViewpoints(pr);
  const int goal = std::min(coverable, int(std::ceil(o.coverGoal * P - 1e-9)));
  const CoverageSolution greedy = greedyUntil(pr, std::max(1, pr.cells()), goal);
  std::vector<Needle> needles;
  std::vector<char> remaining(P, 1);
  std::vector<std::vector<char>> remainingAfter{remaining};  // [step]
  double cumulative = 0;
  for (std::size_t i = 0; i < greedy.cells.size(); ++i) {
    const std::uint64_t* set = pr.set(greedy.cells[i]);
    int gained = 0;
    for (int v = 0; v < P; ++v)
      if (remaining[v] && (set[v / 64] >> (v % 64) & 1)) remaining[v] = 0, ++gained;
    // The greedy's |V_i| is the count of shapes this cell removes: checked, not assumed.
    if (gained != greedy.gained[i])
      throw std::logic_error("experiment kcp: needle " + std::to_string(i + 1) + " removes " +
                             std::to_string(gained) + " shapes, the greedy says " +
                             std::to_string(greedy.gained[i]));
    cumulative += double(gained) / P;
    needles.push_back(
        {wrapped(pr.center(greedy.cells[i])), gained, double(gained) / P, cumulative});
    remainingAfter.push_back(remaining);
  }
  // The plan's own needles (its k and coverage) must be the first of these.
  for (std::size_t i = 0; i < plan.needles.size() && i < needles.size(); ++i)
    if (plan.needles[i].viewpoints != needles[i].gained)
      throw std::logic_error("experiment kcp: the plan's needle " + std::to_string(i + 1) +
                             " differs from the greedy sequence's");

  // The pictures' common frame: every scan, padded by half a cell.
  Box box;
  for (std::size_t r = 0; r < plan.scans.rows(); ++r) {
    const Eigen::Vector3d n = row(plan.scans, int(r));
    box.lo = box.lo.cwiseMin(n), box.hi = box.hi.cwiseMax(n);
  }
  box.lo -= pr.grid.cell / 2, box.hi += pr.grid.cell / 2;
  const Hulls hulls = scanHulls(plan.scans);
  const std::string model =
      plan.settings.tipModel == TipModel::Free ? "f_free" : "f_coll (collision)";
  const std::string setup = "|P| = " + std::to_string(P) + " shapes, " +
                            std::to_string(plan.targetPoints.size()) + " target points, cells " +
                            fmt("%g", pr.grid.cell.x()) + " x " + fmt("%g", pr.grid.cell.y()) +
                            " x " + fmt("%g", pr.grid.cell.z()) + ", " + model;

  std::vector<fs::path> paths = {derivedPath};
  std::vector<PlotFigure> pages;
  for (int step = 0; step <= int(needles.size()); ++step) {
    pages.push_back(
        stepFigure(hulls, remainingAfter[step], pr, greedy.cells, needles, step, box, setup));
    char name[32];
    std::snprintf(name, sizeof name, "kcp-step-%02d.png", step);
    paths.push_back(dir / name);
    writePlotPng(pages.back(), paths.back().string());
  }
  paths.push_back(dir / "kcp-steps.pdf");
  writePlotPdf(pages, paths.back().string());

  // Figures 2.5/2.6: ten shapes spread over P, f_free (computed here) and the plan's model.
  std::vector<int> shown;
  for (int i = 0; i < std::min(10, P); ++i) {
    const int v = P <= 10 ? i : int(std::lround(i * (P - 1) / 9.0));
    if (shown.empty() || shown.back() != v) shown.push_back(v);
  }
  std::vector<Eigen::Isometry3d> frames;
  std::vector<Eigen::Vector3d> passive;
  for (int v : shown) {
    const InstrumentShape& s = plan.workspace[v];
    frames.push_back(s.worldFromLink[s.firstLink(LinkPart::Sleeve1)]);
    passive.push_back(frames.back().linear().transpose() *
                      s.worldFromLink[s.firstLink(LinkPart::Sleeve2)].linear().col(2));
  }
  ScanOptions so;
  so.model = TipModel::Free;
  so.alphaZeroDeg = plan.rollZeroDeg;
  so.threads = o.threads;
  const Scans freeScans =
      scanTargets(tipGeometry(plan.spec), frames, plan.targetPoints, nullptr, so, passive);
  const Hulls freeHulls = scanHulls(freeScans);
  Box tenBox;  // both figures on the same axes: f_coll's scans are parts of f_free's
  for (const Scans* s : {&freeScans, &plan.scans})
    for (std::size_t r = 0; r < s->rows(); ++r)
      if (s == &freeScans || std::count(shown.begin(), shown.end(), s->viewpoint[r])) {
        const Eigen::Vector3d n = row(*s, int(r));
        tenBox.lo = tenBox.lo.cwiseMin(n), tenBox.hi = tenBox.hi.cwiseMax(n);
      }
  tenBox.lo.array() -= 1, tenBox.hi.array() += 1;
  std::vector<int> freeShown(shown.size()), numbers(shown.size());
  for (std::size_t i = 0; i < shown.size(); ++i) freeShown[i] = int(i), numbers[i] = shown[i] + 1;
  const PlotFigure freeFigure = tenScans(
      freeHulls, freeShown, numbers, "Experiment 2.5 (Figure 2.5): ten scans of the target, f_free",
      "f_free (no walls)", tenBox);
  const PlotFigure collFigure =
      tenScans(hulls, shown, numbers, "Experiment 2.5 (Figure 2.6): the same ten scans, " + model,
               model, tenBox);
  for (const auto& [figure, stem] :
       {std::pair{&freeFigure, "kcp-scans-free"}, std::pair{&collFigure, "kcp-scans-collision"}}) {
    paths.push_back(dir / (std::string(stem) + ".png"));
    writePlotPng(*figure, paths.back().string());
    paths.push_back(dir / (std::string(stem) + ".svg"));
    writePlotSvg(*figure, paths.back().string());
  }
  const PlotFigure probability = probabilityFigure(needles, P);
  paths.push_back(dir / "kcp.png");
  writePlotPng(probability, paths.back().string());
  paths.push_back(dir / "kcp.svg");
  writePlotSvg(probability, paths.back().string());

  // The table beside the text's.
  std::string csv =
      "needle,alpha_deg,beta_deg,d_mm,shapes,probability,cumulative,text_probability,"
      "text_cumulative\n";
  nlohmann::json rows = nlohmann::json::array();
  for (std::size_t i = 0; i < needles.size(); ++i) {
    const Needle& n = needles[i];
    const bool inText = i < 6;
    char line[256];
    std::snprintf(line, sizeof line, "%zu,%.1f,%.1f,%.1f,%d,%.4f,%.4f,%s,%s\n", i + 1, n.center.x(),
                  n.center.y(), n.center.z(), n.gained, n.probability, n.cumulative,
                  inText ? fmt("%.2f", kTextProbability[i] / 100).c_str() : "",
                  inText ? fmt("%.2f", kTextSum[i] / 100).c_str() : "");
    csv += line;
    nlohmann::json r = {{"needle", i + 1},           {"alpha_deg", n.center.x()},
                        {"beta_deg", n.center.y()},  {"d_mm", n.center.z()},
                        {"shapes", n.gained},        {"probability", n.probability},
                        {"cumulative", n.cumulative}};
    if (inText)
      r["text_probability"] = kTextProbability[i] / 100, r["text_cumulative"] = kTextSum[i] / 100;
    rows.push_back(r);
  }
  nlohmann::json planNeedles = nlohmann::json::array();
  for (const ProtocolNeedle& n : plan.needles)
    planNeedles.push_back({{"needle", n.index}, {"shapes", n.viewpoints}});
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  const nlohmann::json json = {
      {"experiment", "kcp"},
      {"scenario", scenarioPath},
      {"derived_scenario", derivedPath.filename().string()},
      {"anatomy", plan.anatomySource},
      {"endoscope", plan.spec.name},
      {"target", plan.targetName.empty() ? plan.target.field : plan.targetName},
      {"target_points", plan.targetPoints.size()},
      {"biopsy_site", plan.site.description},
      {"biopsy_depth_mm", plan.biopsyDepthMm},
      {"rotation_zero_deg", plan.rollZeroDeg},
      {"workspace", plan.params.workspace == Workspace::Beam ? "beam" : "last_segment"},
      {"p_requested", plan.params.p},
      {"shapes", P},
      {"tip_model", plan.settings.tipModel == TipModel::Free ? "free" : "collision"},
      {"cell", {pr.grid.cell.x(), pr.grid.cell.y(), pr.grid.cell.z()}},
      {"scan_rows", plan.scans.rows()},
      {"cells", pr.cells()},
      {"coverable_shapes", coverable},
      {"shapes_without_scan", P - coverable},
      {"cover_goal", o.coverGoal},
      {"goal_shapes", goal},
      {"covered_shapes", greedy.covered},
      {"steps", needles.size()},
      {"needles", rows},
      {"plan_needles", planNeedles},
      {"ten_scans_shapes", shown},
      {"text",
       {{"shapes", kTextViewpoints},
        {"probability", std::vector<double>(kTextProbability, kTextProbability + 6)},
        {"cumulative", std::vector<double>(kTextSum, kTextSum + 6)}}},
      {"elapsed_ms", ms},
      {"note", "elapsed_ms varies from run to run; everything else is deterministic"}};
  paths.push_back(dir / "kcp.csv");
  writeTextAtomically(paths.back(), csv);
  paths.push_back(dir / "kcp.json");
  writeTextAtomically(paths.back(), json.dump(1) + "\n");

  summary = "kcp (Experiment 2.5): " + setup + ", " + std::to_string(needles.size()) +
            " greedy steps to " + fmt("%.1f", 100.0 * greedy.covered / P) + " %";
  if (coverable < P)
    summary += " (" + std::to_string(P - coverable) + " shapes reach no target point: at most " +
               fmt("%.1f", 100.0 * coverable / P) + " %)";
  summary += "\n";
  summary += "  needle  alpha   beta    d    shapes  prob.  sum   | text prob. sum\n";
  for (std::size_t i = 0; i < needles.size(); ++i) {
    char line[200];
    std::snprintf(line, sizeof line, "  %4zu  %6.0f %6.0f %5.0f  %6d  %5.1f %5.1f", i + 1,
                  needles[i].center.x(), needles[i].center.y(), needles[i].center.z(),
                  needles[i].gained, 100 * needles[i].probability, 100 * needles[i].cumulative);
    summary += line;
    if (i < 6) summary += " | " + fmt("%4.0f", kTextProbability[i]) + fmt("%5.0f", kTextSum[i]);
    summary += "\n";
  }
  return paths;
}

}  // namespace endoguide
