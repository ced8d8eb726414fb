// jamode compare A B: the packings of two files, pair by pair (SPEC 7; the
// paper's Table 1).
//
// Pairing: by source id when either file has records with a `source_id`
// (protocols A and B write it; a record without one stands for itself, by
// its id), so `compare shear.h5 A.h5` pairs each rejammed packing with its
// source, and two A runs on the same source pair with each other; failing
// that (no source ids, or none in common), by seed.
// Each pair falls into one of the paper's categories: same contact network,
// different network (compare_packings, over the contacts above --resolution
// <f_n>, by default the protocols' own), or unjammed (B's packing is not
// jammed). Pairs whose A packing is not jammed are left out and counted.
// Delta r and Delta Sigma_hat_xy are summarized over the compared pairs.
#include <cmath>
#include <functional>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "commands.hpp"
#include "ensemble_input.hpp"
#include "jamode/analysis/compare.hpp"
#include "jamode/analysis/statistics.hpp"
#include "jamode/core/error.hpp"
#include "jamode/protocols/protocol.hpp"
#include "table.hpp"

namespace jamode::cli {

namespace {

struct CompareArgs {
  std::string file_a, file_b;
  double resolution = JammingOptions{}.network_resolution;
  bool any_status = false;
  int per_decade = 4;
  bool pairs = false;
  std::string csv;
  bool json = false;
  bool overwrite = false;
};

using Pair = std::pair<const PackingRecord*, const PackingRecord*>;

struct Pairing {
  std::string rule;  ///< "source id" or "seed"
  std::vector<Pair> pairs;
};

using KeyOf = std::function<std::string(const PackingRecord&)>;

std::map<std::string, const PackingRecord*> index_by(const std::vector<PackingRecord>& records,
                                                     const KeyOf& key, const std::string& path,
                                                     const std::string& rule) {
  std::map<std::string, const PackingRecord*> index;
  for (const PackingRecord& r : records)
    if (!index.emplace(key(r), &r).second)
      throw InputError("'" + path + "': packings '" + index[key(r)]->id + "' and '" + r.id +
                       "' have the same " + rule + " (" + key(r) + "); cannot pair by it");
  return index;
}

/// Pairs in A's order; unpaired records of either file are left out.
Pairing pair_by(const std::vector<PackingRecord>& a, const std::vector<PackingRecord>& b,
                const CompareArgs& args, const std::string& rule, const KeyOf& key) {
  const auto in_a = index_by(a, key, args.file_a, rule);
  const auto in_b = index_by(b, key, args.file_b, rule);
  Pairing p{rule, {}};
  for (const PackingRecord& r : a) {
    auto it = in_b.find(key(r));
    if (it != in_b.end()) p.pairs.emplace_back(&r, it->second);
  }
  return p;
}

bool has_source_ids(const std::vector<PackingRecord>& records) {
  for (const PackingRecord& r : records)
    if (r.labels.count("source_id")) return true;
  return false;
}

Pairing pair_files(const std::vector<PackingRecord>& a, const std::vector<PackingRecord>& b,
                   const CompareArgs& args) {
  if (has_source_ids(a) || has_source_ids(b)) {
    const KeyOf source = [](const PackingRecord& r) {
      auto it = r.labels.find("source_id");
      return it != r.labels.end() ? it->second : r.id;
    };
    Pairing p = pair_by(a, b, args, "source id", source);
    if (!p.pairs.empty()) return p;
  }
  Pairing p = pair_by(a, b, args, "seed", [](const PackingRecord& r) { return std::to_string(r.seed); });
  if (p.pairs.empty())
    throw InputError("'" + args.file_a + "' and '" + args.file_b +
                     "' do not pair: no packing of one has the source id or the seed of a packing of the "
                     "other (" + std::to_string(a.size()) + " and " + std::to_string(b.size()) +
                     " packings)");
  return p;
}

// ---- categories ----------------------------------------------------------------

struct PairResult {
  Pair pair;
  std::string category;  ///< same_network, different_network, unjammed, a_not_jammed
  bool compared = false;
  PackingComparison comparison;
};

PairResult classify(const Pair& p, const CompareArgs& args) {
  PairResult r{p, {}, false, {}};
  if (!args.any_status && !is_jammed(p.first->status)) {
    r.category = "a_not_jammed";
    return r;
  }
  if (!args.any_status && !is_jammed(p.second->status)) {
    r.category = "unjammed";
    return r;
  }
  try {
    r.comparison = compare_packings(p.first->packing, p.second->packing, ModelParams{}, args.resolution);
  } catch (const ConfigError& e) {
    throw InputError("'" + args.file_a + "' packing '" + p.first->id + "' and '" + args.file_b +
                     "' packing '" + p.second->id + "': " + e.what());
  }
  r.compared = true;
  r.category = r.comparison.same_network ? "same_network" : "different_network";
  return r;
}

// ---- tables --------------------------------------------------------------------

void add_summary(Table& t, const std::string& quantity, const std::string& over,
                 const std::vector<double>& v) {
  const SampleSummary s = summarize(v);
  t.add({text_cell(quantity), text_cell(over), integer_cell(static_cast<long long>(s.n)),
         number_cell(s.mean), number_cell(s.sd), number_cell(s.se), number_cell(s.min),
         number_cell(s.max)});
}

Table histogram_table(const std::string& name, const std::string& title,
                      const std::vector<double>& v, int per_decade) {
  Table t{name, title, {"bin_lo", "bin_hi", "count", "density"}};
  t.bar_column = 2;
  if (v.empty()) return t;
  const Histogram h = log_histogram_decades(v, per_decade);
  for (std::size_t k = 0; k < h.bins(); ++k)
    t.add({number_cell(h.edges[k]), number_cell(h.edges[k + 1]),
           integer_cell(static_cast<long long>(h.counts[k])), number_cell(h.density(k))});
  t.notes.push_back(std::to_string(per_decade) + " bins per decade (--per-decade) over " +
                    std::to_string(v.size()) + " compared pairs; " + std::to_string(h.below) +
                    " equal to 0 fall below the bins");
  return t;
}

std::vector<Table> make_tables(const std::vector<PairResult>& results, const Pairing& pairing,
                               std::size_t n_a, std::size_t n_b, const CompareArgs& args) {
  std::map<std::string, long long> count;
  std::map<std::string, int> unjammed_status;
  for (const auto& r : results) {
    ++count[r.category];
    if (r.category == "unjammed") ++unjammed_status[r.pair.second->status];
  }
  const long long table1_total =
      count["same_network"] + count["different_network"] + count["unjammed"];

  Table table1{"table1", "Table 1: pairs by outcome", {"category", "count", "fraction"}};
  for (const char* c : {"same_network", "different_network", "unjammed"})
    table1.add({text_cell(c), integer_cell(count[c]),
                number_cell(table1_total ? static_cast<double>(count[c]) / static_cast<double>(table1_total)
                                         : std::nan(""))});
  table1.notes.push_back("A = " + args.file_a + " (" + std::to_string(n_a) + " packings), B = " +
                         args.file_b + " (" + std::to_string(n_b) + " packings): " +
                         std::to_string(results.size()) + " pairs by " + pairing.rule + "; " +
                         std::to_string(n_a - results.size()) + " of A and " +
                         std::to_string(n_b - results.size()) + " of B unpaired");
  if (args.any_status) {
    table1.notes.push_back("--any-status: every pair compared whatever its status");
  } else {
    table1.notes.push_back("jammed: status jammed_certified or jammed_uncertified; unjammed: B's packing is not");
    if (count["a_not_jammed"])
      table1.notes.push_back(std::to_string(count["a_not_jammed"]) +
                             " pairs left out: A's packing is not jammed");
    if (!unjammed_status.empty()) {
      std::string s = "unjammed B statuses:";
      for (const auto& [status, n] : unjammed_status) s += " " + std::to_string(n) + " " + status + ";";
      table1.notes.push_back(s);
    }
  }
  std::ostringstream res;
  res << "networks over contacts with f_n > " << args.resolution << " <f_n> (--resolution)";
  table1.notes.push_back(res.str());

  std::map<std::string, std::vector<double>> delta_r, delta_backbone, delta_sigma;
  for (const auto& r : results) {
    if (!r.compared) continue;
    for (const std::string& over : {std::string("all"), r.category}) {
      delta_r[over].push_back(r.comparison.delta_r);
      delta_backbone[over].push_back(r.comparison.delta_r_backbone);
      delta_sigma[over].push_back(r.comparison.delta_sigma_hat_xy);
    }
  }
  Table deltas{"deltas", "Delta r and Delta Sigma_hat_xy over the compared pairs",
               {"quantity", "pairs", "n", "mean", "sd", "se", "min", "max"}};
  for (const char* over : {"all", "same_network", "different_network"}) {
    add_summary(deltas, "delta_r", over, delta_r[over]);
    add_summary(deltas, "delta_r_backbone", over, delta_backbone[over]);
    add_summary(deltas, "delta_sigma_hat_xy", over, delta_sigma[over]);
  }
  deltas.notes.push_back(
      "delta_r: rms displacement over all disks (minimum image); delta_r_backbone: over the "
      "non-rattlers of both; delta_sigma_hat_xy = |Sigma_hat_xy(A) - Sigma_hat_xy(B)|");

  Table pairs{"pairs", "Pairs", {"a_id", "b_id", "a_status", "b_status", "category", "delta_r",
                                 "delta_r_backbone", "delta_sigma_hat_xy", "network_a", "network_b",
                                 "common"}};
  pairs.in_text = args.pairs;
  for (const auto& r : results) {
    const PackingComparison& c = r.comparison;
    const double na = std::nan("");
    pairs.add({text_cell(r.pair.first->id), text_cell(r.pair.second->id),
               text_cell(r.pair.first->status), text_cell(r.pair.second->status),
               text_cell(r.category), number_cell(r.compared ? c.delta_r : na),
               number_cell(r.compared ? c.delta_r_backbone : na),
               number_cell(r.compared ? c.delta_sigma_hat_xy : na),
               integer_cell(r.compared ? c.network_a : -1), integer_cell(r.compared ? c.network_b : -1),
               integer_cell(r.compared ? c.common : -1)});
  }
  pairs.notes.push_back("network_a, network_b, common: contacts among non-rattlers (-1: not compared)");

  return {table1, deltas,
          histogram_table("delta_r_histogram", "Delta r: log-binned histogram", delta_r["all"],
                          args.per_decade),
          histogram_table("delta_sigma_hat_xy_histogram", "Delta Sigma_hat_xy: log-binned histogram",
                          delta_sigma["all"], args.per_decade),
          pairs};
}

void run_compare(const CompareArgs& args, std::ostream& out) {
  if (!(args.resolution >= 0.0 && args.resolution < 1.0))
    throw ConfigError("--resolution must lie in [0, 1) (got " + exact(args.resolution) + ")");
  if (args.per_decade < 1)
    throw ConfigError("--per-decade must be >= 1 (got " + std::to_string(args.per_decade) + ")");
  const std::vector<PackingRecord> a = read_nonempty(args.file_a);
  const std::vector<PackingRecord> b = read_nonempty(args.file_b);
  const Pairing pairing = pair_files(a, b, args);
  std::vector<PairResult> results;
  for (const Pair& p : pairing.pairs) results.push_back(classify(p, args));
  const std::vector<Table> tables = make_tables(results, pairing, a.size(), b.size(), args);
  if (!args.csv.empty()) {
    const auto paths = write_csv(args.csv, tables, args.overwrite);
    if (!args.json) {
      out << "wrote " << paths.size() << " tables:";
      for (const auto& p : paths) out << " " << p;
      out << "\n";
    }
  }
  if (args.json)
    print_json(out, tables);
  else if (args.csv.empty())
    print_text(out, tables);
}

}  // namespace

void add_compare_command(CLI::App& app, Context& ctx) {
  auto a = std::make_shared<CompareArgs>();
  auto* cmd = app.add_subcommand(
      "compare",
      "Compare the packings of two files pair by pair (by source id, else by seed): the paper's "
      "Table 1 (same contact network, different network, unjammed) and the distributions of "
      "Delta r and Delta Sigma_hat_xy.");
  cmd->add_option("A", a->file_a, "jamode HDF5 file (the reference, e.g. a shear run)")->required();
  cmd->add_option("B", a->file_b, "jamode HDF5 file (e.g. protocol A on it)")->required();
  cmd->add_option("--resolution", a->resolution,
                  "networks leave out contacts with f_n <= this times <f_n> (compare.hpp)")
      ->capture_default_str();
  cmd->add_flag("--any-status", a->any_status,
                "compare every pair whatever its status (files not made by a protocol)");
  cmd->add_option("--per-decade", a->per_decade, "log bins per decade of the histograms")
      ->capture_default_str();
  cmd->add_flag("--pairs", a->pairs, "also print the table of every pair");
  cmd->add_option("--csv", a->csv, "write one CSV file per table into this directory");
  cmd->add_flag("--json", a->json, "print JSON for scripts");
  cmd->add_flag("--overwrite", a->overwrite, "replace existing CSV files");
  cmd->callback([a, &ctx] { run_compare(*a, ctx.out); });
}

}  // namespace jamode::cli
