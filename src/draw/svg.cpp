// SVG writer (see svg.hpp for what is drawn). The document is assembled in
// layers, back to front: faded periodic images (disks and contact lines),
// image-box outlines, disks, contact lines, box outline, shear-shift arrow,
// caption. Geometry is written in simulation units with SVG y = -y.
#include "jamode/draw/svg.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "jamode/analysis/measurements.hpp"
#include "jamode/core/error.hpp"
#include "jamode/system/force_field.hpp"

namespace jamode {

namespace {

template <class T>
[[noreturn]] void bad(const char* field, const char* rule, T value) {
  std::ostringstream msg;
  msg << "draw." << field << " " << rule << " (got " << value << ")";
  throw ConfigError(msg.str());
}

// ---------------------------------------------------------------- formatting

/// Fixed point with `decimals` decimals and trailing zeros stripped ("1.5",
/// "-0.2", "3"). Coordinates are in sigma_s, so 3 decimals resolve 1/1000 of
/// a diameter, far below a pixel at any sensible scale, and keep files small.
std::string num(double v, int decimals = 3) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  std::string s(buf);
  if (s.find('.') != std::string::npos) {
    while (s.back() == '0') s.pop_back();
    if (s.back() == '.') s.pop_back();
  }
  if (s == "-0") s = "0";
  return s;
}

/// A caption value with `digits` significant digits (%g style).
std::string sig(double v, int digits = 4) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

std::string xml_escape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (const char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

/// Text markup with the number of visible glyphs, for width estimates (no
/// font metrics are available; DejaVu/Helvetica average ~0.6 em per glyph).
struct Markup {
  std::string xml;
  double glyphs = 0.0;
};

Markup operator+(Markup a, const Markup& b) {
  a.xml += b.xml;
  a.glyphs += b.glyphs;
  return a;
}

/// Plain text (UTF-8), escaped.
Markup text(const std::string& s) {
  double glyphs = 0.0;
  for (const char c : s)
    if ((static_cast<unsigned char>(c) & 0xC0) != 0x80) glyphs += 1.0;
  return {xml_escape(s), glyphs};
}

/// A subscript, drawn smaller and lowered.
Markup sub(const std::string& s) {
  Markup m = text(s);
  m.xml = "<tspan font-size=\"70%\" baseline-shift=\"sub\">" + m.xml + "</tspan>";
  m.glyphs *= 0.7;
  return m;
}

// ------------------------------------------------------------------- colours

struct Rgb {
  double r, g, b;
};

Rgb mix(Rgb a, Rgb b, double t) {
  return {a.r + t * (b.r - a.r), a.g + t * (b.g - a.g), a.b + t * (b.b - a.b)};
}

std::string hex(Rgb c) {
  auto byte = [](double v) {
    return static_cast<int>(std::lround(255.0 * std::min(1.0, std::max(0.0, v))));
  };
  char buf[8];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", byte(c.r), byte(c.g), byte(c.b));
  return buf;
}

Rgb from_hex(unsigned v) {
  return {((v >> 16) & 0xFF) / 255.0, ((v >> 8) & 0xFF) / 255.0, (v & 0xFF) / 255.0};
}

// Disks: two tones of a muted steel blue, light for the smallest diameter and
// darker for the largest, so the dark-red force lines read on both.
const Rgb kSmallDisk = from_hex(0xdde4ec);
const Rgb kLargeDisk = from_hex(0x9fb1c6);
const char* const kDiskStroke = "#4a5a6e";
const char* const kForceColour = "#7a0c0c";
const char* const kSlidingColour = "#0a7cff";
const char* const kOpenColour = "#666666";
const char* const kImageBoxColour = "#55657a";
const char* const kFont = "DejaVu Sans, Helvetica, Arial, sans-serif";

/// "10⁻⁴" for an exact power of ten, else the number itself.
std::string power_of_ten_label(double v) {
  const double e = std::round(std::log10(v));
  if (std::fabs(v - std::pow(10.0, e)) > 1e-9 * v) return sig(v);
  static const char* const digits[] = {"⁰", "¹", "²", "³", "⁴", "⁵", "⁶", "⁷", "⁸", "⁹"};
  std::string out = "10";
  if (e < 0) out += "⁻";
  for (const char c : std::to_string(static_cast<int>(std::fabs(e)))) out += digits[c - '0'];
  return out;
}

/// Mobility colour map: the lower 80% of matplotlib's "plasma" (dark blue ->
/// magenta -> orange), perceptually ordered and, unlike its pale yellow end,
/// still visible on light disks. Samples at t = 0, 0.1, ..., 0.8 of plasma.
Rgb mobility_colour(double t) {
  static const unsigned samples[] = {0x0d0887, 0x41049d, 0x6a00a8, 0x8f0da4, 0xb12a90,
                                     0xcc4778, 0xe16462, 0xf2844b, 0xfca636};
  constexpr int n = sizeof samples / sizeof samples[0];
  const double u = std::min(1.0, std::max(0.0, t)) * (n - 1);
  const int k = std::min(n - 2, static_cast<int>(u));
  return mix(from_hex(samples[k]), from_hex(samples[k + 1]), u - k);
}

// ------------------------------------------------------------------ geometry

/// The drawn region in simulation coordinates (y up). SVG coordinates are
/// (x, -y), so the box [0, L)^2 occupies x in [0, L], Y in [-L, 0].
struct View {
  double x0, y0, x1, y1;
  bool overlaps(double xa, double ya, double xb, double yb) const {
    return std::max(xa, xb) > x0 && std::min(xa, xb) < x1 && std::max(ya, yb) > y0 &&
           std::min(ya, yb) < y1;
  }
  bool shows_disk(Vec2 c, double radius) const {
    return overlaps(c.x - radius, c.y - radius, c.x + radius, c.y + radius);
  }
};

/// Periodic lattice vectors S = kx (L, 0) + ky (s, L), with s the image shift
/// reduced to [-L/2, L/2), that can bring something within `reach` of the box
/// into view; S = 0 excluded. ky (s, L) differs from ky (gamma L, L) by a
/// multiple of (L, 0), so this is the Lees-Edwards lattice.
std::vector<Vec2> image_shifts(const Box& box, double shift, double reach) {
  const int k = static_cast<int>(std::ceil(reach / box.L)) + 1;
  std::vector<Vec2> shifts;
  for (int ky = -k; ky <= k; ++ky)
    for (int kx = -k - 1; kx <= k + 1; ++kx)
      if (kx != 0 || ky != 0) shifts.push_back({kx * box.L + ky * shift, ky * box.L});
  return shifts;
}

std::string point(Vec2 r) { return num(r.x) + "," + num(-r.y); }

void write_line(std::ostringstream& s, const char* cls, Vec2 a, Vec2 b, double width,
                const std::string& stroke) {
  s << "<line class=\"" << cls << "\" x1=\"" << num(a.x) << "\" y1=\"" << num(-a.y) << "\" x2=\""
    << num(b.x) << "\" y2=\"" << num(-b.y) << "\" stroke-width=\"" << num(width) << "\"";
  if (!stroke.empty()) s << " stroke=\"" << stroke << "\"";
  s << "/>\n";
}

// ------------------------------------------------------------------- caption

enum class Swatch { none, disk, rattler, image, force, sliding, sliding_mark, open, colour_bar };

struct CaptionItem {
  Swatch swatch = Swatch::none;
  Markup label;
  Rgb fill{0, 0, 0};  ///< disk swatches
  double radius = 0;  ///< disk swatches, in font units
  bool bold = false;
};

/// The drawing of one packing: geometry, measurements and the options, with
/// one method per layer. Writes into a string buffer, copied to the caller's
/// stream at the end so a failure never leaves half a document behind.
class SvgScene {
 public:
  SvgScene(const Packing& p, const DrawOptions& o, const ModelParams& model)
      : p_(p),
        o_(o),
        meas_(measure(p, model)),
        forces_(evaluate_forces(p, model)),
        L_(p.box.L),
        font_(o.font_pixels / o.pixels_per_unit) {
    sigma_min_ = *std::min_element(p.diameters.begin(), p.diameters.end());
    sigma_max_ = *std::max_element(p.diameters.begin(), p.diameters.end());
    shift_ = p.box.image_shift();
    if (shift_ >= 0.5 * L_) shift_ -= L_;
    const double m = o.margin;
    view_ = {-m, -m, L_ + m, L_ + m};
    shifts_ = image_shifts(p.box, shift_, m + sigma_max_);
    for (const auto& c : forces_.contacts) fn_max_ = std::max(fn_max_, c.force.fn);
  }

  std::string document() {
    build_caption();
    const double picture_width = view_.x1 - view_.x0;
    const double pad = 0.6 * font_;
    const double width = std::max(picture_width, caption_width_ + 2.0 * pad);
    // Centre the picture when the caption is wider than it.
    const double x0 = view_.x0 - 0.5 * (width - picture_width);
    const double y0 = -view_.y1;
    const double caption_top = -view_.y0;
    const double height =
        caption_top - y0 + row_height() * static_cast<double>(rows_.size()) + 0.6 * font_;
    const double ppu = o_.pixels_per_unit;

    s_ << "<?xml version=\"1.0\" encoding=\"UTF-8\" standalone=\"no\"?>\n"
       << "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\""
       << num(width * ppu, 1) << "\" height=\"" << num(height * ppu, 1) << "\" viewBox=\""
       << num(x0) << " " << num(y0) << " " << num(width) << " " << num(height) << "\">\n";
    s_ << "<title>"
       << (o_.title.empty() ? "jamode packing, N = " + std::to_string(p_.size())
                            : xml_escape(o_.title))
       << "</title>\n";
    s_ << "<desc>Lengths in units of the small diameter; y points up. Contact line width "
          "proportional to the normal force f_n.</desc>\n";
    write_defs();
    s_ << "<rect x=\"" << num(x0) << "\" y=\"" << num(y0) << "\" width=\"" << num(width)
       << "\" height=\"" << num(height) << "\" fill=\"#ffffff\"/>\n";
    s_ << "<g clip-path=\"url(#jamode-view)\">\n";
    if (o_.show_images) {
      s_ << "<g class=\"periodic-images\" opacity=\"0.42\">\n";
      write_disks(true);
      write_contacts(true);
      s_ << "</g>\n";
      write_image_boxes();
    }
    write_disks(false);
    write_contacts(false);
    write_sliding_marks();
    s_ << "<rect class=\"box\" x=\"0\" y=\"" << num(-L_) << "\" width=\"" << num(L_)
       << "\" height=\"" << num(L_) << "\" fill=\"none\" stroke=\"#000000\" stroke-width=\""
       << num(0.05) << "\"/>\n";
    s_ << "</g>\n";
    // Outside the clip: in a small box the label may run past the margin.
    if (o_.show_images) write_shift_arrow();
    write_caption(x0 + pad, caption_top);
    s_ << "</svg>\n";
    return s_.str();
  }

 private:
  double row_height() const { return 1.55 * font_; }
  double glyph_width() const { return 0.56 * font_; }

  Rgb disk_fill(double sigma) const {
    const double range = sigma_max_ - sigma_min_;
    const double t = range > 1e-12 ? (sigma - sigma_min_) / range : 0.0;
    return mix(kSmallDisk, kLargeDisk, t);
  }

  void write_defs() {
    s_ << "<defs>\n<clipPath id=\"jamode-view\"><rect x=\"" << num(view_.x0) << "\" y=\""
       << num(-view_.y1) << "\" width=\"" << num(view_.x1 - view_.x0) << "\" height=\""
       << num(view_.y1 - view_.y0) << "\"/></clipPath>\n";
    s_ << "<marker id=\"jamode-arrow\" viewBox=\"0 0 10 10\" refX=\"9\" refY=\"5\" "
          "markerWidth=\"5\" markerHeight=\"5\" orient=\"auto\"><path d=\"M0,0L10,5L0,10z\" "
          "fill=\"#000000\"/></marker>\n";
    if (by_mobility()) {
      s_ << "<linearGradient id=\"jamode-mobility\" x1=\"0\" y1=\"0\" x2=\"1\" y2=\"0\">";
      for (int k = 0; k <= 8; ++k)
        s_ << "<stop offset=\"" << num(k / 8.0) << "\" stop-color=\""
           << hex(mobility_colour(k / 8.0)) << "\"/>";
      s_ << "</linearGradient>\n";
    }
    s_ << "</defs>\n";
  }

  /// The image boxes one period above and below, at x offsets +s and -s.
  void write_image_boxes() {
    s_ << "<g class=\"image-boxes\" fill=\"none\" stroke=\"" << kImageBoxColour
       << "\" stroke-width=\"" << num(0.04) << "\" stroke-dasharray=\"0.3 0.2\">\n";
    for (int ky = -1; ky <= 1; ky += 2)
      for (int kx = -2; kx <= 2; ++kx) {
        const double x = kx * L_ + ky * shift_;
        const double y = ky * L_;
        if (!view_.overlaps(x, y, x + L_, y + L_)) continue;
        s_ << "<rect x=\"" << num(x) << "\" y=\"" << num(-(y + L_)) << "\" width=\"" << num(L_)
           << "\" height=\"" << num(L_) << "\"/>\n";
      }
    s_ << "</g>\n";
  }

  void write_circle(const char* cls, Vec2 c, std::size_t i) {
    s_ << "<circle class=\"" << cls << "\" cx=\"" << num(c.x) << "\" cy=\"" << num(-c.y)
       << "\" r=\"" << num(0.5 * p_.diameters[i]) << "\" fill=\"" << hex(disk_fill(p_.diameters[i]))
       << "\"";
    if (meas_.rattler[i]) s_ << " fill-opacity=\"0.35\" stroke-dasharray=\"0.12 0.08\"";
    s_ << "/>\n";
  }

  void write_disks(bool images) {
    s_ << "<g class=\"" << (images ? "image-disks" : "disks") << "\" stroke=\"" << kDiskStroke
       << "\" stroke-width=\"" << num(0.025) << "\">\n";
    for (std::size_t i = 0; i < p_.size(); ++i) {
      const Vec2 r = p_.positions[i];
      const double radius = 0.5 * p_.diameters[i];
      if (!images) {
        write_circle(meas_.rattler[i] ? "rattler" : "disk", r, i);
        continue;
      }
      for (const Vec2 shift : shifts_)
        if (view_.shows_disk(r + shift, radius)) write_circle("image", r + shift, i);
    }
    s_ << "</g>\n";
  }

  double line_width(double fn) const {
    if (!(fn > 0.0)) return o_.min_line_width;
    return std::max(o_.min_line_width, o_.max_line_width * fn / fn_max_);
  }

  /// The contact network in three groups drawn weakest first: open (f_n <= 0,
  /// thin dashed), sticking, sliding. Each contact is one element; a contact
  /// across the boundary is a path of two segments, one from each disk toward
  /// its partner's nearest image.
  void write_contacts(bool images) {
    enum Kind { open, sticking, sliding };
    static const char* const classes[] = {"open", "contact", "sliding"};
    for (int kind = open; kind <= sliding; ++kind) {
      s_ << "<g class=\"" << (images ? "contact-images" : "contacts") << "\"";
      if (kind == open)
        s_ << " stroke=\"" << kOpenColour << "\" stroke-dasharray=\"0.1 0.08\"";
      else if (!by_mobility())
        s_ << " stroke=\"" << (kind == sliding ? kSlidingColour : kForceColour) << "\"";
      s_ << " stroke-linecap=\"round\">\n";
      for (std::size_t c = 0; c < p_.contacts.size(); ++c) {
        const Contact& k = p_.contacts[c];
        const double fn = forces_.contacts[c].force.fn;
        const int this_kind = !(fn > 0.0) ? open : (k.sliding ? sliding : sticking);
        if (this_kind != kind) continue;
        const std::string stroke = (kind != open && by_mobility())
                                       ? hex(mobility_colour(bar_position(meas_.mobility[c])))
                                       : std::string();
        const Vec2 ri = p_.positions[k.i];
        const Vec2 rj = p_.positions[k.j];
        const Vec2 d = p_.box.separation(ri, rj);
        const Vec2 wrap_shift = (ri - d) - rj;  // lattice vector, 0 unless across the edge
        const bool across = norm(wrap_shift) > 0.5 * L_;
        const double width = line_width(fn);
        if (images) {
          for (const Vec2 shift : shifts_) {
            if (across && norm(shift + wrap_shift) < 1e-6 * L_) continue;  // primary's 2nd half
            const Vec2 a = ri + shift;
            const Vec2 b = ri - d + shift;
            if (view_.overlaps(a.x, a.y, b.x, b.y))
              write_line(s_, "contact-image", a, b, width, stroke);
          }
        } else if (!across) {
          write_line(s_, classes[kind], ri, rj, width, stroke);
        } else {
          s_ << "<path class=\"" << classes[kind] << "\" d=\"M" << point(ri) << "L" << point(ri - d)
             << "M" << point(rj) << "L" << point(rj + d) << "\" fill=\"none\" stroke-width=\""
             << num(width) << "\"";
          if (!stroke.empty()) s_ << " stroke=\"" << stroke << "\"";
          s_ << "/>\n";
        }
      }
      s_ << "</g>\n";
    }
  }

  /// An arrow in the top margin from the box's corner to the corner of the
  /// image box above, of length a = gamma L - L trunc(gamma): the true shift
  /// gamma L when |gamma| < 1, and within (-L, L) always, so that it starts at
  /// x = 0 (a > 0) or x = L (a < 0) and stays over the box.
  void write_shift_arrow() {
    const double gamma = p_.box.gamma;
    const double a = gamma * L_ - L_ * std::trunc(gamma);
    if (std::fabs(a) < 1e-9 * L_ || o_.margin < 2.0 * font_) return;
    const double x_start = a > 0.0 ? 0.0 : L_;
    const double y = L_ + std::max(0.3 * o_.margin, 0.3 * font_);
    s_ << "<g class=\"shear-shift\">\n";
    s_ << "<line x1=\"" << num(x_start) << "\" y1=\"" << num(-L_) << "\" x2=\"" << num(x_start)
       << "\" y2=\"" << num(-(L_ + o_.margin)) << "\" stroke=\"#000000\" stroke-width=\""
       << num(0.04) << "\" stroke-dasharray=\"0.08 0.12\"/>\n";
    s_ << "<line x1=\"" << num(x_start) << "\" y1=\"" << num(-y) << "\" x2=\"" << num(x_start + a)
       << "\" y2=\"" << num(-y) << "\" stroke=\"#000000\" stroke-width=\"" << num(0.06)
       << "\" marker-end=\"url(#jamode-arrow)\"/>\n";
    std::string label = "γL = " + sig(gamma * L_, 4);
    if (std::fabs(gamma) >= 1.0) label += " ≡ " + sig(a, 4) + " (mod L)";
    // The label starts at the reference edge and runs over the box, so a
    // short arrow never pushes it out of the picture.
    s_ << "<text x=\"" << num(x_start + (a > 0.0 ? 0.15 : -0.15) * font_) << "\" y=\""
       << num(-y - 0.35 * font_) << "\" font-family=\"" << kFont << "\" font-size=\"" << num(font_)
       << "\" text-anchor=\"" << (a > 0.0 ? "start" : "end")
       << "\" stroke=\"#ffffff\" stroke-width=\"" << num(0.25 * font_)
       << "\" paint-order=\"stroke\" stroke-linejoin=\"round\">" << text(label).xml << "</text>\n";
    s_ << "</g>\n";
  }

  // ----------------------------------------------------------------- caption

  double item_width(const CaptionItem& item) const {
    double swatch = 0.0;
    switch (item.swatch) {
      case Swatch::none:
        break;
      case Swatch::disk:
      case Swatch::rattler:
      case Swatch::image:
        swatch = 1.5 * font_;
        break;
      case Swatch::force:
      case Swatch::sliding:
      case Swatch::sliding_mark:
      case Swatch::open:
        swatch = 2.2 * font_;
        break;
      case Swatch::colour_bar:  // the bottom label, the bar and "1" after the label
        swatch = 10.0 * font_ + (bar_bottom_label().glyphs + 1.0) * glyph_width();
        break;
    }
    return swatch + item.label.glyphs * glyph_width();
  }

  std::vector<CaptionItem> stats_items() const {
    const Measurements& m = meas_;
    const int n_rattlers = static_cast<int>(p_.size()) - m.n_nonrattlers;
    std::vector<CaptionItem> items;
    auto add = [&](Markup label) {
      CaptionItem item;
      item.label = std::move(label);
      items.push_back(item);
    };
    add(text("N = " + std::to_string(p_.size()) + " (" + std::to_string(n_rattlers) +
             " rattlers)"));
    char phi[32];
    std::snprintf(phi, sizeof phi, "%.4f", m.phi);
    add(text(std::string("φ = ") + phi));
    add(text("μ = " + sig(p_.mu)));
    add(text("γ = " + sig(p_.box.gamma)));
    add(text("z = " + num(m.z, 3)));
    add(text("P = " + sig(m.pressure, 3)));
    add(text("Σ̂") + sub("xy") + text(" = " + sig(m.sigma_hat_xy, 3)));
    add(text("contacts = " + std::to_string(p_.contacts.size()) + " (" +
             std::to_string(m.n_sliding) + " sliding)"));
    return items;
  }

  std::vector<CaptionItem> legend_items() const {
    std::vector<CaptionItem> items;
    auto add = [&](Swatch swatch, Markup label, Rgb fill = {0, 0, 0}, double radius = 0.42) {
      CaptionItem item;
      item.swatch = swatch;
      item.label = std::move(label);
      item.fill = fill;
      item.radius = radius;
      items.push_back(item);
    };
    add(Swatch::disk, text("σ = " + sig(sigma_min_)), kSmallDisk, 0.34);
    if (sigma_max_ > sigma_min_) add(Swatch::disk, text("σ = " + sig(sigma_max_)), kLargeDisk);
    if (std::count(meas_.rattler.begin(), meas_.rattler.end(), true) > 0)
      add(Swatch::rattler, text("rattler"), kLargeDisk);
    if (o_.show_images) add(Swatch::image, text("periodic image"), kLargeDisk);
    bool any_open = false;
    bool any_sliding = false;
    for (std::size_t c = 0; c < p_.contacts.size(); ++c) {
      const bool bearing = forces_.contacts[c].force.fn > 0.0;
      any_open = any_open || !bearing;
      any_sliding = any_sliding || (bearing && p_.contacts[c].sliding);
    }
    if (fn_max_ > 0.0)
      add(Swatch::force, text("width ∝ f") + sub("n") + text(", max f") + sub("n") +
                             text(" = " + sig(fn_max_, 3)));
    if (any_sliding) add(by_mobility() ? Swatch::sliding_mark : Swatch::sliding, text("sliding"));
    if (any_open) add(Swatch::open, text("f") + sub("n") + text(" ≤ 0"));
    if (by_mobility())
      add(Swatch::colour_bar,
          text(log_scale() ? "log mobility K" : "mobility K") + sub("t") + text("|ξ|/(μf") +
              sub("n") + text(")"));
    return items;
  }

  /// Flows the caption's blocks (title, measurements, legend) into rows no
  /// wider than the picture or the widest single item, whichever is wider.
  void build_caption() {
    double limit = view_.x1 - view_.x0 - 1.2 * font_;
    const double gap = 1.2 * font_;
    std::vector<std::vector<CaptionItem>> blocks;
    if (!o_.title.empty()) {
      CaptionItem title;
      title.label = text(o_.title);
      title.label.glyphs *= 1.1;  // bold
      title.bold = true;
      blocks.push_back({title});
    }
    blocks.push_back(stats_items());
    blocks.push_back(legend_items());
    // An item wider than the picture (a long title) widens the document; the
    // other rows may then use that width too.
    for (const auto& block : blocks)
      for (const CaptionItem& item : block) limit = std::max(limit, item_width(item));
    for (const auto& block : blocks) {
      rows_.emplace_back();
      double row_width = 0.0;
      for (const CaptionItem& item : block) {
        const double w = item_width(item);
        if (!rows_.back().empty() && row_width + gap + w > limit) {
          rows_.emplace_back();
          row_width = 0.0;
        }
        row_width += (rows_.back().empty() ? 0.0 : gap) + w;
        rows_.back().push_back(item);
        caption_width_ = std::max(caption_width_, row_width);
      }
    }
  }

  void write_caption(double x_left, double top) {
    const double gap = 1.2 * font_;
    s_ << "<g class=\"caption\" font-family=\"" << kFont << "\" font-size=\"" << num(font_)
       << "\" fill=\"#000000\">\n";
    double baseline = top + 1.15 * font_;
    for (const auto& row : rows_) {
      double x = x_left;
      for (const CaptionItem& item : row) {
        write_swatch(item, x, baseline);
        const double text_x = x + item_width(item) - item.label.glyphs * glyph_width();
        if (item.swatch == Swatch::colour_bar) {
          // Label first, then the bar.
          s_ << "<text x=\"" << num(x) << "\" y=\"" << num(baseline) << "\">" << item.label.xml
             << "</text>\n";
          write_colour_bar(x + item.label.glyphs * glyph_width() + 0.5 * font_, baseline);
        } else {
          s_ << "<text x=\"" << num(text_x) << "\" y=\"" << num(baseline) << "\""
             << (item.bold ? " font-weight=\"bold\"" : "") << ">" << item.label.xml << "</text>\n";
        }
        x += item_width(item) + gap;
      }
      baseline += row_height();
    }
    s_ << "</g>\n";
  }

  void write_swatch(const CaptionItem& item, double x, double baseline) {
    const double mid = baseline - 0.35 * font_;
    const Vec2 centre{x + 0.5 * font_, -mid};
    const Vec2 a{x, -mid};
    const Vec2 b{x + 1.7 * font_, -mid};
    const double r = item.radius * font_;
    switch (item.swatch) {
      case Swatch::none:
      case Swatch::colour_bar:
        break;
      case Swatch::disk:
        s_ << "<circle class=\"legend\" cx=\"" << num(centre.x) << "\" cy=\"" << num(mid)
           << "\" r=\"" << num(r) << "\" fill=\"" << hex(item.fill) << "\" stroke=\"" << kDiskStroke
           << "\" stroke-width=\"" << num(0.025) << "\"/>\n";
        break;
      case Swatch::rattler:
        s_ << "<circle class=\"legend\" cx=\"" << num(centre.x) << "\" cy=\"" << num(mid)
           << "\" r=\"" << num(r) << "\" fill=\"" << hex(item.fill)
           << "\" fill-opacity=\"0.35\" stroke=\"" << kDiskStroke << "\" stroke-width=\""
           << num(0.025) << "\" stroke-dasharray=\"0.12 0.08\"/>\n";
        break;
      case Swatch::image:
        s_ << "<circle class=\"legend\" cx=\"" << num(centre.x) << "\" cy=\"" << num(mid)
           << "\" r=\"" << num(r) << "\" fill=\"" << hex(item.fill) << "\" stroke=\"" << kDiskStroke
           << "\" stroke-width=\"" << num(0.025) << "\" opacity=\"0.42\"/>\n";
        break;
      case Swatch::force:
        write_line(s_, "legend", a, b, o_.max_line_width,
                   by_mobility() ? hex(mobility_colour(0.5)) : kForceColour);
        break;
      case Swatch::sliding:
        write_line(s_, "legend", a, b, 0.5 * o_.max_line_width, kSlidingColour);
        break;
      case Swatch::sliding_mark:
        write_line(s_, "legend", a, b, 0.5 * o_.max_line_width, hex(mobility_colour(1.0)));
        write_ring("legend", Vec2{0.5 * (a.x + b.x), mid});
        break;
      case Swatch::open:
        s_ << "<line class=\"legend\" x1=\"" << num(a.x) << "\" y1=\"" << num(mid) << "\" x2=\""
           << num(b.x) << "\" y2=\"" << num(mid) << "\" stroke=\"" << kOpenColour
           << "\" stroke-width=\"" << num(o_.min_line_width)
           << "\" stroke-dasharray=\"0.1 0.08\"/>\n";
        break;
    }
  }

  /// "0 [gradient] 1" (linear) or "10⁻⁴ [gradient] 1" (log) with the bar 8
  /// font sizes long.
  void write_colour_bar(double x, double baseline) {
    const double bar = 8.0 * font_;
    const Markup bottom = bar_bottom_label();
    s_ << "<text x=\"" << num(x) << "\" y=\"" << num(baseline) << "\">" << bottom.xml
       << "</text>\n";
    const double bx = x + bottom.glyphs * glyph_width() + 0.45 * font_;
    s_ << "<rect x=\"" << num(bx) << "\" y=\"" << num(baseline - 0.8 * font_) << "\" width=\""
       << num(bar) << "\" height=\"" << num(0.8 * font_)
       << "\" fill=\"url(#jamode-mobility)\" stroke=\"#000000\" stroke-width=\"" << num(0.02)
       << "\"/>\n";
    s_ << "<text x=\"" << num(bx + bar + 0.3 * font_) << "\" y=\"" << num(baseline)
       << "\">1</text>\n";
  }

  bool by_mobility() const { return o_.contact_colour != ContactColour::stick_slip; }
  bool log_scale() const { return o_.contact_colour == ContactColour::log_mobility; }

  /// Where a mobility sits on the colour bar, in [0, 1]: the mobility itself,
  /// or log10(mobility / min) / log10(1 / min) clamped (0 and anything below
  /// log_mobility_min at the bottom).
  double bar_position(double mobility) const {
    if (!log_scale()) return mobility;
    if (!(mobility > o_.log_mobility_min)) return 0.0;
    return std::min(1.0, std::log10(mobility / o_.log_mobility_min) /
                             std::log10(1.0 / o_.log_mobility_min));
  }

  Markup bar_bottom_label() const {
    return text(log_scale() ? "≤" + power_of_ten_label(o_.log_mobility_min) : "0");
  }

  /// The sliding-contact mark: an open black ring (SVG coordinates).
  void write_ring(const char* cls, Vec2 centre_svg) {
    s_ << "<circle class=\"" << cls << "\" cx=\"" << num(centre_svg.x) << "\" cy=\""
       << num(centre_svg.y) << "\" r=\"" << num(0.6 * o_.max_line_width)
       << "\" fill=\"none\" stroke=\"#000000\" stroke-width=\"" << num(0.04) << "\"/>\n";
  }

  /// Rings at the contact points of the sliding contacts (mobility colouring
  /// only, where the line colour alone cannot tell sliding from nearly
  /// sliding). The contact point divides the centre line in the ratio of the
  /// diameters; a contact across the boundary gets one ring at each disk.
  void write_sliding_marks() {
    if (!by_mobility()) return;
    s_ << "<g class=\"sliding-marks\">\n";
    for (std::size_t c = 0; c < p_.contacts.size(); ++c) {
      const Contact& k = p_.contacts[c];
      if (!k.sliding || !(forces_.contacts[c].force.fn > 0.0)) continue;
      const Vec2 ri = p_.positions[k.i];
      const Vec2 rj = p_.positions[k.j];
      const Vec2 d = p_.box.separation(ri, rj);
      const double share_i = p_.diameters[k.i] / (p_.diameters[k.i] + p_.diameters[k.j]);
      const Vec2 at_i = ri - share_i * d;
      write_ring("sliding-mark", Vec2{at_i.x, -at_i.y});
      const bool across = norm((ri - d) - rj) > 0.5 * L_;
      if (across) {
        const Vec2 at_j = rj + (1.0 - share_i) * d;
        write_ring("sliding-mark", Vec2{at_j.x, -at_j.y});
      }
    }
    s_ << "</g>\n";
  }

  const Packing& p_;
  const DrawOptions& o_;
  const Measurements meas_;
  const ForceEvaluation forces_;
  const double L_;
  const double font_;
  double sigma_min_ = 1.0;
  double sigma_max_ = 1.0;
  double shift_ = 0.0;  ///< gamma L reduced to [-L/2, L/2)
  double fn_max_ = 0.0;
  View view_{};
  std::vector<Vec2> shifts_;
  std::vector<std::vector<CaptionItem>> rows_;
  double caption_width_ = 0.0;
  std::ostringstream s_;
};

}  // namespace

void DrawOptions::validate() const {
  if (!(std::isfinite(pixels_per_unit) && pixels_per_unit > 0.0))
    bad("pixels_per_unit", "must be finite and > 0", pixels_per_unit);
  if (!(std::isfinite(margin) && margin >= 0.0)) bad("margin", "must be finite and >= 0", margin);
  if (!(std::isfinite(max_line_width) && max_line_width > 0.0))
    bad("max_line_width", "must be finite and > 0", max_line_width);
  if (!(std::isfinite(min_line_width) && min_line_width >= 0.0 && min_line_width <= max_line_width))
    bad("min_line_width", "must lie in [0, max_line_width]", min_line_width);
  if (!(std::isfinite(log_mobility_min) && log_mobility_min > 0.0 && log_mobility_min < 1.0))
    bad("log_mobility_min", "must lie in (0, 1)", log_mobility_min);
  if (!(std::isfinite(font_pixels) && font_pixels > 0.0))
    bad("font_pixels", "must be finite and > 0", font_pixels);
}

void write_svg(std::ostream& out, const Packing& packing, const DrawOptions& options,
               const ModelParams& model) {
  options.validate();
  validate_packing(packing);
  SvgScene scene(packing, options, model);
  const std::string doc = scene.document();
  out.write(doc.data(), static_cast<std::streamsize>(doc.size()));
  out.flush();
  if (!out) throw OutputError("writing the SVG document failed (stream error)");
}

}  // namespace jamode
