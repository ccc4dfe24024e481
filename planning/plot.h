#pragma once
// Small 2D plots with cairo (the research commands' figures): panels side
// by side, each with axes, ticks, labels with units, a legend, and series
// drawn as lines, points or thick segments. PNG and SVG, written atomically.
#include <Eigen/Core>
#include <string>
#include <vector>

namespace endoguide {

struct PlotColour {
  double r = 0, g = 0, b = 0, a = 1;  // 0..1
};

enum class PlotStyle { Line, Points, LinePoints, Segments };  // Segments: pairs (0-1, 2-3, ...)

struct PlotSeries {
  std::string label;                // legend entry; "" = none
  std::vector<Eigen::Vector2d> xy;  // (n) data coordinates
  PlotStyle style = PlotStyle::Line;
  PlotColour colour;
  double widthPx = 1.5;              // line width, or point diameter, px
  std::vector<double> segmentWidth;  // Segments: optional width per segment, data units
};

struct PlotPanel {
  std::string title;
  std::string xLabel, yLabel;  // with units, "n (links)"
  std::vector<PlotSeries> series;
  bool equalAspect = false;  // one data unit is as long in x as in y (pictures of geometry)
  bool legend = true;
  std::vector<std::string> notes;  // lines of text under the legend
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

// The colour of a series index (a fixed, colour-blind friendly cycle).
PlotColour plotColour(int index);

}  // namespace endoguide
