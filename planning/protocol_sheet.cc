#include "planning/protocol_sheet.h"

#include <cairo-pdf.h>
#include <cairo.h>
#include <pango/pangocairo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>

#include "model/base/atomic_file.h"

namespace endoguide {

namespace {

// A4 in PostScript points; margins.
constexpr double kPageW = 595.276, kPageH = 841.89, kMargin = 34;
constexpr double kContentW = kPageW - 2 * kMargin;
constexpr double kFooterH = 46;
constexpr double kFirstColumnW = 36;  // the needle table's first column; site lines start after it
const char* kFont = "DejaVu Sans";

struct Rgb {
  double r, g, b;
};
constexpr Rgb kInk{0.1, 0.1, 0.12}, kGrey{0.45, 0.45, 0.48}, kAccent{0.05, 0.35, 0.65},
    kWarn{0.72, 0.08, 0.08}, kAim{0.1, 0.95, 0.2}, kLine{1.0, 0.85, 0.1};

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

class Writer {
 public:
  // One PangoContext for the whole block, made for the page's own transform: the text is never
  // drawn under another (pango_cairo_create_layout made one a layout: 148 a demo sheet).
  Writer(cairo_t* cr, const ProtocolSheet& s)
      : cr_(cr), s_(s), context_(pango_cairo_create_context(cr), g_object_unref) {}

  // Text in a box of `width` at (x, y); returns its height.
  double text(double x, double y, double width, const std::string& markup, double size,
              Rgb color = kInk, PangoAlignment align = PANGO_ALIGN_LEFT, bool bold = false,
              bool oneLine = false) {
    const LayoutPtr layout = layoutOf(markup, size, bold, width);
    if (oneLine) pango_layout_set_ellipsize(layout.get(), PANGO_ELLIPSIZE_END);
    pango_layout_set_alignment(layout.get(), align);
    int w = 0, h = 0;
    pango_layout_get_size(layout.get(), &w, &h);
    setColor(color);
    cairo_move_to(cr_, x, y);
    pango_cairo_show_layout(cr_, layout.get());
    return double(h) / PANGO_SCALE;
  }

  // The height `markup` takes in a box of `width` (text() without drawing).
  double height(double width, const std::string& markup, double size) {
    int w = 0, h = 0;
    pango_layout_get_size(layoutOf(markup, size, false, width).get(), &w, &h);
    return double(h) / PANGO_SCALE;
  }

  // The width one line of markup takes.
  double width(const std::string& markup, double size, bool bold = false) {
    int w = 0, h = 0;
    pango_layout_get_size(layoutOf(markup, size, bold, 0).get(), &w, &h);
    return double(w) / PANGO_SCALE;
  }

  void setColor(Rgb c) { cairo_set_source_rgb(cr_, c.r, c.g, c.b); }

  void rule(double y, double width = 0.6, Rgb c = kGrey) {
    setColor(c);
    cairo_set_line_width(cr_, width);
    cairo_move_to(cr_, kMargin, y);
    cairo_line_to(cr_, kPageW - kMargin, y);
    cairo_stroke(cr_);
  }

  // The image scaled into w x h (aspect kept, centred), framed, with its
  // vertical line and aim point; the caption below. Returns the height used.
  double image(double x, double y, double w, double h, const SheetImage& im,
               double captionSize = 7.5) {
    double iw = w, ih = h;
    if (!im.image.empty()) {
      const double scale = std::min(w / im.image.cols, h / im.image.rows);
      iw = im.image.cols * scale, ih = im.image.rows * scale;
    }
    const double ix = x + (w - iw) / 2;
    cairo_save(cr_);
    if (!im.image.empty())
      drawMat(im.image, ix, y, iw, ih);
    else {
      cairo_set_source_rgb(cr_, 0.92, 0.92, 0.92);
      cairo_rectangle(cr_, ix, y, iw, ih);
      cairo_fill(cr_);
    }
    const double sx = im.image.empty() ? 1 : iw / im.image.cols,
                 sy = im.image.empty() ? 1 : ih / im.image.rows;
    if (im.verticalLine) {
      cairo_set_source_rgb(cr_, kLine.r, kLine.g, kLine.b);
      cairo_set_line_width(cr_, 1.2);
      const double dash[] = {4, 2.5};
      cairo_set_dash(cr_, dash, 2, 0);
      cairo_move_to(cr_, ix + iw / 2, y);
      cairo_line_to(cr_, ix + iw / 2, y + ih);
      cairo_stroke(cr_);
      cairo_set_dash(cr_, nullptr, 0, 0);
    }
    if (im.aim) aimMark(ix + im.aim->x() * sx, y + im.aim->y() * sy, std::max(3.0, iw / 22));
    setColor(kGrey);
    cairo_set_line_width(cr_, 0.5);
    cairo_rectangle(cr_, ix, y, iw, ih);
    cairo_stroke(cr_);
    cairo_restore(cr_);
    double used = ih;
    if (!im.caption.empty())
      used += 2 + text(x, y + ih + 2, w, im.caption, captionSize, kInk, PANGO_ALIGN_CENTER);
    return used;
  }

