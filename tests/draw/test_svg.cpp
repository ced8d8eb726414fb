// SVG drawing: the document is well-formed standalone SVG, carries one element
// per disk and per contact with the documented classes, puts periodic images
// and boundary-crossing contact lines where the Lees-Edwards geometry says
// (image above at (x + gamma L, y + L)), scales line width with f_n, escapes
// the title, and reports bad options and failing streams.
#include <array>
#include <catch2/catch.hpp>
#include <cstddef>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "jamode/core/error.hpp"
#include "jamode/draw/svg.hpp"
#include "support.hpp"

using namespace jamode;
using Catch::Matchers::Contains;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

std::string draw(const Packing& p, const DrawOptions& o = {}) {
  std::ostringstream out;
  write_svg(out, p, o);
  return out.str();
}

std::size_t count(const std::string& haystack, const std::string& needle) {
  std::size_t n = 0;
  for (auto pos = haystack.find(needle); pos != std::string::npos;
       pos = haystack.find(needle, pos + needle.size()))
    ++n;
  return n;
}

bool valid_references(const std::string& s) {
  static const std::regex entity("&(amp|lt|gt|quot|apos|#[0-9]+|#x[0-9a-fA-F]+);");
  for (auto pos = s.find('&'); pos != std::string::npos; pos = s.find('&', pos + 1))
    if (!std::regex_search(s.begin() + static_cast<std::ptrdiff_t>(pos), s.end(), entity,
                           std::regex_constants::match_continuous))
      return false;
  return true;
}

/// An empty string if `xml` is well formed in the subset write_svg emits
/// (an XML declaration, comments, elements with double-quoted attributes,
/// text, entity references), else the first problem found. Enough to catch
/// unbalanced or misnested tags and unescaped markup characters.
std::string xml_problem(const std::string& xml) {
  std::vector<std::string> open;
  std::size_t pos = 0;
  bool root_closed = false;
  std::string root;
  while (pos < xml.size()) {
    const std::size_t lt = xml.find('<', pos);
    const std::string text =
        xml.substr(pos, lt == std::string::npos ? std::string::npos : lt - pos);
    if (!valid_references(text)) return "bad '&' in text: " + text;
    if ((open.empty()) && text.find_first_not_of(" \n\r\t") != std::string::npos)
      return "text outside the root element: " + text;
    if (lt == std::string::npos) break;
    if (xml.compare(lt, 2, "<?") == 0) {
      if (!root.empty()) return "processing instruction after the root";
      const std::size_t end = xml.find("?>", lt);
      if (end == std::string::npos) return "unterminated <?";
      pos = end + 2;
      continue;
    }
    if (xml.compare(lt, 4, "<!--") == 0) {
      const std::size_t end = xml.find("-->", lt);
      if (end == std::string::npos) return "unterminated comment";
      pos = end + 3;
      continue;
    }
    if (xml.compare(lt, 2, "</") == 0) {
      const std::size_t end = xml.find('>', lt);
      if (end == std::string::npos) return "unterminated end tag";
      const std::string name = xml.substr(lt + 2, end - lt - 2);
      if (open.empty() || open.back() != name) return "end tag </" + name + "> does not match";
      open.pop_back();
      if (open.empty()) root_closed = true;
      pos = end + 1;
      continue;
    }
    if (root_closed) return "a second root element";
    std::size_t k = lt + 1;
    const std::size_t name_end = xml.find_first_of(" \n/>", k);
    if (name_end == std::string::npos || name_end == k) return "bad start tag";
    const std::string name = xml.substr(k, name_end - k);
    if (root.empty()) root = name;
    k = name_end;
    for (;;) {
      k = xml.find_first_not_of(" \n", k);
      if (k == std::string::npos) return "unterminated start tag <" + name;
      if (xml.compare(k, 2, "/>") == 0) {
        pos = k + 2;
        if (open.empty()) root_closed = true;
        break;
      }
      if (xml[k] == '>') {
        open.push_back(name);
        pos = k + 1;
        break;
      }
      const std::size_t eq = xml.find('=', k);
      if (eq == std::string::npos || xml.compare(eq, 2, "=\"") != 0)
        return "attribute without =\"...\" in <" + name;
      const std::size_t close = xml.find('"', eq + 2);
      if (close == std::string::npos) return "unterminated attribute in <" + name;
      const std::string value = xml.substr(eq + 2, close - eq - 2);
      if (value.find('<') != std::string::npos || !valid_references(value))
        return "bad attribute value in <" + name + ">: " + value;
      k = close + 1;
    }
  }
  if (!open.empty()) return "unclosed <" + open.back() + ">";
  if (root != "svg") return "root element is <" + root + ">, not <svg>";
  return "";
}

