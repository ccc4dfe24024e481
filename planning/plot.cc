#include "planning/plot.h"

#include <cairo-pdf.h>
#include <cairo-svg.h>
#include <cairo.h>
#include <pango/pangocairo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "model/base/atomic_file.h"
#include "model/base/error.h"

namespace endoguide {

namespace {

constexpr double kTitleH = 34, kMarginL = 70, kMarginR = 16, kMarginT = 30, kMarginB = 52;

struct Range {
  double lo = INFINITY, hi = -INFINITY;
  void add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  void pad() {
    if (!(lo <= hi)) lo = 0, hi = 1;
    if (hi - lo < 1e-12) lo -= 0.5, hi += 0.5;
    const double m = 0.04 * (hi - lo);
    lo -= m, hi += m;
  }
};

// Tick spacing: 1, 2 or 5 times a power of ten, about `count` ticks over the range.
double tickStep(double span, int count) {
  const double raw = span / count;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * p >= raw) return m * p;
  return 10 * p;
}

void text(cairo_t* cr, const std::string& s, double x, double y, double size, double alignX,
          double alignY, bool vertical = false, bool bold = false) {
  PangoLayout* layout = pango_cairo_create_layout(cr);
  PangoFontDescription* font = pango_font_description_new();
  pango_font_description_set_family(font, "DejaVu Sans");
  pango_font_description_set_absolute_size(font, size * PANGO_SCALE);
  if (bold) pango_font_description_set_weight(font, PANGO_WEIGHT_BOLD);
  pango_layout_set_font_description(layout, font);
  pango_layout_set_text(layout, s.c_str(), -1);
  int w = 0, h = 0;
  pango_layout_get_pixel_size(layout, &w, &h);
  cairo_save(cr);
  cairo_translate(cr, x, y);
  if (vertical) cairo_rotate(cr, -M_PI / 2);
  cairo_move_to(cr, -alignX * w, -alignY * h);
  pango_cairo_show_layout(cr, layout);
  cairo_restore(cr);
  pango_font_description_free(font);
  g_object_unref(layout);
}

void setColour(cairo_t* cr, const PlotColour& c) {
  cairo_set_source_rgba(cr, c.r, c.g, c.b, c.a);
}

std::string tickLabel(double v, double step) {
  char buf[32];
  const int decimals = step >= 1 ? 0 : int(std::ceil(-std::log10(step) - 1e-9));
  std::snprintf(buf, sizeof buf, "%.*f", decimals, std::abs(v) < 1e-12 * step ? 0.0 : v);
  return buf;
}

void drawPanel(cairo_t* cr, const PlotPanel& panel, double x0, double y0, double w, double h) {
  Range rx, ry;
  for (const PlotSeries& s : panel.series)
    for (const Eigen::Vector2d& p : s.xy) rx.add(p.x()), ry.add(p.y());
  rx.pad(), ry.pad();
  if (panel.xRange.allFinite() && panel.xRange[0] < panel.xRange[1])
    rx.lo = panel.xRange[0], rx.hi = panel.xRange[1];
  if (panel.yRange.allFinite() && panel.yRange[0] < panel.yRange[1])
    ry.lo = panel.yRange[0], ry.hi = panel.yRange[1];
  const double left = x0 + kMarginL, top = y0 + kMarginT;
  const double pw = w - kMarginL - kMarginR, ph = h - kMarginT - kMarginB;
  double sx = pw / (rx.hi - rx.lo), sy = ph / (ry.hi - ry.lo);
  if (panel.equalAspect) {  // grow the tighter range so that sx == sy
    const double s = std::min(sx, sy);
    const double cx = (rx.lo + rx.hi) / 2, cy = (ry.lo + ry.hi) / 2;
    rx.lo = cx - pw / s / 2, rx.hi = cx + pw / s / 2;
    ry.lo = cy - ph / s / 2, ry.hi = cy + ph / s / 2;
    sx = sy = s;
  }
  auto X = [&](double v) { return left + (v - rx.lo) * sx; };
  auto Y = [&](double v) { return top + ph - (v - ry.lo) * sy; };
  // Frame, grid, ticks.
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_rectangle(cr, left, top, pw, ph);
  cairo_fill(cr);
  cairo_set_line_width(cr, 0.6);
  const double stepX = tickStep(rx.hi - rx.lo, 6), stepY = tickStep(ry.hi - ry.lo, 6);
  cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
  for (double v = std::ceil(rx.lo / stepX) * stepX; v <= rx.hi; v += stepX) {
    cairo_set_source_rgb(cr, 0.88, 0.88, 0.88);
    cairo_move_to(cr, X(v), top), cairo_line_to(cr, X(v), top + ph), cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
    text(cr, tickLabel(v, stepX), X(v), top + ph + 4, 11, 0.5, 0);
  }
  for (double v = std::ceil(ry.lo / stepY) * stepY; v <= ry.hi; v += stepY) {
    cairo_set_source_rgb(cr, 0.88, 0.88, 0.88);
    cairo_move_to(cr, left, Y(v)), cairo_line_to(cr, left + pw, Y(v)), cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
    text(cr, tickLabel(v, stepY), left - 5, Y(v), 11, 1, 0.5);
  }
  cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
  cairo_set_line_width(cr, 1);
  cairo_rectangle(cr, left, top, pw, ph);
  cairo_stroke(cr);
  text(cr, panel.title, left + pw / 2, y0 + 6, 14, 0.5, 0, false, true);
  text(cr, panel.xLabel, left + pw / 2, top + ph + 24, 12, 0.5, 0);
  text(cr, panel.yLabel, x0 + 8, top + ph / 2, 12, 0.5, 0, true);
  // Series, clipped to the frame.
  cairo_save(cr);
  cairo_rectangle(cr, left, top, pw, ph);
  cairo_clip(cr);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  for (const PlotSeries& s : panel.series) {
    setColour(cr, s.colour);
    if (s.style == PlotStyle::Segments) {
      cairo_set_line_cap(cr, s.buttEnds ? CAIRO_LINE_CAP_BUTT : CAIRO_LINE_CAP_ROUND);
      for (size_t i = 0; i + 1 < s.xy.size(); i += 2) {
        const double wd =
            i / 2 < s.segmentWidth.size() ? std::max(1.0, s.segmentWidth[i / 2] * sx) : s.widthPx;
        cairo_set_line_width(cr, wd);
        cairo_move_to(cr, X(s.xy[i].x()), Y(s.xy[i].y()));
        cairo_line_to(cr, X(s.xy[i + 1].x()), Y(s.xy[i + 1].y()));
        cairo_stroke(cr);
      }
      cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
      continue;
    }
    if (s.style == PlotStyle::Polygons) {
      cairo_set_line_width(cr, s.widthPx);
      auto flush = [&](bool& open) {
        if (!open) return;
        cairo_close_path(cr);
        cairo_fill_preserve(cr);
        cairo_set_source_rgba(cr, s.colour.r, s.colour.g, s.colour.b,
                              std::min(1.0, s.colour.a * 2.5));  // a darker rim
        cairo_stroke(cr);
        setColour(cr, s.colour);
        open = false;
      };
      bool open = false;
      for (const Eigen::Vector2d& p : s.xy) {
        if (!p.allFinite()) {
          flush(open);
          continue;
        }
        open ? cairo_line_to(cr, X(p.x()), Y(p.y())) : cairo_move_to(cr, X(p.x()), Y(p.y()));
        open = true;
      }
      flush(open);
      continue;
    }
    if (s.style == PlotStyle::Line || s.style == PlotStyle::LinePoints) {
      cairo_set_line_width(cr, s.widthPx);
      bool pen = false;
      for (const Eigen::Vector2d& p : s.xy) {
        if (!p.allFinite()) {
          pen = false;  // a NaN breaks the line
          continue;
        }
        pen ? cairo_line_to(cr, X(p.x()), Y(p.y())) : cairo_move_to(cr, X(p.x()), Y(p.y()));
        pen = true;
      }
      cairo_stroke(cr);
    }
    if (s.style == PlotStyle::Points || s.style == PlotStyle::LinePoints) {
      const double r = s.style == PlotStyle::Points ? s.widthPx / 2 : s.widthPx * 1.6;
      for (const Eigen::Vector2d& p : s.xy) {
        if (!p.allFinite()) continue;
        cairo_arc(cr, X(p.x()), Y(p.y()), r, 0, 2 * M_PI);
        cairo_fill(cr);
      }
    }
  }
  for (const PlotLabel& l : panel.labels) {
    setColour(cr, l.colour);
    text(cr, l.text, X(l.at.x()), Y(l.at.y()), l.sizePx, 0.5, 0.5, false, l.bold);
  }
  cairo_restore(cr);
  // Legend and notes, top left inside the frame.
  double ly = top + 8;
  if (panel.legend)
    for (const PlotSeries& s : panel.series) {
      if (s.label.empty()) continue;
      PlotColour c = s.colour;
      c.a = std::max(c.a, 0.6);  // translucent fills still show in the legend
      setColour(cr, c);
      cairo_set_line_width(cr, 3);
      cairo_move_to(cr, left + 10, ly + 7), cairo_line_to(cr, left + 32, ly + 7), cairo_stroke(cr);
      cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
      text(cr, s.label, left + 38, ly, 11, 0, 0);
      ly += 17;
    }
  cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
  for (const std::string& note : panel.notes) {
    text(cr, note, left + 10, ly, 11, 0, 0);
    ly += 16;
  }
}

void draw(cairo_t* cr, const PlotFigure& f) {
  cairo_set_source_rgb(cr, 0.97, 0.97, 0.97);
  cairo_paint(cr);
  const double top = f.title.empty() ? 0 : kTitleH;
  if (!f.title.empty()) {
    cairo_set_source_rgb(cr, 0, 0, 0);
    text(cr, f.title, f.widthPx / 2.0, 8, 16, 0.5, 0, false, true);
  }
  const int n = std::max<int>(1, int(f.panels.size()));
  const double w = double(f.widthPx) / n;
  for (int i = 0; i < int(f.panels.size()); ++i)
    drawPanel(cr, f.panels[i], i * w, top, w, f.heightPx - top);
}

void check(cairo_status_t status, const std::string& path) {
  if (status != CAIRO_STATUS_SUCCESS)
    throw inputError(path, 0,
                     std::string("cannot write the plot: ") + cairo_status_to_string(status));
}

}  // namespace