  // Cumulative probability (line; dashed: with the execution error) and per-needle
  // probability (bars) against needles.
  void chart(double x, double y, double w, double h) {
    const auto& n = s_.needles;
    const double th =
        text(x, y, w,
             "<b>Probability of success</b> · line: cumulative (dashed: with execution error) · "
             "bars: each needle",
             7);
    const double left = x + 30, bottom = y + h - 16, top = y + th + 8, right = x + w - 6;
    cairo_set_line_width(cr_, 0.4);
    for (int pct = 0; pct <= 100; pct += 25) {
      const double yy = bottom - (bottom - top) * pct / 100.0;
      cairo_set_source_rgb(cr_, 0.85, 0.85, 0.85);
      cairo_move_to(cr_, left, yy);
      cairo_line_to(cr_, right, yy);
      cairo_stroke(cr_);
      text(x, yy - 4.5, 26, std::to_string(pct) + " %", 6.5, kGrey, PANGO_ALIGN_RIGHT);
    }
    const int m = std::max<int>(1, int(n.size()));
    const double step = (right - left) / m;
    for (int i = 0; i < int(n.size()); ++i) {
      const double cx = left + step * (i + 0.5), bh = (bottom - top) * n[i].probability;
      cairo_set_source_rgb(cr_, 0.72, 0.82, 0.93);
      cairo_rectangle(cr_, cx - step * 0.3, bottom - bh, step * 0.6, bh);
      cairo_fill(cr_);
      text(cx - step / 2, bottom + 3, step, std::to_string(n[i].index), 6.5, kGrey,
           PANGO_ALIGN_CENTER);
    }
    setColor(kAccent);
    cairo_set_line_width(cr_, 1.4);
    cairo_new_path(cr_);
    for (int i = 0; i < int(n.size()); ++i) {
      const double cx = left + step * (i + 0.5), cy = bottom - (bottom - top) * n[i].cumulative;
      i == 0 ? cairo_move_to(cr_, cx, cy) : cairo_line_to(cr_, cx, cy);
    }
    cairo_stroke(cr_);
    const double dash[] = {3, 2};
    cairo_set_dash(cr_, dash, 2, 0);
    cairo_new_path(cr_);
    for (int i = 0; i < int(n.size()); ++i) {
      const double cx = left + step * (i + 0.5),
                   cy = bottom - (bottom - top) * n[i].cumulativeWithError;
      i == 0 ? cairo_move_to(cr_, cx, cy) : cairo_line_to(cr_, cx, cy);
    }
    cairo_stroke(cr_);
    cairo_set_dash(cr_, nullptr, 0, 0);
    for (int i = 0; i < int(n.size()); ++i) {
      const double cx = left + step * (i + 0.5), cy = bottom - (bottom - top) * n[i].cumulative;
      cairo_new_sub_path(cr_);
      cairo_arc(cr_, cx, cy, 2.2, 0, 2 * M_PI);
      cairo_fill(cr_);
    }
    setColor(kInk);
    cairo_set_line_width(cr_, 0.6);
    cairo_move_to(cr_, left, top - 2);
    cairo_line_to(cr_, left, bottom);
    cairo_line_to(cr_, right, bottom);
    cairo_stroke(cr_);
    text(left, bottom + 9, right - left, "needle", 6.5, kGrey, PANGO_ALIGN_CENTER);
  }

