#include "planning/experiment_figures.h"

#include <Eigen/Dense>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "model/anatomy/phantoms.h"
#include "model/base/atomic_file.h"
#include "model/base/error.h"
#include "model/instrument/instrument_model.h"
#include "model/scenario/instrument_scenario.h"
#include "model/scenario/scenario.h"
#include "planning/experiment_kcp.h"
#include "planning/experiment_tentacles.h"
#include "planning/plot.h"

namespace endoguide {

namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

// Least-squares polynomial of `degree` through (x, y); coefficients highest power first.
Eigen::VectorXd polyfit(const std::vector<double>& x, const std::vector<double>& y, int degree) {
  Eigen::MatrixXd a(x.size(), degree + 1);
  for (size_t i = 0; i < x.size(); ++i)
    for (int d = 0; d <= degree; ++d) a(i, d) = std::pow(x[i], degree - d);
  return a.colPivHouseholderQr().solve(Eigen::Map<const Eigen::VectorXd>(y.data(), y.size()));
}
double polyval(const Eigen::VectorXd& c, double x) {
  double y = 0;
  for (int i = 0; i < c.size(); ++i) y = y * x + c[i];
  return y;
}
std::string polyText(const Eigen::VectorXd& c) {
  std::string s = "y =";
  char term[64];
  for (int i = 0; i < c.size(); ++i) {
    const int power = int(c.size()) - 1 - i;
    std::snprintf(term, sizeof term, " %s %.4g%s",
                  i == 0 ? (c[i] < 0 ? "-" : "") : (c[i] < 0 ? "-" : "+"), std::abs(c[i]),
                  power == 0   ? ""
                  : power == 1 ? " n"
                               : (" n^" + std::to_string(power)).c_str());
    s += term;
  }
  return s;
}
nlohmann::json coefficients(const Eigen::VectorXd& c) {
  return std::vector<double>(c.data(), c.data() + c.size());
}

const char* const kCatheterName = "catheter 1.5 mm, 2.4 mm links (Experiments 1.1/1.2)";

std::vector<std::filesystem::path> complexity(const ExperimentOptions& o,
                                              const std::filesystem::path& dir,
                                              std::string& summary) {
  AirwayOptions ao;
  ao.sdfSpacing = 0.3;
  ao.buildSurface = false;
  const Airway vessel = bentTube({30, 2, 15, 90}, ao);
  const EndoscopeSpec fstSpec = uniformShaftSpec(kCatheterName, 2.4, 1.5, 5, 8, 1, 10);
  const EndoscopeSpec approxSpec = uniformShaftSpec(kCatheterName, 2.4, 1.5, 5, 8, 20, 2);
  ModelParams exact, approx;
  exact.method = ModelMethod::Exact;
  exact.threads = approx.threads = o.threads;
  // The text's createFST counts calls without the bend bound (issue 11's pruning).
  exact.bendBound = approx.bendBound = false;
  approx.nPrime = 10;
  approx.k = 5;
  StartPose start;  // at the tube's top, down -z, bending toward +x
  start.worldFromStart.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();
  start.worldFromStart.translation() = Eigen::Vector3d(0, 0, -0.5);
  std::vector<double> n, fst, tilde, fstMs, tildeMs;
  for (int links = 1; links <= o.maxLinks; ++links) {
    const double depth = links * 2.4;
    n.push_back(links);
    const SimulationResult a = simulate(vessel, fstSpec, exact, depth, start);
    const SimulationResult b = simulate(vessel, approxSpec, approx, depth, start);
    if (a.stuck || b.stuck)
      throw InfeasibleError("experiment complexity: the catheter is stuck at n = " +
                            std::to_string(links));
    fst.push_back(double(a.recursiveCalls));
    tilde.push_back(double(b.recursiveCalls));
    fstMs.push_back(a.elapsedMs);
    tildeMs.push_back(b.elapsedMs);
  }
  const Eigen::VectorXd p4 = polyfit(n, fst, 4), p1 = polyfit(n, tilde, 1);
  Eigen::VectorXd text4(5), text1(2);
  text4 << 1.1, -39.4, 426.3, -1339.5, 538.7;
  text1 << 761.4, 4358;
  std::string csv = "n,fst_calls,approx_calls,fst_fit,approx_fit,fst_ms,approx_ms\n";
  char row[200];
  for (size_t i = 0; i < n.size(); ++i) {
    std::snprintf(row, sizeof row, "%d,%.0f,%.0f,%.1f,%.1f,%.3f,%.3f\n", int(n[i]), fst[i],
                  tilde[i], polyval(p4, n[i]), polyval(p1, n[i]), fstMs[i], tildeMs[i]);
    csv += row;
  }
  const nlohmann::json json = {
      {"experiment", "complexity"},
      {"vessel", "bent tube: radius 2 mm, two 30 mm straight parts, 90 deg arc of 15 mm radius"},
      {"catheter", "diameter 1.5 mm, links 2.4 mm, minimal loop radius 5 mm"},
      {"fst", {{"u", 8}, {"v", 1}, {"theta_deg", 10}}},
      {"approx", {{"n_prime", 10}, {"k", 5}, {"u", 8}, {"v", 20}, {"theta_deg", 2}}},
      {"n", n},
      {"fst_calls", fst},
      {"approx_calls", tilde},
      {"fst_fit_degree4", coefficients(p4)},
      {"approx_fit_linear", coefficients(p1)},
      {"text_fst_fit_degree4", coefficients(text4)},
      {"text_approx_fit_linear", coefficients(text1)},
      {"note", "timings (fst_ms, approx_ms in complexity.csv) vary; call counts do not"}};
  PlotFigure f;
  f.widthPx = 1200;
  f.heightPx = 560;
  f.title = "Experiments 1.1/1.2: recursive calls against the number of links n (Figure 1.7)";
  PlotPanel a, b;
  a.title = "FST (u = 8, v = 1)";
  b.title = "~FST (n' = 10, k = 5, u = 8, v = 20, theta = 2 deg)";
  for (PlotPanel* p : {&a, &b}) p->xLabel = "n (links)", p->yLabel = "recursive calls";
  PlotSeries measuredA = plotSeries("measured", PlotStyle::Points, plotColour(0), 7);
  PlotSeries fitA = plotSeries("degree-4 fit", PlotStyle::Line, plotColour(1), 2);
  PlotSeries textA = plotSeries("text's fit (brain artery)", PlotStyle::Line, plotColour(6), 1.2);
  PlotSeries measuredB = plotSeries("measured", PlotStyle::Points, plotColour(0), 7);
  PlotSeries fitB = plotSeries("linear fit", PlotStyle::Line, plotColour(1), 2);
  PlotSeries textB = plotSeries("text: 761.4 n + 4358", PlotStyle::Line, plotColour(6), 1.2);
  for (size_t i = 0; i < n.size(); ++i) {
    measuredA.xy.emplace_back(n[i], fst[i]);
    measuredB.xy.emplace_back(n[i], tilde[i]);
  }
  for (double x = 1; x <= o.maxLinks + 1e-9; x += 0.25) {
    fitA.xy.emplace_back(x, polyval(p4, x));
    textA.xy.emplace_back(x, polyval(text4, x));
    fitB.xy.emplace_back(x, polyval(p1, x));
    textB.xy.emplace_back(x, polyval(text1, x));
  }
  a.series = {textA, fitA, measuredA};
  b.series = {textB, fitB, measuredB};
  a.notes = {"fit: " + polyText(p4), "text: " + polyText(text4)};
  b.notes = {"fit: " + polyText(p1), "text: " + polyText(text1)};
  f.panels = {a, b};
  makeOutputDirectories(dir);
  const std::vector<std::filesystem::path> paths = {dir / "complexity.csv", dir / "complexity.json",
                                                    dir / "complexity.png", dir / "complexity.svg"};
  writeTextAtomically(paths[0], csv);
  writeTextAtomically(paths[1], json.dump(1) + "\n");
  writePlotPng(f, paths[2].string());
  writePlotSvg(f, paths[3].string());
  summary = "complexity, n = 1.." + std::to_string(o.maxLinks) + ":\n  FST  " + polyText(p4) +
            "   (text: " + polyText(text4) + ")\n  ~FST " + polyText(p1) +
            "   (text: " + polyText(text1) + ")\n";
  return paths;
}

struct TableRow {
  std::string label, scenario;
};

std::vector<std::filesystem::path> insertionTable(const ExperimentOptions& o,
                                                  const std::filesystem::path& dir,
                                                  std::string& summary) {
  const std::string scenarios = o.sourceDir + "/assets/scenarios/";
  const std::vector<TableRow> rows = {
      {"Lung phantom, GIF-100, active bending (Figure 1.32)", "gif100-lung-phantom-active.json"},
      {"Lung phantom, GIF-100 (Figure 1.33)", "gif100-lung-phantom.json"},
      {"Catheter 1.5 mm, bent vessel (Figure 1.34)", "catheter-bent-vessel.json"}};
  // The text's rows: from, to, step, #, single total s, per ~FST s, last only s, frame rate.
  const double text[3][8] = {{140, 260, 2, 60, 60, 1, 4, 15},
                             {140, 380, 1, 240, 27, 0.11, 3, 80},
                             {0, 72, 1, 72, 7, 0.09, 1, 72}};
  std::string csv =
      "row,scenario,from_mm,to_mm,step_mm,last_reachable_mm,shaft_links_from,shaft_links_to,"
      "bending_links,total_links_max,fst_calls,single_total_s,single_per_fst_s,single_last_s,"
      "continuous_total_s,continuous_fps,predicted_fps,text_single_total_s,text_per_fst_s,"
      "text_fps\n";
  nlohmann::json table = nlohmann::json::array();
  PlotFigure f;
  f.widthPx = 1200;
  f.heightPx = 560;
  f.title = "Table 1.3: time per shape during an insertion";
  PlotPanel p;
  p.title = "self-contained ~FST per step (lines) and continuous insertion (points)";
  p.xLabel = "insertion depth (mm)";
  p.yLabel = "time per shape (ms)";
  summary = "insertion-table (Table 1.3):\n";
  for (size_t k = 0; k < rows.size(); ++k) {
    const std::string path = scenarios + rows[k].scenario;
    const Scenario scenario = readScenario(path);
    AirwayOptions ao;
    ao.buildSurface = false;
    const Airway airway = loadScenarioAnatomy(scenario, ao);
    InstrumentScenario in = readInstrumentScenario(scenario, airway);
    in.params.threads = o.threads;
    const double from = in.fromMm.value_or(text[k][0]), step = in.stepMm.value_or(1);
    const double to = std::min(in.toMm.value_or(text[k][1]), text[k][1]);
    const BoundingTube* tube = in.tube ? &*in.tube : nullptr;
    // Continuous insertion first: it says how deep the scope gets.
    const Clock::time_point tc = Clock::now();
    const InsertionResult cont =
        simulateInsertion(airway, in.spec, in.params, std::max(from, in.spec.minimumDepth()), to,
                          step, in.start, tube);
    const double contMs = msSince(tc);
    const double last = cont.lastReachableMm;
    if (last < 0) throw InfeasibleError(path + ": the scope is stuck at the first depth");
    PlotSeries single = plotSeries(rows[k].label, PlotStyle::Line, plotColour(int(k)), 2);
    PlotSeries contPts = plotSeries("", PlotStyle::Points, plotColour(int(k)), 5);
    double singleMs = 0, lastMs = 0;
    long calls = 0;
    int shapes = 0, linksFrom = 0, linksTo = 0;
    for (const InsertionStep& s : cont.steps) {
      if (s.result.stuck) continue;
      const Clock::time_point ts = Clock::now();
      const SimulationResult r =
          simulate(airway, in.spec, in.params, s.depthMm, in.start, tube);  // from scratch
      const double ms = msSince(ts);
      singleMs += ms;
      lastMs = ms;
      calls += r.recursiveCalls;
      if (shapes++ == 0) linksFrom = r.links;
      linksTo = r.links;
      single.xy.emplace_back(s.depthMm, ms);
      contPts.xy.emplace_back(s.depthMm, s.result.elapsedMs);
    }
    const int bs = in.spec.bendingSectionLinks();
    const double contFps = contMs > 0 ? 1000.0 * shapes / contMs : 0;
    const double predictedFps = lastMs > 0 ? 1000.0 * shapes / lastMs : 0;  // "# / last only"
    char row[640];
    std::snprintf(
        row, sizeof row,
        "%zu,%s,%.1f,%.1f,%.1f,%.1f,%d,%d,%d,%d,%ld,%.3f,%.4f,%.4f,%.3f,%.1f,%.1f,%.2f,%.2f,"
        "%.0f\n",
        k + 1, rows[k].scenario.c_str(), from, to, step, last, linksFrom - bs, linksTo - bs, bs,
        linksTo, calls, singleMs / 1000, singleMs / 1000 / shapes, lastMs / 1000, contMs / 1000,
        contFps, predictedFps, text[k][4], text[k][5], text[k][7]);
    csv += row;
    table.push_back({{"row", k + 1},
                     {"label", rows[k].label},
                     {"scenario", rows[k].scenario},
                     {"from_mm", from},
                     {"to_mm", to},
                     {"step_mm", step},
                     {"last_reachable_mm", last},
                     {"stuck", cont.stuck},
                     {"shapes", shapes},
                     {"shaft_links_from", linksFrom - bs},
                     {"shaft_links_to", linksTo - bs},
                     {"bending_links", bs},
                     {"total_links_max", linksTo},
                     {"recursive_calls_single", calls},
                     {"single_total_s", singleMs / 1000},
                     {"single_per_fst_s", singleMs / 1000 / shapes},
                     {"single_last_s", lastMs / 1000},
                     {"continuous_total_s", contMs / 1000},
                     {"continuous_fps", contFps},
                     {"predicted_fps_last_only", predictedFps},
                     {"text",
                      {{"from_mm", text[k][0]},
                       {"to_mm", text[k][1]},
                       {"step_mm", text[k][2]},
                       {"fst_calls", text[k][3]},
                       {"single_total_s", text[k][4]},
                       {"single_per_fst_s", text[k][5]},
                       {"last_only_s", text[k][6]},
                       {"fps", text[k][7]}}}});
    p.series.push_back(single);
    p.series.push_back(contPts);
    char line[300];
    std::snprintf(line, sizeof line,
                  "  %d. %-52s %3.0f-%3.0f mm: %3d shapes, single %.3f s (%.4f s each; text %.2f), "
                  "continuous %.3f s = %.0f fps (text ca. %.0f)\n",
                  int(k + 1), rows[k].label.c_str(), from, last, shapes, singleMs / 1000,
                  singleMs / 1000 / shapes, text[k][5], contMs / 1000, contFps, text[k][7]);
    summary += line;
  }
  f.panels = {p};
  const nlohmann::json json = {
      {"experiment", "insertion-table"},
      {"note", "times are wall-clock on this machine and vary from run to run"},
      {"rows", table}};
  makeOutputDirectories(dir);
  const std::vector<std::filesystem::path> paths = {
      dir / "insertion-table.csv", dir / "insertion-table.json", dir / "insertion-table.png",
      dir / "insertion-table.svg"};
  writeTextAtomically(paths[0], csv);
  writeTextAtomically(paths[1], json.dump(1) + "\n");
  writePlotPng(f, paths[2].string());
  writePlotSvg(f, paths[3].string());
  return paths;
}

}  // namespace

std::vector<std::string> experimentNames() {
  return {"complexity", "insertion-table", "kcp", "tentacles"};
}

std::vector<std::filesystem::path> runExperiment(const std::string& name,
                                                 const ExperimentOptions& options,
                                                 const std::filesystem::path& dir,
                                                 std::string& summary) {
  if (name == "complexity") return complexity(options, dir, summary);
  if (name == "insertion-table") return insertionTable(options, dir, summary);
  if (name == "kcp") return kcpExperiment(options, dir, summary);
  if (name == "tentacles") return tentaclesExperiment(options, dir, summary);
  throw InputError("experiment: unknown name '" + name + "'");
}

}  // namespace endoguide
