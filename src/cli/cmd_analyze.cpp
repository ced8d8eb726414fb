// jamode analyze FILE...: ensemble statistics of protocol runs (SPEC 7, 8).
//
// Packings are grouped by (protocol, N, mu, phi_t, method): the protocol and
// the record's N and mu, for shear the target phi_t (the file's --phi-t, or
// "phi_J-D" for a --phi-t-offset D run, whose targets differ per seed), and
// how the file's packings were made (its integrator and every run parameter
// off the default: "fire", "erk-bdf stop=paper"), so that files of two
// methods are never pooled. Per
// group: packings by status; over the jammed ones (--status, by default
// jammed_certified and jammed_uncertified) mean, sd and standard error of
// phi_J, gamma_J, z, P and Sigma_hat_xy, and z_resolved (z over the contacts
// above --resolution <f_n>, the network compare uses); a histogram of Sigma_hat_xy with its
// Gaussian and Weibull (Sigma_hat_xy > 0 only) maximum-likelihood fits; the
// mobility Kt|xi|/(mu f_n) of the load-bearing non-rattler contacts on log
// bins, sliding contacts counted apart; and <gamma_J> against phi_t over the
// shear groups. Every input is read and checked before anything is printed.
#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "commands.hpp"
#include "ensemble_input.hpp"
#include "jamode/analysis/compare.hpp"
#include "jamode/analysis/measurements.hpp"
#include "jamode/analysis/statistics.hpp"
#include "jamode/core/error.hpp"
#include "jamode/protocols/protocol.hpp"
#include "jamode/system/force_field.hpp"
#include "table.hpp"

namespace jamode::cli {

namespace {

constexpr double nan = std::numeric_limits<double>::quiet_NaN();

struct AnalyzeArgs {
  std::vector<std::string> files;
  std::vector<std::string> statuses = jammed_statuses();
  int bins = 10;
  int per_decade = 4;
  double resolution = JammingOptions{}.network_resolution;  ///< of z_resolved
  std::string csv;
  bool json = false;
  bool overwrite = false;
};

std::string short_number(double v) {
  std::ostringstream s;
  s << std::setprecision(10) << v;
  return s.str();
}

// ---- grouping ------------------------------------------------------------------

struct GroupKey {
  enum class Target { none, absolute, offset };
  std::string protocol;
  std::size_t n_disks = 0;
  double mu = 0;
  Target target = Target::none;
  double phi_t = 0;  ///< the target, or the offset below phi_J
  std::string method;  ///< method_of the file