/// A packing built by hand; contacts given as (i, j) pairs in sorted order.
Packing hand_packing(double L, double gamma, const std::vector<Vec2>& positions,
                     const std::vector<double>& diameters,
                     const std::vector<std::array<int, 2>>& pairs, double mu = 0.5) {
  Packing p;
  p.box = Box{L, gamma};
  p.mu = mu;
  p.positions = positions;
  p.diameters = diameters;
  p.angles.assign(positions.size(), 0.0);
  for (const auto& pr : pairs) p.contacts.push_back(Contact{pr[0], pr[1], 0.0, false});
  validate_packing(p);
  return p;
}

/// stroke-width of every element of class `cls`, in document order.
std::vector<double> widths_of(const std::string& svg, const std::string& cls) {
  const std::regex element("<(line|path) class=\"" + cls + "\"[^>]*stroke-width=\"([0-9.]+)\"");
  std::vector<double> widths;
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), element);
       it != std::sregex_iterator(); ++it)
    widths.push_back(std::stod((*it)[2].str()));
  return widths;
}

}  // namespace

TEST_CASE("write_svg writes a well-formed standalone SVG document", "[draw]") {
  const double gamma = GENERATE(0.0, 0.7, -0.3, 2.25);
  const Packing p = test::random_packing(32, 0.86, 3, 0.5, gamma);
  const std::string svg = draw(p);

  CHECK(svg.rfind("<?xml", 0) == 0);
  CHECK(svg.size() >= 7);
  CHECK(svg.compare(svg.size() - 7, 7, "</svg>\n") == 0);
  CHECK_THAT(svg, Contains("xmlns=\"http://www.w3.org/2000/svg\""));
  CHECK_THAT(svg, Contains("viewBox=\""));
  CHECK_THAT(svg, Contains(" width=\""));
  CHECK_THAT(svg, Contains(" height=\""));
  INFO(xml_problem(svg));
  CHECK(xml_problem(svg).empty());
  CHECK(count(svg, "<g ") + count(svg, "<g>") == count(svg, "</g>"));
  CHECK(count(svg, "<text ") == count(svg, "</text>"));
  // One primary circle per disk and one primary element per contact.
  CHECK(count(svg, "class=\"disk\"") + count(svg, "class=\"rattler\"") == p.size());
  CHECK(count(svg, "class=\"contact\"") + count(svg, "class=\"sliding\"") +
            count(svg, "class=\"open\"") ==
        p.contacts.size());
  CHECK(count(svg, "class=\"image\"") > 0);
}

TEST_CASE("periodic images sit at the Lees-Edwards-shifted positions", "[draw]") {
  // Disk 1 near the lower-left corner: with a margin of 1.5 its images to the
  // right, above and above-right are in view; disk 0 in the middle has none.
  DrawOptions o;
  o.margin = 1.5;

  SECTION("gamma = 0: images at (x + L, y), (x, y + L), (x + L, y + L)") {
    const Packing p = hand_packing(5.0, 0.0, {{2.5, 2.5}, {0.3, 0.3}}, {1.0, 1.0}, {});
    const std::string svg = draw(p, o);
    CHECK(count(svg, "class=\"image\"") == 3);
    CHECK_THAT(svg, Contains("class=\"image\" cx=\"5.3\" cy=\"-0.3\""));
    CHECK_THAT(svg, Contains("class=\"image\" cx=\"0.3\" cy=\"-5.3\""));
    CHECK_THAT(svg, Contains("class=\"image\" cx=\"5.3\" cy=\"-5.3\""));
  }
  SECTION("gamma = 0.7: the images above are shifted by gamma L = 3.5") {
    const Packing p = hand_packing(5.0, 0.7, {{2.5, 2.5}, {0.3, 0.3}}, {1.0, 1.0}, {});
    const std::string svg = draw(p, o);
    // Above: x + 3.5 = 3.8 and its neighbour 3.8 - L = -1.2; right: 5.3.
    CHECK(count(svg, "class=\"image\"") == 3);
    CHECK_THAT(svg, Contains("class=\"image\" cx=\"3.8\" cy=\"-5.3\""));
    CHECK_THAT(svg, Contains("class=\"image\" cx=\"-1.2\" cy=\"-5.3\""));
    CHECK_THAT(svg, Contains("class=\"image\" cx=\"5.3\" cy=\"-0.3\""));
    // The arrow of the shift and its label.
    CHECK_THAT(svg, Contains("class=\"shear-shift\""));
    CHECK_THAT(svg, Contains("γL = 3.5"));
  }
  SECTION("without images only the disks themselves are drawn") {
    o.show_images = false;
    const Packing p = hand_packing(5.0, 0.7, {{2.5, 2.5}, {0.3, 0.3}}, {1.0, 1.4}, {});
    const std::string svg = draw(p, o);
    CHECK(count(svg, "class=\"image\"") == 0);
    CHECK(count(svg, "<circle") == 2 + count(svg, "<circle class=\"legend\""));
  }
}