  // The needle table, each needle with its site line below; returns its height.
  double table(double x, double y) {
    const char* heads[] = {"Needle",        "Shaft rotation α", "Wheel",
                           "(tip angle β)", "Needle d",         "p",
                           "Cumulative",    "p with error",     "Passes · ROSE"};
    const double widths[] = {kFirstColumnW, 74, 50, 60, 52, 44, 58, 74, 79};
    constexpr int kCols = 9;
    const double rowH = 14.5;
    double cx = x;
    cairo_set_source_rgb(cr_, 0.90, 0.93, 0.97);
    cairo_rectangle(cr_, x, y, kContentW, rowH + 2);
    cairo_fill(cr_);
    for (int c = 0; c < kCols; ++c) {
      const std::string mark = c == 2 && !s_.wheelNote.empty() ? "*" : "";
      text(cx, y + 3, widths[c] - 4, std::string("<b>") + heads[c] + mark + "</b>", 7.5, kInk,
           PANGO_ALIGN_RIGHT);
      cx += widths[c];
    }
    double yy = y + rowH + 2;
    for (const SheetNeedle& n : s_.needles) {
      const std::string cells[] = {std::to_string(n.index),
                                   fmt("%+.0f°", n.alphaDeg),
                                   fmt("%+.0f°", n.wheelDeg),
                                   fmt("(%.0f°)", n.betaDeg),
                                   fmt("%.0f mm", n.dMm),
                                   fmt("%.1f %%", 100 * n.probability),
                                   fmt("%.1f %%", 100 * n.cumulative),
                                   fmt("%.1f %%", 100 * n.probabilityWithError),
                                   "☐ ☐ ☐ · ☐"};
      cx = x;
      for (int c = 0; c < kCols; ++c) {
        text(cx, yy + 2.5, widths[c] - 4, c == 0 ? "<b>" + cells[c] + "</b>" : cells[c], 9,
             c == 3 ? kGrey : kInk, PANGO_ALIGN_RIGHT, c == 1 || c == 2 || c == 4);
        cx += widths[c];
      }
      yy += rowH;
      if (!n.site.empty()) yy += text(x + widths[0], yy, kContentW - widths[0], n.site, 7.2) + 2;
      setColor({0.8, 0.8, 0.8});
      cairo_set_line_width(cr_, 0.4);
      cairo_move_to(cr_, x, yy);
      cairo_line_to(cr_, x + kContentW, yy);
      cairo_stroke(cr_);
    }
    return yy - y;
  }

  void footer(int page) {
    const double y = kPageH - kMargin - kFooterH + 6;
    rule(y - 3, 0.4);
    std::string inputs;
    for (const auto& [k, v] : s_.inputs)
      inputs += "<b>" + escapeMarkup(k) + "</b> " + escapeMarkup(v) + " · ";
    if (!inputs.empty()) inputs.resize(inputs.size() - std::string(" · ").size());
    const double h = text(kMargin, y, kContentW, inputs, 6.2, kGrey);
    text(kMargin, y + h + 1.5, kContentW * 0.75,
         "endoguide " + escapeMarkup(s_.version) + " · model-based TBNA planning (Chapter 3.2) · " +
             escapeMarkup(s_.notice),
         6.2, kWarn);
    text(kMargin, y + h + 1.5, kContentW, "page " + std::to_string(page), 6.2, kGrey,
         PANGO_ALIGN_RIGHT);
  }

 private:
  void drawMat(const cv::Mat& bgr, double x, double y, double w, double h) {
    cairo_surface_t* img = cairo_image_surface_create(CAIRO_FORMAT_RGB24, bgr.cols, bgr.rows);
    unsigned char* data = cairo_image_surface_get_data(img);
    const int stride = cairo_image_surface_get_stride(img);
    cairo_surface_flush(img);
    for (int r = 0; r < bgr.rows; ++r) {
      const cv::Vec3b* src = bgr.ptr<cv::Vec3b>(r);
      unsigned char* dst = data + std::size_t(r) * stride;
      for (int c = 0; c < bgr.cols; ++c) {  // xRGB little-endian: B, G, R, x
        dst[4 * c] = src[c][0], dst[4 * c + 1] = src[c][1], dst[4 * c + 2] = src[c][2],
                dst[4 * c + 3] = 255;
      }
    }
    cairo_surface_mark_dirty(img);
    cairo_save(cr_);
    cairo_translate(cr_, x, y);
    cairo_scale(cr_, w / bgr.cols, h / bgr.rows);
    cairo_set_source_surface(cr_, img, 0, 0);
    cairo_pattern_set_filter(cairo_get_source(cr_), CAIRO_FILTER_GOOD);
    cairo_paint(cr_);
    cairo_restore(cr_);
    cairo_surface_destroy(img);
  }