  bool operator<(const GroupKey& o) const {
    return std::tie(protocol, n_disks, mu, target, phi_t, method) <
           std::tie(o.protocol, o.n_disks, o.mu, o.target, o.phi_t, o.method);
  }
  std::string phi_t_label() const {
    if (target == Target::absolute) return short_number(phi_t);
    if (target == Target::offset) return "phi_J-" + short_number(phi_t);
    return "-";
  }
};

struct InputFile {
  std::string path;
  FileHeader header;
  std::vector<PackingRecord> records;
  std::string method;  ///< method_of(header)
};

/// The record's scalar `name`, or `fallback` when it has none (a NaN it has
/// stays NaN: the protocol found the quantity undefined).
double scalar_or(const PackingRecord& r, const std::string& name, double fallback) {
  auto it = r.scalars.find(name);
  return it != r.scalars.end() ? it->second : fallback;
}

/// How a file's packings were made, beyond the group's protocol, N, mu and
/// target: its integrator, then each run parameter whose value is not that
/// of `jamode --protocol P` with no other option ("fire", "erk-bdf
/// stop=paper", "fire step_rule=regrow"), leaving out the keys only other
/// backends read. A key the file lacks (a file made before the option
/// existed) counts as the default; "-" for a file that records no integrator.
std::string method_of(const FileHeader& header) {
  const std::map<std::string, std::string>& p = header.parameters;
  auto integrator = p.find("integrator");
  if (integrator == p.end()) return "-";
  auto protocol = p.find("protocol");
  const std::map<std::string, std::string> defaults =
      default_run_parameters(protocol == p.end() ? std::string() : protocol->second);
  // The group's own keys, and A's and B's source file (A on two offsets'
  // files is one method).
  static const std::set<std::string> not_method = {"protocol", "integrator", "N",    "mu",
                                                   "phi_t",    "phi_t_offset", "input"};
  // Keys of one family of backends: --dt, say, sets both fixed-step ones'
  // steps, and only the one that runs reads its own.
  static const std::set<std::string> sundials = {"arkode-erk", "arkode-dirk", "cvode-bdf",
                                                 "erk-bdf"};
  static const std::map<std::string, std::set<std::string>> read_by = {
      {"verlet_dt", {"verlet"}},
      {"euler_dt", {"euler"}},
      {"drift", {"verlet", "euler"}},
      {"mass", {"verlet", "fire"}},
      {"atol", sundials},
      {"rtol", sundials},
      {"event_location", sundials},
      {"table", {"arkode-erk", "erk-bdf"}},
      {"implicit_table", {"arkode-dirk"}},
      {"max_order", {"cvode-bdf", "erk-bdf"}},
      {"newton_matrix", {"arkode-dirk", "cvode-bdf", "erk-bdf"}},
      {"switch_window", {"erk-bdf"}},
      {"switch_decay", {"erk-bdf"}},
      {"stiff_window", {"erk-bdf"}},
      {"stiff_fraction", {"erk-bdf"}},
      {"return_window", {"erk-bdf"}},
      {"return_events", {"erk-bdf"}}};
  std::string label = integrator->second;
  for (const auto& [key, value] : p) {
    if (not_method.count(key)) continue;
    auto family = read_by.find(key);
    if (family != read_by.end() && !family->second.count(integrator->second)) continue;
    auto d = defaults.find(key);
    if (d != defaults.end() && d->second == value) continue;
    label += " " + key + "=" + value;
  }
  return label;
}

GroupKey key_of(const PackingRecord& r, const InputFile& file) {
  const FileHeader& header = file.header;
  GroupKey k;
  k.protocol = r.protocol;
  k.method = file.method;
  k.n_disks = r.packing.size();
  k.mu = r.packing.mu;
  auto offset = header.parameters.find("phi_t_offset");
  const double phi_t = scalar_or(r, "phi_t", nan);
  if (r.protocol == "shear" && offset != header.parameters.end()) {
    k.target = GroupKey::Target::offset;
    char* end = nullptr;
    k.phi_t = std::strtod(offset->second.c_str(), &end);
    if (end == offset->second.c_str() || *end != '\0' || !std::isfinite(k.phi_t))
      throw InputError("'" + file.path + "': parameter phi_t_offset is not a number (got '" +
                       offset->second + "')");
  } else if (std::isfinite(phi_t)) {
    k.target = GroupKey::Target::absolute;
    k.phi_t = phi_t;
  }
  return k;
}

struct Group {
  GroupKey key;
  std::set<std::string> files;
  std::map<std::string, int> by_status;
  std::vector<const PackingRecord*> included;
};

// ---- per-group samples ---------------------------------------------------------

struct Samples {
  std::vector<double> phi_J, gamma_J, z, z_resolved, pressure, sigma_hat_xy, phi_t;
  std::vector<double> sticking_mobility;  ///< load-bearing non-rattler contacts, not sliding
  std::size_t contacts = 0;               ///< load-bearing contacts among non-rattlers
  std::size_t sliding = 0;
};

void push_finite(std::vector<double>& v, double x) {
  if (std::isfinite(x)) v.push_back(x);
}

Samples collect(const Group& g, double resolution) {
  Samples s;
  const ModelParams model;
  for (const PackingRecord* r : g.included) {
    const Packing& p = r->packing;
    const Measurements m = measure(p, model);
    // Records of a protocol carry phi_J and gamma_J; others are taken as the
    // jammed state they are.
    push_finite(s.phi_J, scalar_or(*r, "phi_J", m.phi));
    push_finite(s.gamma_J, scalar_or(*r, "gamma_J", p.box.gamma));
    push_finite(s.phi_t, scalar_or(*r, "phi_t", nan));
    push_finite(s.z, m.z);
    // z of the network the stopping rule resolves (compare's): a contact of
    // rounding-size force, which two methods reach or miss by their errors,
    // does not count, nor hold a disk out of the rattlers.
    push_finite(s.z_resolved,
                measure(resolved_contacts(p, model, resolution, m.mean_normal_force), model).z);
    push_finite(s.pressure, m.pressure);
    push_finite(s.sigma_hat_xy, m.sigma_hat_xy);
    // The same contacts z counts: a sliding contact sits on the cone
    // (mobility 1) and would be a spike at the top of any log bin.
    const ForceEvaluation e = evaluate_forces(p, model);
    for (std::size_t c = 0; c < p.contacts.size(); ++c) {
      const Contact& k = p.contacts[c];
      if (!(e.contacts[c].force.fn > 0.0) || m.rattler[k.i] || m.rattler[k.j]) continue;
      ++s.contacts;
      if (k.sliding)
        ++s.sliding;
      else
        s.sticking_mobility.push_back(m.mobility[c]);
    }
  }
  return s;
}

// ---- tables --------------------------------------------------------------------

struct Tables {
  Table groups{"groups", "Groups (protocol, N, mu, phi_t, method)",
               {"group", "protocol", "N", "mu", "phi_t", "method", "packings", "included",
                "files"}};
  Table statuses{"status_counts", "Packings by status", {"group", "status", "count"}};
  Table quantities{"quantities", "Included (jammed) packings: mean, sd, standard error",
                   {"group", "quantity", "n", "mean", "sd", "se", "min", "max"}};
  Table fits{"sigma_hat_xy_fits", "Sigma_hat_xy: maximum-likelihood fits",
             {"group", "fit", "n", "excluded", "parameter", "value", "se"}};
  Table sigma_histogram{"sigma_hat_xy_histogram", "Sigma_hat_xy: histogram",
                        {"group", "bin_lo", "bin_hi", "count", "density", "gaussian_density",
                         "weibull_density"}};
  Table mobility{"mobility", "Mobility Kt|xi|/(mu f_n) of load-bearing non-rattler contacts",
                 {"group", "contacts", "sliding", "sliding_fraction", "sticking", "sticking_zero",
                  "sticking_mean"}};
  Table mobility_histogram{"mobility_histogram", "Mobility of sticking contacts: log-binned histogram",
                           {"group", "bin_lo", "bin_hi", "count", "density"}};
  Table gamma_vs_phi_t{"gamma_J_vs_phi_t", "Shear groups: <gamma_J> against phi_t",
                       {"group", "N", "mu", "phi_t", "method", "mean_phi_t", "n", "mean_gamma_J",
                        "sd", "se"}};