PlotColour plotColour(int index) {
  static const PlotColour cycle[] = {{0.00, 0.45, 0.70}, {0.84, 0.37, 0.00}, {0.00, 0.62, 0.45},
                                     {0.80, 0.47, 0.65}, {0.34, 0.71, 0.91}, {0.90, 0.62, 0.00},
                                     {0.35, 0.35, 0.35}, {0.94, 0.89, 0.26}};
  return cycle[((index % 8) + 8) % 8];
}

PlotSeries plotSeries(std::string label, PlotStyle style, PlotColour colour, double widthPx) {
  PlotSeries s;
  s.label = std::move(label);
  s.style = style;
  s.colour = colour;
  s.widthPx = widthPx;
  return s;
}

void writePlotPng(const PlotFigure& figure, const std::string& path) {
  writeAtomically(path, [&](const std::filesystem::path& tmp) {
    cairo_surface_t* surface =
        cairo_image_surface_create(CAIRO_FORMAT_RGB24, figure.widthPx, figure.heightPx);
    cairo_t* cr = cairo_create(surface);
    draw(cr, figure);
    cairo_destroy(cr);
    const cairo_status_t status = cairo_surface_write_to_png(surface, tmp.c_str());
    cairo_surface_destroy(surface);
    check(status, path);
  });
}