  void aimMark(double x, double y, double r) {
    cairo_new_path(cr_);
    cairo_set_line_width(cr_, 1.1);
    cairo_set_source_rgb(cr_, 0, 0, 0);
    cairo_arc(cr_, x, y, r + 0.8, 0, 2 * M_PI);
    cairo_stroke(cr_);
    cairo_set_source_rgb(cr_, kAim.r, kAim.g, kAim.b);
    cairo_new_sub_path(cr_);
    cairo_arc(cr_, x, y, r, 0, 2 * M_PI);
    cairo_stroke(cr_);
    cairo_move_to(cr_, x - 1.8 * r, y);
    cairo_line_to(cr_, x - 0.4 * r, y);
    cairo_move_to(cr_, x + 0.4 * r, y);
    cairo_line_to(cr_, x + 1.8 * r, y);
    cairo_move_to(cr_, x, y - 1.8 * r);
    cairo_line_to(cr_, x, y - 0.4 * r);
    cairo_move_to(cr_, x, y + 0.4 * r);
    cairo_line_to(cr_, x, y + 1.8 * r);
    cairo_stroke(cr_);
  }

  using LayoutPtr = std::unique_ptr<PangoLayout, void (*)(gpointer)>;

  // `markup` in kFont at `size` points (bold or not), wrapped at word or character boundaries
  // to `width` points (0: one line, unwrapped).
  LayoutPtr layoutOf(const std::string& markup, double size, bool bold, double width) {
    LayoutPtr layout(pango_layout_new(context_.get()), g_object_unref);
    PangoFontDescription* font = pango_font_description_from_string(kFont);
    pango_font_description_set_absolute_size(font, size * PANGO_SCALE);
    if (bold) pango_font_description_set_weight(font, PANGO_WEIGHT_BOLD);
    pango_layout_set_font_description(layout.get(), font);
    pango_font_description_free(font);
    if (width > 0) {
      pango_layout_set_width(layout.get(), int(width * PANGO_SCALE));
      pango_layout_set_wrap(layout.get(), PANGO_WRAP_WORD_CHAR);
    }
    pango_layout_set_markup(layout.get(), markup.c_str(), -1);
    return layout;
  }

  cairo_t* cr_;
  const ProtocolSheet& s_;
  std::unique_ptr<PangoContext, void (*)(gpointer)> context_;
};

// Lays the sheet out on as many pages as it needs (normally one).
class Layout {
 public:
  Layout(cairo_t* cr, const ProtocolSheet& s, int firstPage)
      : cr_(cr), s_(s), w_(cr, s), page_(firstPage) {}

  // Lays the block out; returns the next page's number.
  int run() {
    header(true);
    instructionsAndRegistration();
    needleTable();
    tipViewsAndOverview();
    routeTable();
    w_.footer(page_);
    cairo_show_page(cr_);
    return page_ + 1;
  }

 private:
  double bottom() const { return kPageH - kMargin - kFooterH; }
  void ensure(double h) {
    if (y_ + h <= bottom()) return;
    w_.footer(page_);
    cairo_show_page(cr_);
    ++page_;
    header(false);
  }

  void header(bool first) {
    y_ = kMargin;
    const std::string title = "<b>" + escapeMarkup(s_.title) + "</b>" +
                              (first ? "" : "<span size='x-small'> (continued)</span>");
    const double h = w_.text(kMargin, y_, kContentW * 0.6, title, 16, kAccent);
    // The subtitle right of the title's first line (a block's title is longer).
    const double titleW = std::min(kContentW * 0.6, w_.width(title, 16)) + 12;
    w_.text(kMargin + std::max(kContentW * 0.3, titleW), y_ + 5,
            kContentW - std::max(kContentW * 0.3, titleW), escapeMarkup(s_.subtitle), 8.5, kInk,
            PANGO_ALIGN_RIGHT, false, true);
    y_ += h + 3;
    // The research-use notice, boxed.
    const double nh = w_.text(kMargin + 6, y_ + 3, kContentW - 12,
                              "<b>" + escapeMarkup(s_.notice) + "</b>", 7.5, kWarn);
    w_.setColor(kWarn);
    cairo_set_line_width(cr_, 0.8);
    cairo_rectangle(cr_, kMargin, y_, kContentW, nh + 6);
    cairo_stroke(cr_);
    y_ += nh + 12;
    if (!first) return;
    for (const std::string* line : {&s_.records, &s_.order, &s_.target})
      if (!line->empty()) y_ += w_.text(kMargin, y_, kContentW, *line, 8.6) + 3;
    y_ += 4;
  }