TEST_CASE("each contact is one element, classed sticking, sliding or open", "[draw]") {
  // (0,1): r = 0.9, sigma = 1 -> f_n = 0.1, sticking; (0,2): r = 0.8,
  // sigma = 1.2 -> f_n = 1/3, sliding; (3,4): r = 1.05 -> f_n < 0, open.
  // In a box of 10 every disk is more than the margin away from the edges.
  Packing p = hand_packing(10.0, 0.0, {{4, 4}, {4.9, 4}, {4, 4.8}, {6.5, 6}, {7.55, 6}},
                           {1.0, 1.0, 1.4, 1.0, 1.0}, {{0, 1}, {0, 2}, {3, 4}});
  p.contacts[1].sliding = true;
  const std::string svg = draw(p);
  CHECK(xml_problem(svg).empty());
  CHECK(count(svg, "class=\"contact\"") == 1);
  CHECK(count(svg, "class=\"sliding\"") == 1);
  CHECK(count(svg, "class=\"open\"") == 1);
  // No disk is near an edge, so no contact line has a periodic copy.
  CHECK(count(svg, "class=\"contact-image\"") == 0);
}

TEST_CASE("contact line width is proportional to the normal force", "[draw]") {
  // f_n = 0.1, 1/3 and 0.2 (r = 0.8 at sigma = 1), all sticking.
  const Packing p = hand_packing(6.0, 0.0, {{1, 1}, {1.9, 1}, {1, 1.8}, {3.5, 3}, {4.3, 3}},
                                 {1.0, 1.0, 1.4, 1.0, 1.0}, {{0, 1}, {0, 2}, {3, 4}});
  DrawOptions o;
  const std::vector<double> w = widths_of(draw(p, o), "contact");
  REQUIRE(w.size() == 3);
  CHECK(w[0] < w[2]);
  CHECK(w[2] < w[1]);
  // Widths are written with 3 decimals: absolute error <= 5e-4.
  CHECK_THAT(w[1], WithinAbs(o.max_line_width, 5e-4));
  CHECK_THAT(w[0], WithinAbs(o.max_line_width * 0.1 / (1.0 / 3.0), 5e-4));
  CHECK_THAT(w[2], WithinAbs(o.max_line_width * 0.2 / (1.0 / 3.0), 5e-4));

  SECTION("weak forces are floored at the minimum width") {
    o.min_line_width = 0.1;
    const std::vector<double> floored = widths_of(draw(p, o), "contact");
    REQUIRE(floored.size() == 3);
    CHECK_THAT(floored[0], WithinAbs(0.1, 5e-4));
  }
}

TEST_CASE("a contact across the Lees-Edwards boundary points at the partner's image", "[draw]") {
  // L = 5, gamma = 0.7: j at (4.6, 4.8) has its image one box below at
  // (4.6 - 3.5, -0.2) = (1.1, -0.2), so d = r_i - r_j = (-0.1, 0.4). The line
  // runs from r_i to r_i - d = (1.1, -0.2) and from r_j to r_j + d = (4.5, 5.2);
  // SVG y is -y.
  const Packing p = hand_packing(5.0, 0.7, {{1.0, 0.2}, {4.6, 4.8}}, {1.0, 1.0}, {{0, 1}});
  const std::string svg = draw(p);
  CHECK(xml_problem(svg).empty());
  CHECK(count(svg, "class=\"contact\"") == 1);
  CHECK_THAT(svg, Contains("<path class=\"contact\" d=\"M1,-0.2L1.1,0.2M4.6,-4.8L4.5,-5.2\""));
}