void writePlotSvg(const PlotFigure& figure, const std::string& path) {
  writeAtomically(path, [&](const std::filesystem::path& tmp) {
    cairo_surface_t* surface =
        cairo_svg_surface_create(tmp.c_str(), figure.widthPx, figure.heightPx);
    cairo_t* cr = cairo_create(surface);
    draw(cr, figure);
    cairo_destroy(cr);
    cairo_surface_finish(surface);
    const cairo_status_t status = cairo_surface_status(surface);
    cairo_surface_destroy(surface);
    check(status, path);
  });
}

void writePlotPdf(const std::vector<PlotFigure>& pages, const std::string& path) {
  if (pages.empty()) throw std::logic_error("writePlotPdf: no pages");
  writeAtomically(path, [&](const std::filesystem::path& tmp) {
    cairo_surface_t* surface =
        cairo_pdf_surface_create(tmp.c_str(), pages[0].widthPx, pages[0].heightPx);
    cairo_t* cr = cairo_create(surface);
    for (const PlotFigure& f : pages) {
      draw(cr, f);
      cairo_show_page(cr);
    }
    cairo_destroy(cr);
    cairo_surface_finish(surface);
    const cairo_status_t status = cairo_surface_status(surface);
    cairo_surface_destroy(surface);
    check(status, path);
  });
}

}  // namespace endoguide