  void instructionsAndRegistration() {
    const double rightW = 178, leftW = kContentW - rightW - 14, rx = kMargin + leftW + 14;
    double ly = y_ + w_.text(kMargin, y_, leftW, "<b>Instructions</b>", 10, kAccent) + 3;
    for (std::size_t i = 0; i < s_.instructions.size(); ++i) {
      const std::string num = std::to_string(i + 1) + ".";
      w_.text(kMargin, ly, 16, "<b>" + num + "</b>", 8.6, kInk, PANGO_ALIGN_RIGHT);
      ly += w_.text(kMargin + 20, ly, leftW - 20, s_.instructions[i], 8.6) + 3.2;
    }
    if (!s_.conventions.empty()) {
      ly += 4;
      ly += w_.text(kMargin, ly, leftW, "<b>Sign conventions</b>", 8, kAccent) + 1.5;
      ly += w_.text(kMargin, ly, leftW, s_.conventions, 7.4);
    }
    double ry = y_;
    ry += w_.text(rx, ry, rightW, "<b>Registration view</b> (step 4)", 8, kAccent) + 2;
    ry += w_.image(rx, ry, rightW, rightW, s_.carinaView) + 10;
    if (!s_.needles.empty()) {
      w_.chart(rx, ry, rightW, 112);
      ry += 112;
    }
    y_ = std::max(ly, ry) + 8;
  }

  void needleTable() {
    // The table, its notes and the heading kept on one page: measured, not guessed.
    double h = 16 + 16.5 + 3 + 4;
    for (const SheetNeedle& n : s_.needles)
      h += 14.5 + (n.site.empty() ? 0 : w_.height(kContentW - kFirstColumnW, n.site, 7.2) + 2);
    for (const std::string* note :
         {&s_.summary, &s_.errorNote, &s_.vesselNote, &s_.breathingNote, &s_.wheelNote})
      if (!note->empty()) h += w_.height(kContentW, "* " + *note, 7.5) + 4;
    ensure(h);
    y_ +=
        w_.text(kMargin, y_, kContentW, "<b>Needles</b> (steps 8-10, in this order)", 10, kAccent) +
        3;
    y_ += w_.table(kMargin, y_) + 3;
    if (!s_.summary.empty()) y_ += w_.text(kMargin, y_, kContentW, s_.summary, 7.5, kGrey) + 4;
    if (!s_.errorNote.empty()) y_ += w_.text(kMargin, y_, kContentW, s_.errorNote, 7.5, kInk) + 4;
    if (!s_.vesselNote.empty()) y_ += w_.text(kMargin, y_, kContentW, s_.vesselNote, 7.5, kInk) + 4;
    if (!s_.breathingNote.empty())
      y_ += w_.text(kMargin, y_, kContentW, s_.breathingNote, 7.5, kInk) + 4;
    if (!s_.wheelNote.empty())
      y_ += w_.text(kMargin, y_, kContentW, "* " + s_.wheelNote, 7.5, kInk) + 4;
    y_ += 4;
  }

  // One row (or more) of thumbnails: the tip view per needle, then the overview.
  void tipViewsAndOverview() {
    std::vector<const SheetImage*> images;
    for (const SheetImage& v : s_.tipViews) images.push_back(&v);
    images.push_back(&s_.overview);
    const int perRow = std::clamp(int(images.size()), 5, 6);
    const double gap = 6, cw = (kContentW - gap * (perRow - 1)) / perRow;
    ensure(14 + cw + 24);
    y_ += w_.text(kMargin, y_, kContentW,
                  "<b>Tip views</b> after steps 8-9 (green: where needle i goes in; the target "
                  "seen through "
                  "the wall) and <b>overview</b>",
                  9, kAccent) +
          3;
    for (std::size_t i = 0; i < images.size(); i += perRow) {
      ensure(cw + 24);
      double rowH = 0;
      for (std::size_t j = i; j < std::min(images.size(), i + perRow); ++j)
        rowH =
            std::max(rowH, w_.image(kMargin + (j - i) * (cw + gap), y_, cw, cw, *images[j], 6.8));
      y_ += rowH + 6;
    }
  }