TEST_CASE("the title is XML-escaped", "[draw]") {
  const Packing p = test::random_packing(16, 0.86, 5);
  DrawOptions o;
  o.title = "<b>\"Tom\" & 'Jerry'</b> at φ > 0.84";
  const std::string svg = draw(p, o);
  CHECK(xml_problem(svg).empty());
  CHECK_THAT(svg,
             Contains("&lt;b&gt;&quot;Tom&quot; &amp; &apos;Jerry&apos;&lt;/b&gt; at φ &gt; 0.84"));
  CHECK(svg.find("<b>") == std::string::npos);
}

TEST_CASE("a packing without contacts draws disks and no contact lines", "[draw]") {
  const Packing p = hand_packing(6.0, 0.7, {{1, 1}, {4, 4}}, {1.0, 1.4}, {});
  const std::string svg = draw(p);
  CHECK(xml_problem(svg).empty());
  CHECK(count(svg, "class=\"contact\"") + count(svg, "class=\"sliding\"") +
            count(svg, "class=\"open\"") ==
        0);
  // Every disk is a rattler when nothing touches.
  CHECK(count(svg, "class=\"rattler\"") == 2);
  CHECK_THAT(svg, Contains("contacts = 0"));
}

TEST_CASE("mobility colouring colours contacts from 0 to the Coulomb cone", "[draw]") {
  // Two sticking contacts, one with xi = 0 (mobility 0) and one on the cone,
  // Kt |xi| = mu f_n (mobility 1): the two ends of the colour map.
  Packing p = hand_packing(10.0, 0.0, {{4, 4}, {4.9, 4}, {6.5, 6}, {7.3, 6}}, {1.0, 1.0, 1.0, 1.0},
                           {{0, 1}, {2, 3}}, 0.5);
  const double kt = ModelParams{}.k_tangential;
  p.contacts[1].xi = p.mu * 0.2 / kt;
  DrawOptions o;
  o.contact_colour = ContactColour::mobility;
  const std::string svg = draw(p, o);
  CHECK(xml_problem(svg).empty());
  CHECK_THAT(svg, Contains("id=\"jamode-mobility\""));
  CHECK(count(svg, "class=\"contact\"") == 2);
  // No disk is near an edge, so there are no periodic copies of the lines.
  CHECK(count(svg, "class=\"contact-image\"") == 0);
  CHECK(count(svg, "stroke=\"#0d0887\"/>") == 1);  // mobility 0
  CHECK(count(svg, "stroke=\"#fca636\"/>") == 1);  // mobility 1
}

/// Stroke colours of the lines of class `cls` ("contact", "sliding"), in
/// document order.
std::vector<std::string> strokes_of(const std::string& svg, const std::string& cls) {
  const std::regex element("<line class=\"" + cls + "\"[^>]*stroke=\"(#[0-9a-f]{6})\"");
  std::vector<std::string> strokes;
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), element);
       it != std::sregex_iterator(); ++it)
    strokes.push_back((*it)[1].str());
  return strokes;
}

