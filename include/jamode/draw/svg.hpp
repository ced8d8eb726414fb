// SVG drawing of a packing, the way physicists look at one.
//
// Disks shaded by diameter (small and large in two tones), rattlers faded with
// a dashed outline, periodic images of the disks near the box edges drawn
// lighter (the image one box above a disk at (x, y) sits at (x + gamma L,
// y + L), SPEC section 2), the box outline and the outlines of the image boxes
// above and below at their Lees-Edwards-shifted positions with an arrow of
// length gamma L (reduced to [-L/2, L/2)), and the contact network as lines
// between centres whose width is proportional to the normal force f_n (the
// largest f_n gets `max_line_width`). Sliding contacts are drawn in a distinct
// colour, contacts with f_n <= 0 thin and dashed. A caption under the picture
// gives N, phi, mu, gamma, z, P and Sigma_hat_xy (from jamode::measure) and a
// legend. y points up in the picture as in the simulation.
//
// Lines across the boundary: with d = r_i - r_j the minimum-image separation,
// a contact is drawn from r_i to r_i - d and, when that end lies outside the
// box, also from r_j to r_j + d, so each disk's line points at its partner's
// nearest image. With images shown, the same segment is repeated (faded) at
// every periodic image that falls into the margin.
//
// Each primary element carries a class the caller can count on: circles
// "disk" or "rattler" (one per disk), "image" (periodic copies), "legend";
// contacts "contact" (sticking, f_n > 0), "sliding", "open" (f_n <= 0), one
// element per contact, and "contact-image" for their periodic copies.
// With contact_colour = mobility the sticking and sliding lines are coloured
// by Kt|xi|/(mu f_n) (Measurements::mobility) on a linear colour bar from 0 to
// 1; with log_mobility by log10 of it from log_mobility_min (and everything
// below, 0 included) to 1, which separates the many contacts far from sliding
// (mobility ~ 1e-3, paper Fig. 9) that a linear bar paints alike. Either way
// sliding contacts sit at the bar's top end and are also marked by a ring at
// the contact point (class "sliding-mark", one per contact end drawn in the
// box), so they stay apart from sticking contacts that are merely close to
// the Coulomb cone.
// The SVG user unit is the small diameter sigma_s; width and height are in
// pixels (pixels_per_unit each). Text sizes are set in pixels so captions stay
// legible at any scale.
#pragma once

#include <ostream>
#include <string>

#include "jamode/packing/packing.hpp"
#include "jamode/system/model.hpp"

namespace jamode {

/// What colours the contact lines: stick/slip (force colour, sliding in a
/// second colour), or the mobility Kt|xi|/(mu f_n) on a linear or log scale.
enum class ContactColour { stick_slip, mobility, log_mobility };

struct DrawOptions {
  double pixels_per_unit = 30.0;    ///< scale: picture pixels per small diameter
  double margin = 1.5;              ///< band around the box where images show, in sigma_s
  bool show_images = true;          ///< draw periodic images and image boxes
  ContactColour contact_colour = ContactColour::stick_slip;  ///< colouring of contact lines
  double log_mobility_min = 1e-4;  ///< log_mobility: bottom of the colour bar, in (0, 1)
  double max_line_width = 0.25;     ///< width of the line of the largest f_n, in sigma_s
  double min_line_width = 0.04;     ///< width floor so weak contacts stay visible, in sigma_s
  double font_pixels = 13.0;        ///< caption font size in pixels
  std::string title;                ///< optional caption drawn under the picture (escaped)

  /// Throws ConfigError naming the bad field and its value.
  void validate() const;
};

/// Writes a complete standalone SVG 1.1 document for the packing. Validates the
/// packing (InputError) and the options (ConfigError); throws OutputError when
/// the stream fails. The caller's stream formatting state is left unchanged.
void write_svg(std::ostream& out, const Packing& packing, const DrawOptions& options = {},
               const ModelParams& model = {});

}  // namespace jamode
