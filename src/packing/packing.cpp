#include "jamode/packing/packing.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "jamode/core/error.hpp"
#include "jamode/geometry/cell_list.hpp"

namespace jamode {

double disk_area(const std::vector<double>& diameters) {
  double area = 0.0;
  for (double s : diameters) area += 0.25 * M_PI * s * s;
  return area;
}

double disk_area(const Packing& p) { return disk_area(p.diameters); }

double packing_fraction(const Packing& p) { return disk_area(p) / p.box.area(); }

Packing mirror_image(const Packing& p) {
  Packing q = p;
  q.box.gamma = -p.box.gamma;
  for (std::size_t i = 0; i < p.size(); ++i) {
    q.positions[i] = q.box.wrap({-p.positions[i].x, p.positions[i].y});
    q.angles[i] = -p.angles[i];
  }
  for (auto& c : q.contacts) c.xi = -c.xi;
  return q;
}

void sync_contacts(Packing& p) {
  double max_diameter = 0.0;
  for (double s : p.diameters) max_diameter = std::max(max_diameter, s);
  CellList cells;
  const auto candidates = cells.pairs_within(p.box, p.positions, max_diameter);

  std::vector<Contact> updated;
  updated.reserve(candidates.size());
  std::size_t old = 0;  // both lists are sorted by (i, j): merge
  for (const auto& c : candidates) {
    const double r = norm(p.box.separation(p.positions[c.i], p.positions[c.j]));
    if (!(r < p.mean_diameter(c.i, c.j))) continue;
    while (old < p.contacts.size() &&
           (p.contacts[old].i < c.i || (p.contacts[old].i == c.i && p.contacts[old].j < c.j)))
      ++old;
    if (old < p.contacts.size() && p.contacts[old].i == c.i && p.contacts[old].j == c.j)
      updated.push_back(p.contacts[old]);
    else
      updated.push_back(Contact{c.i, c.j, 0.0, false});
  }
  p.contacts = std::move(updated);
}

namespace {
[[noreturn]] void invalid(const std::string& what) {
  throw InputError("invalid packing: " + what);
}
}  // namespace

void validate_packing(const Packing& p) {
  const std::size_t n = p.diameters.size();
  if (n == 0) invalid("it has no disks");
  if (p.positions.size() != n || p.angles.size() != n) {
    std::ostringstream msg;
    msg << n << " diameters but " << p.positions.size() << " positions and " << p.angles.size()
        << " angles";
    invalid(msg.str());
  }
  if (!(std::isfinite(p.box.L) && p.box.L > 0)) invalid("box side L must be finite and > 0");
  if (!std::isfinite(p.box.gamma)) invalid("shear strain gamma is not finite");
  if (!(std::isfinite(p.mu) && p.mu >= 0)) invalid("mu must be finite and >= 0");
  double smallest = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    if (!(std::isfinite(p.diameters[i]) && p.diameters[i] > 0))
      invalid("diameter " + std::to_string(i) + " is not finite and positive");
    smallest = std::min(smallest, p.diameters[i]);
  }
  // Double precision holds a coordinate of size L to eps L and the image
  // shift gamma L to eps |gamma| L. Beyond 2^32 smallest diameters that is
  // more than a millionth of a diameter (jammed overlaps are 1e-8 diameters):
  // the geometry is not resolved, and such a box (L = 1e300, or diameters of
  // 1e-300, read from a damaged file) is refused rather than relaxed into
  // nonsense. The bound is loose on purpose: no protocol comes near it.
  const double span = std::max(p.box.L, std::fabs(p.box.gamma) * p.box.L);
  if (!(span <= std::ldexp(smallest, 32))) {
    std::ostringstream msg;
    msg << "box side L = " << p.box.L << " with shear strain gamma = " << p.box.gamma
        << " spans more than 2^32 smallest diameters (" << smallest
        << "): double precision cannot resolve its contacts";
    invalid(msg.str());
  }
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2 r = p.positions[i];
    if (!(std::isfinite(r.x) && std::isfinite(r.y)))
      invalid("position " + std::to_string(i) + " is not finite");
    if (r.x < 0 || r.x >= p.box.L || r.y < 0 || r.y >= p.box.L)
      invalid("position " + std::to_string(i) + " lies outside [0, L)");
    if (!std::isfinite(p.angles[i])) invalid("angle " + std::to_string(i) + " is not finite");
  }
  for (std::size_t c = 0; c < p.contacts.size(); ++c) {
    const Contact& k = p.contacts[c];
    if (k.i < 0 || k.j <= k.i || static_cast<std::size_t>(k.j) >= n)
      invalid("contact " + std::to_string(c) + " has pair (" + std::to_string(k.i) + ", " +
              std::to_string(k.j) + "), which needs 0 <= i < j < N");
    if (c > 0) {
      const Contact& prev = p.contacts[c - 1];
      if (prev.i > k.i || (prev.i == k.i && prev.j >= k.j))
        invalid("contacts are not sorted by (i, j) without repeats at contact " +
                std::to_string(c));
    }
    if (!std::isfinite(k.xi)) invalid("xi of contact " + std::to_string(c) + " is not finite");
  }
}

}  // namespace jamode