TEST_CASE("mobility colours follow the linear and the log bar, sliding contacts ringed",
          "[draw]") {
  // Five equal pairs at r = 0.9 (f_n = K (1 - r) = 0.1, mu = 0.5), far from the
  // edges so no periodic copies: stretches chosen so that Kt|xi|/(mu f_n) is
  // 0, 1e-3, 1e-2, 0.25, and 1 for the last, which slides. The mobilities
  // that land on a sample of the colour map have exact colours: on the linear
  // bar 0.25 -> sample 2 (#6a00a8) and 1 -> sample 8 (#fca636); on the log bar
  // from 1e-4, 1e-3 -> 2 and 1e-2 -> 4 (#b12a90), 0 -> the bottom (#0d0887).
  Packing p = hand_packing(12.0, 0.0,
                           {{2, 2}, {2.9, 2}, {2, 5}, {2.9, 5}, {2, 8}, {2.9, 8}, {6, 3},
                            {6.9, 3}, {6, 7}, {6.9, 7}},
                           std::vector<double>(10, 1.0), {{0, 1}, {2, 3}, {4, 5}, {6, 7}, {8, 9}},
                           0.5);
  const double fn = 0.1;
  const double cone_xi = p.mu * fn / ModelParams{}.k_tangential;  // Kt |xi| = mu f_n
  const double mobilities[] = {0.0, 1e-3, 1e-2, 0.25, 1.0};
  for (std::size_t c = 0; c < 5; ++c) p.contacts[c].xi = mobilities[c] * cone_xi;
  p.contacts[4].sliding = true;
  DrawOptions o;

  SECTION("linear") {
    o.contact_colour = ContactColour::mobility;
    const std::string svg = draw(p, o);
    CHECK(xml_problem(svg).empty());
    const std::vector<std::string> sticking = strokes_of(svg, "contact");
    REQUIRE(sticking.size() == 4);
    CHECK(sticking[3] == "#6a00a8");
    CHECK(strokes_of(svg, "sliding") == std::vector<std::string>{"#fca636"});
    CHECK_THAT(svg, Contains(">0</text>"));
  }
  SECTION("log") {
    o.contact_colour = ContactColour::log_mobility;
    o.log_mobility_min = 1e-4;
    const std::string svg = draw(p, o);
    CHECK(xml_problem(svg).empty());
    CHECK(strokes_of(svg, "contact") ==
          std::vector<std::string>{"#0d0887", "#6a00a8", "#b12a90", strokes_of(svg, "contact")[3]});
    CHECK(strokes_of(svg, "sliding") == std::vector<std::string>{"#fca636"});
    CHECK_THAT(svg, Contains("≤10⁻⁴</text>") && Contains("log mobility"));
  }
  SECTION("the sliding contact is ringed at its contact point in both") {
    for (const ContactColour colour : {ContactColour::mobility, ContactColour::log_mobility}) {
      o.contact_colour = colour;
      const std::string svg = draw(p, o);
      // One ring in the picture, halfway between the equal disks (6, 7) and
      // (6.9, 7) (SVG y = -y), and one in the legend.
      CHECK(count(svg, "class=\"sliding-mark\"") == 1);
      CHECK_THAT(svg, Contains("class=\"sliding-mark\" cx=\"6.45\" cy=\"-7\""));
      CHECK(count(svg, "r=\"0.15\" fill=\"none\"") == 2);  // 0.6 max_line_width
    }
  }
  SECTION("the default drawing has no colour bar and no rings") {
    const std::string svg = draw(p, o);
    CHECK(svg.find("jamode-mobility") == std::string::npos);
    CHECK(svg.find("sliding-mark") == std::string::npos);
    CHECK(count(svg, "class=\"sliding\"") == 1);
    CHECK_THAT(svg, Contains("stroke=\"#0a7cff\""));  // the sliding group's colour
  }
  SECTION("log_mobility_min outside (0, 1) is named") {
    o.contact_colour = ContactColour::log_mobility;
    o.log_mobility_min = 1.0;
    std::ostringstream out;
    REQUIRE_THROWS_AS(write_svg(out, p, o), ConfigError);
    REQUIRE_THROWS_WITH(write_svg(out, p, o), Contains("log_mobility_min"));
  }
}

TEST_CASE("write_svg rejects bad options, bad packings and failing streams", "[draw]") {
  const Packing p = hand_packing(6.0, 0.0, {{1, 1}, {4, 4}}, {1.0, 1.4}, {});
  std::ostringstream out;
  DrawOptions o;

  SECTION("options name the bad field") {
    o.pixels_per_unit = 0.0;
    REQUIRE_THROWS_AS(write_svg(out, p, o), ConfigError);
    REQUIRE_THROWS_WITH(write_svg(out, p, o), Contains("pixels_per_unit"));
    o = DrawOptions{};
    o.min_line_width = 1.0;  // above max_line_width
    REQUIRE_THROWS_WITH(write_svg(out, p, o), Contains("min_line_width"));
    o = DrawOptions{};
    o.margin = -1.0;
    REQUIRE_THROWS_WITH(write_svg(out, p, o), Contains("margin"));
  }
  SECTION("an invalid packing is an input error") {
    Packing outside = p;
    outside.positions[0].x = 7.0;
    REQUIRE_THROWS_AS(write_svg(out, outside, o), InputError);
  }
  SECTION("a failing stream is an output error") {
    out.setstate(std::ios::badbit);
    REQUIRE_THROWS_AS(write_svg(out, p, o), OutputError);
  }
}

TEST_CASE("the test's XML checker rejects broken documents", "[draw]") {
  // Guards the checker above against passing everything.
  CHECK(xml_problem("<svg><g></g></svg>").empty());
  CHECK_FALSE(xml_problem("<svg><g></svg>").empty());
  CHECK_FALSE(xml_problem("<svg><text>a < b</text></svg>").empty());
  CHECK_FALSE(xml_problem("<svg><text>Tom & Jerry</text></svg>").empty());
  CHECK_FALSE(xml_problem("<svg a=\"x\"/><svg/>").empty());
  CHECK_FALSE(xml_problem("<html></html>").empty());
}