  // Turn by turn: a row per bifurcation, its two thumbnails at the right.
  void routeTable() {
    if (s_.routeRows.empty()) return;
    const bool thumbs = s_.routeImages.size() == s_.routeRows.size();
    const double thumb = thumbs ? 58 : 0, gap = 4;
    const double tableW = kContentW - 2 * (thumb + gap);
    const int cols = int(s_.routeHeads.size());
    const double colW = tableW / cols;
    ensure(40 + thumb);
    y_ += w_.text(kMargin, y_, kContentW,
                  "<b>Route to the biopsy site</b>, turn by turn (steps 6-7)", 10, kAccent) +
          3;
    for (int c = 0; c < cols; ++c)
      w_.text(kMargin + c * colW, y_, colW - 4, "<b>" + s_.routeHeads[c] + "</b>", 7.2, kInk);
    if (thumbs)
      w_.text(kMargin + tableW, y_, 2 * (thumb + gap), "<b>arriving · after the roll</b>", 7.2,
              kInk, PANGO_ALIGN_CENTER);
    y_ += 12;
    for (std::size_t r = 0; r < s_.routeRows.size(); ++r) {
      ensure(std::max(16.0, thumb + 4));
      double h = 0;
      for (int c = 0; c < cols && c < int(s_.routeRows[r].size()); ++c)
        h = std::max(h, w_.text(kMargin + c * colW, y_ + 2, colW - 4, s_.routeRows[r][c], 8));
      if (thumbs) {
        w_.image(kMargin + tableW + gap, y_, thumb, thumb, s_.routeImages[r].first);
        w_.image(kMargin + tableW + 2 * gap + thumb, y_, thumb, thumb, s_.routeImages[r].second);
      }
      y_ += std::max(h + 4, thumb + 4);
      w_.rule(y_ - 2, 0.3);
    }
    if (!s_.routeNote.empty()) y_ += w_.text(kMargin, y_, kContentW, s_.routeNote, 7, kGrey) + 4;
  }

  cairo_t* cr_;
  const ProtocolSheet& s_;
  Writer w_;
  double y_ = kMargin;
  int page_;
};

}  // namespace

std::string escapeMarkup(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '&')
      out += "&amp;";
    else if (c == '<')
      out += "&lt;";
    else if (c == '>')
      out += "&gt;";
    else
      out += c;
  }
  return out;
}

void writeProtocolPdf(const ProtocolSheet& sheet, const std::filesystem::path& path) {
  writeProtocolPdf(std::vector<ProtocolSheet>{sheet}, path);
}

void writeProtocolPdf(const std::vector<ProtocolSheet>& blocks, const std::filesystem::path& path) {
  if (blocks.empty()) throw std::invalid_argument("writeProtocolPdf: no blocks");
  const ProtocolSheet& sheet = blocks.front();
  writeAtomically(path, [&](const std::filesystem::path& tmp) {
    cairo_surface_t* surface = cairo_pdf_surface_create(tmp.c_str(), kPageW, kPageH);
    if (cairo_surface_status(surface) != CAIRO_STATUS_SUCCESS)
      throw std::runtime_error("cannot create PDF " + tmp.string());
    // No timestamp: an empty creation date leaves /CreationDate out (cairo 1.16).
    cairo_pdf_surface_set_metadata(surface, CAIRO_PDF_METADATA_CREATE_DATE, "");
    cairo_pdf_surface_set_metadata(surface, CAIRO_PDF_METADATA_TITLE, sheet.title.c_str());
    cairo_pdf_surface_set_metadata(surface, CAIRO_PDF_METADATA_CREATOR,
                                   ("endoguide " + sheet.version).c_str());
    cairo_t* cr = cairo_create(surface);
    int page = 1;
    for (const ProtocolSheet& block : blocks) page = Layout(cr, block, page).run();
    const cairo_status_t status = cairo_status(cr);
    cairo_destroy(cr);
    cairo_surface_finish(surface);
    const cairo_status_t fin = cairo_surface_status(surface);
    cairo_surface_destroy(surface);
    if (status != CAIRO_STATUS_SUCCESS || fin != CAIRO_STATUS_SUCCESS)
      throw std::runtime_error(
          std::string("PDF: ") +
          cairo_status_to_string(status != CAIRO_STATUS_SUCCESS ? status : fin));
  });
}

}  // namespace endoguide