  std::vector<Table> all() const {
    return {groups, statuses, quantities, fits, sigma_histogram, mobility, mobility_histogram,
            gamma_vs_phi_t};
  }
};

std::string joined(const std::vector<std::string>& v, const char* sep) {
  std::string s;
  for (std::size_t k = 0; k < v.size(); ++k) s += (k ? sep : "") + v[k];
  return s;
}

void add_quantity(Table& t, long long group, const std::string& name, const std::vector<double>& v) {
  const SampleSummary s = summarize(v);
  t.add({integer_cell(group), text_cell(name), integer_cell(static_cast<long long>(s.n)),
         number_cell(s.mean), number_cell(s.sd), number_cell(s.se), number_cell(s.min),
         number_cell(s.max)});
}

double bin_centre(const Histogram& h, std::size_t k) {
  return h.logarithmic ? std::sqrt(h.edges[k] * h.edges[k + 1]) : 0.5 * (h.edges[k] + h.edges[k + 1]);
}

/// The fits and histogram of Sigma_hat_xy of one group. A fit that cannot be
/// made (too few or equal values) is a note, not an error: small groups are
/// normal in an ensemble.
void add_sigma_hat_xy(Tables& t, long long group, const std::vector<double>& sigma, int bins) {
  std::vector<double> positive;
  for (double v : sigma)
    if (v > 0.0) positive.push_back(v);
  const auto n = static_cast<long long>(sigma.size());
  const auto excluded = static_cast<long long>(sigma.size() - positive.size());
  const std::string g = "group " + std::to_string(group) + ": ";
  GaussianFit gauss;
  WeibullFit weibull;
  bool have_gauss = false, have_weibull = false;
  try {
    gauss = fit_gaussian(sigma);
    have_gauss = true;
    t.fits.add({integer_cell(group), text_cell("gaussian"), integer_cell(n), integer_cell(0),
                text_cell("mean"), number_cell(gauss.mean), number_cell(gauss.mean_se)});
    t.fits.add({integer_cell(group), text_cell("gaussian"), integer_cell(n), integer_cell(0),
                text_cell("sd"), number_cell(gauss.sd), number_cell(gauss.sd_se)});
  } catch (const ConfigError& e) {
    t.fits.notes.push_back(g + "no Gaussian fit: " + e.what());
  }
  try {
    weibull = fit_weibull(positive);
    have_weibull = true;
    const auto np = static_cast<long long>(positive.size());
    t.fits.add({integer_cell(group), text_cell("weibull"), integer_cell(np), integer_cell(excluded),
                text_cell("lambda"), number_cell(weibull.scale), number_cell(weibull.scale_se)});
    t.fits.add({integer_cell(group), text_cell("weibull"), integer_cell(np), integer_cell(excluded),
                text_cell("k"), number_cell(weibull.shape), number_cell(weibull.shape_se)});
  } catch (const ConfigError& e) {
    t.fits.notes.push_back(g + "no Weibull fit (" + std::to_string(excluded) +
                           " values <= 0 excluded): " + e.what());
  }
  if (sigma.empty()) return;
  const Histogram h = linear_histogram(sigma, bins);
  const double positive_fraction = static_cast<double>(positive.size()) / static_cast<double>(sigma.size());
  for (std::size_t k = 0; k < h.bins(); ++k) {
    const double x = bin_centre(h, k);
    t.sigma_histogram.add({integer_cell(group), number_cell(h.edges[k]), number_cell(h.edges[k + 1]),
                           integer_cell(static_cast<long long>(h.counts[k])), number_cell(h.density(k)),
                           number_cell(have_gauss ? gauss.pdf(x) : nan),
                           number_cell(have_weibull ? positive_fraction * weibull.pdf(x) : nan)});
  }
}

void add_mobility(Tables& t, long long group, const Samples& s, int per_decade) {
  const Histogram h = log_histogram_decades(s.sticking_mobility, per_decade);
  std::size_t zero = 0;
  double sum = 0.0;
  for (double v : s.sticking_mobility) {
    zero += v <= 0.0;
    sum += v;
  }
  const auto sticking = s.sticking_mobility.size();
  t.mobility.add({integer_cell(group), integer_cell(static_cast<long long>(s.contacts)),
                  integer_cell(static_cast<long long>(s.sliding)),
                  number_cell(s.contacts ? static_cast<double>(s.sliding) / static_cast<double>(s.contacts) : nan),
                  integer_cell(static_cast<long long>(sticking)), integer_cell(static_cast<long long>(zero)),
                  number_cell(sticking ? sum / static_cast<double>(sticking) : nan)});
  if (sticking == 0) return;
  for (std::size_t k = 0; k < h.bins(); ++k)
    t.mobility_histogram.add({integer_cell(group), number_cell(h.edges[k]), number_cell(h.edges[k + 1]),
                              integer_cell(static_cast<long long>(h.counts[k])), number_cell(h.density(k))});
}

void add_notes(Tables& t, const AnalyzeArgs& a) {
  t.groups.notes.push_back(
      "phi_t: the shear target (phi_J-D: --phi-t-offset D below each seed's own compression "
      "phi_J); - for the other protocols");
  t.groups.notes.push_back(
      "method: the files' integrator and each run parameter off the default of jamode "
      "--protocol P (a key a file lacks counts as the default); files of two methods are not "
      "pooled");
  t.quantities.notes.push_back("over the packings with status " + joined(a.statuses, " or ") +
                               " (--status); 'included' in the groups table");
  t.quantities.notes.push_back(
      "phi_J, gamma_J: the protocol's values (a record without them: its phi, gamma); z, P, "
      "Sigma_hat_xy measured (SPEC 7; sd: 1/(n-1); se = sd/sqrt(n))");
  t.quantities.notes.push_back(
      "z_resolved: z over the contacts with f_n > " + short_number(a.resolution) +
      " <f_n> (--resolution; the network compare and certification use), rattlers "
      "removed again");
  t.fits.notes.push_back(
      "Gaussian over every included packing; Weibull over Sigma_hat_xy > 0 only ('excluded': "
      "values <= 0 left out); sd is the maximum-likelihood (1/n) one; se from the inverse "
      "Fisher information (asymptotic)");
  t.sigma_histogram.notes.push_back(
      std::to_string(a.bins) + " bins on [min, max] (--bins); density = count/(n width); the fitted "
      "densities at the bin centre, the Weibull one times the fraction of positive values");
  t.mobility.notes.push_back(
      "sliding contacts (on the Coulomb cone, mobility 1) are counted apart and not binned; "
      "sticking_zero: sticking contacts with mobility 0 (xi = 0), below the log bins");
  t.mobility_histogram.notes.push_back(std::to_string(a.per_decade) +
                                       " bins per decade (--per-decade); density = count/(sticking width)");
}

void validate(const AnalyzeArgs& a) {
  if (a.bins < 1) throw ConfigError("--bins must be >= 1 (got " + std::to_string(a.bins) + ")");
  if (a.per_decade < 1)
    throw ConfigError("--per-decade must be >= 1 (got " + std::to_string(a.per_decade) + ")");
  if (!(a.resolution >= 0.0 && a.resolution < 1.0))
    throw ConfigError("--resolution must lie in [0, 1) (got " + short_number(a.resolution) + ")");
}

void run_analyze(const AnalyzeArgs& a, std::ostream& out) {
  validate(a);
  // Every file is read and checked before any output.
  std::vector<InputFile> inputs;
  for (const auto& f : a.files) {
    FileHeader header = read_header(f);
    std::string method = method_of(header);
    inputs.push_back({f, std::move(header), read_nonempty(f), std::move(method)});
  }
  const std::set<std::string> wanted(a.statuses.begin(), a.statuses.end());
  std::map<GroupKey, Group> groups;
  for (const InputFile& in : inputs)
    for (const PackingRecord& r : in.records) {
      const GroupKey key = key_of(r, in);
      Group& g = groups[key];
      g.key = key;
      g.files.insert(in.path);
      ++g.by_status[r.status];
      if (wanted.count(r.status)) g.included.push_back(&r);
    }

  Tables t;
  add_notes(t, a);
  long long index = 0;
  for (const auto& [key, g] : groups) {
    ++index;
    long long packings = 0;
    for (const auto& [status, count] : g.by_status) packings += count;
    t.groups.add({integer_cell(index), text_cell(key.protocol), integer_cell(static_cast<long long>(key.n_disks)),
                  number_cell(key.mu), text_cell(key.phi_t_label()), text_cell(key.method),
                  integer_cell(packings),
                  integer_cell(static_cast<long long>(g.included.size())),
                  text_cell(joined(std::vector<std::string>(g.files.begin(), g.files.end()), " "))});
    for (const auto& [status, count] : g.by_status)
      t.statuses.add({integer_cell(index), text_cell(status), integer_cell(count)});
    const Samples s = collect(g, a.resolution);
    add_quantity(t.quantities, index, "phi_J", s.phi_J);
    add_quantity(t.quantities, index, "gamma_J", s.gamma_J);
    add_quantity(t.quantities, index, "z", s.z);
    add_quantity(t.quantities, index, "z_resolved", s.z_resolved);
    add_quantity(t.quantities, index, "P", s.pressure);
    add_quantity(t.quantities, index, "Sigma_hat_xy", s.sigma_hat_xy);
    add_sigma_hat_xy(t, index, s.sigma_hat_xy, a.bins);
    add_mobility(t, index, s, a.per_decade);
    if (key.protocol == "shear") {
      const SampleSummary gj = summarize(s.gamma_J);
      t.gamma_vs_phi_t.add({integer_cell(index), integer_cell(static_cast<long long>(key.n_disks)),
                            number_cell(key.mu), text_cell(key.phi_t_label()),
                            text_cell(key.method), number_cell(summarize(s.phi_t).mean), integer_cell(static_cast<long long>(gj.n)),
                            number_cell(gj.mean), number_cell(gj.sd), number_cell(gj.se)});
    }
  }
  t.sigma_histogram.bar_column = 3;
  t.mobility_histogram.bar_column = 3;

  const std::vector<Table> tables = t.all();
  if (!a.csv.empty()) {
    const auto paths = write_csv(a.csv, tables, a.overwrite);
    if (!a.json) out << "wrote " << paths.size() << " tables: " << joined(paths, ", ") << "\n";
  }
  if (a.json)
    print_json(out, tables);
  else if (a.csv.empty())
    print_text(out, tables);
}

}  // namespace

void add_analyze_command(CLI::App& app, Context& ctx) {
  auto a = std::make_shared<AnalyzeArgs>();
  auto* cmd = app.add_subcommand(
      "analyze",
      "Ensemble statistics of protocol runs, grouped by (protocol, N, mu, phi_t, method): packings by "
      "status; mean, sd and standard error of phi_J, gamma_J, z (and z_resolved, over the contacts compare resolves), P, Sigma_hat_xy over the jammed "
      "ones; Sigma_hat_xy histogram with Gaussian and Weibull fits; mobility on log bins; "
      "<gamma_J> against phi_t.");
  cmd->add_option("files", a->files, "jamode HDF5 files")->required();
  // One value per occurrence (or a comma list), so that the file names after
  // it are not taken for statuses.
  cmd->add_option("--status", a->statuses,
                  "statuses included in the statistics (repeat, or a comma-separated list)")
      ->capture_default_str()
      ->expected(1)
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
      ->delimiter(',');
  cmd->add_option("--bins", a->bins, "bins of the Sigma_hat_xy histogram")->capture_default_str();
  cmd->add_option("--per-decade", a->per_decade, "log bins per decade of the mobility histogram")
      ->capture_default_str();
  cmd->add_option("--resolution", a->resolution,
                  "z_resolved leaves out contacts with f_n <= this times <f_n> (as compare)")
      ->capture_default_str();
  cmd->add_option("--csv", a->csv, "write one CSV file per table into this directory");
  cmd->add_flag("--json", a->json, "print JSON for scripts");
  cmd->add_flag("--overwrite", a->overwrite, "replace existing CSV files");
  cmd->callback([a, &ctx] { run_analyze(*a, ctx.out); });
}

}  // namespace jamode::cli
