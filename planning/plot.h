#pragma once
// Small 2D plots with cairo (the research commands' figures): panels side
// by side, each with axes, ticks, labels with units, a legend, and series
// drawn as lines, points or thick segments. PNG and SVG, written atomically.
#include <Eigen/Core>
#include <cmath>
#include <string>
#include <vector>

namespace endoguide {

struct PlotColour {
  double r = 0, g = 0, b = 0, a = 1;  // 0..1
};

// Segments: pairs (0-1, 2-3, ...); Polygons: filled outlines, one after another, NaN between.
enum class PlotStyle { Line, Points, LinePoints, Segments, Polygons };

struct PlotSeries {
  std::string label;                // legend entry; "" = none
  std::vector<Eigen::Vector2d> xy;  // (n) data coordinates
  PlotStyle style = PlotStyle::Line;
  PlotColour colour;
  double widthPx = 1.5;              // line width, or point diameter, px
  std::vector<double> segmentWidth;  // Segments: optional width per segment, data units
  bool buttEnds = false;             // Segments: square ends at the points (bars), not round
};

// Text at a data position, centred on it.
struct PlotLabel {
  Eigen::Vector2d at = Eigen::Vector2d::Zero();  // data coordinates
  std::string text;
  PlotColour colour;
  double sizePx = 12;
  bool bold = true;
};

struct PlotPanel {
  std::string title;
  std::string xLabel, yLabel;  // with units, "n (links)"
  std::vector<PlotSeries> series;
  bool equalAspect = false;  // one data unit is as long in x as in y (pictures of geometry)
  bool legend = true;
  std::vector<std::string> notes;  // lines of text under the legend
  std::vector<PlotLabel> labels;   // drawn over the series
  // Fixed axis ranges (data units; lo < hi), e.g. the same for every frame of
  // a sequence; NaN = from the data.
  Eigen::Vector2d xRange{NAN, NAN}, yRange{NAN, NAN};
};

struct PlotFigure {
  int widthPx = 1000, heightPx = 640;
  std::string title;
  std::vector<PlotPanel> panels;  // left to right
};

// A series without data yet.
PlotSeries plotSeries(std::string label, PlotStyle style, PlotColour colour, double widthPx);

// Both throw InputError naming the path when it cannot be written.
void writePlotPng(const PlotFigure& figure, const std::string& path);
void writePlotSvg(const PlotFigure& figure, const std::string& path);
// One page per figure (the first figure's size for all).
void writePlotPdf(const std::vector<PlotFigure>& pages, const std::string& path);

// The colour of a series index (a fixed, colour-blind friendly cycle).
PlotColour plotColour(int index);

}  // namespace endoguide
