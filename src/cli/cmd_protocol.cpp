// jamode --protocol compress|shear|A|B: the main job (SPEC 6).
//
// One record per packing in an HDF5 file (docs/FORMAT.md), flushed when the
// packing finishes; rerunning the same command resumes, skipping the packings
// already in the file. Packings are independent (a seed each, or a source
// packing each) and run on --jobs threads with the same results as one.
// Under jamode-mpi (Context::distributor) they are spread over MPI ranks:
// rank 0 alone reads the input, checks and writes the output and hands out
// tasks; every rank computes them on --jobs threads and sends rank 0 the
// record, which it writes as it arrives (protocols/ensemble.hpp).
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cctype>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <iomanip>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "checkpoint_file.hpp"
#include "commands.hpp"
#include "jamode/analysis/measurements.hpp"
#include "jamode/core/error.hpp"
#include "jamode/io/atomic_file.hpp"
#include "jamode/io/packing_file.hpp"
#include "jamode/io/record_bytes.hpp"
#include "jamode/packing/generate.hpp"
#include "jamode/protocols/compression.hpp"
#include "jamode/protocols/ensemble.hpp"
#include "jamode/protocols/rejam.hpp"
#include "jamode/protocols/shear.hpp"
#include "jamode/system/disk_system.hpp"

namespace jamode::cli {

namespace {

/// The shear target when neither --phi-t nor --phi-t-offset is given: this far
/// below each seed's own compression phi_J (one of paper_figures' offsets).
constexpr double kDefaultPhiTOffset = 0.002;

struct ProtocolArgs {
  std::string protocol;
  int n_disks = 16;
  double mu = 0.1;
  std::uint64_t seed = 1;
  int count = 1;
  CompressionOptions compression;
  // Neither given: phi_t_offset = kDefaultPhiTOffset below the seed's own
  // compression phi_J (resolve_shear_target), a target below jamming for
  // every seed, so the default scene shear-jams.
  double phi_t = std::numeric_limits<double>::quiet_NaN();
  double phi_t_offset = std::numeric_limits<double>::quiet_NaN();
  bool phi_t_given = false;  ///< --phi-t was on the command line
  double dgamma = 1e-4;
  double gamma_max = 1.0;
  ProtocolBOptions b;
  JammingOptions jamming;
  bool no_certify = false;
  // The default backend is erk-bdf: ERK through the eventful relaxations of
  // unjammed trials, BDF once the flow slows near a jammed endpoint, where
  // explicit RK floors its force residual above the strict rule
  // (integrate/hybrid_integrator.hpp, docs/ENGINE.md).
  BackendOptions backend;
  double atol = ArkodeOptions{}.atol;
  double rtol = ArkodeOptions{}.rtol;
  double dt = 0.0;  ///< 0: each fixed-step backend's own default
  bool compensated_drift = false;
  std::string newton_matrix = "condensed";
  ModelParams model;
  MinimizerOptions minimizer;
  std::string stop = "strict";
  std::string input;
  std::string phi_J_from;  ///< shear: each seed's compression phi_J from this file
  bool phi_J_only = false;  ///< shear: only the seeds phi_J_from has a compression of
  std::string out;
  bool overwrite = false;
  int jobs = 1;
  bool quiet = false;
  double checkpoint_every = 60.0;  ///< seconds between a packing's checkpoints
  bool no_checkpoints = false;
  /// Seconds after which a packing steps aside for those not yet started (0: never).
  double defer_after = 1800.0;
};

// ---- interruption: a killed run keeps every finished packing -------------
//
// SIGINT and SIGTERM end the process at once unless a record is being
// written; then they end it right after that write (the file is flushed
// after every record, so what is on disk is a complete file).
std::atomic<bool> g_writing{false};
std::atomic<int> g_signal{0};

extern "C" void on_signal(int sig) {
  if (!g_writing.load()) _exit(128 + sig);
  g_signal.store(sig);
}

struct SignalGuard {
  using Handler = void (*)(int);
  Handler old_int, old_term;
  SignalGuard() {
    old_int = std::signal(SIGINT, on_signal);
    old_term = std::signal(SIGTERM, on_signal);
  }
  ~SignalGuard() {
    std::signal(SIGINT, old_int);
    std::signal(SIGTERM, old_term);
  }
};

// ---- options ---------------------------------------------------------------

/// The shear run's options (--phi-t-offset, when given, replaces --phi-t).
ShearOptions shear_options(const ProtocolArgs& a) {
  ShearOptions s;
  s.compression = a.compression;
  s.phi_t = std::isnan(a.phi_t_offset) ? a.phi_t : ShearOptions::nan;
  s.phi_t_offset = a.phi_t_offset;
  s.dgamma = a.dgamma;
  s.gamma_max = a.gamma_max;
  return s;
}

/// The neighbour search needs a box side above twice its cutoff (the largest
/// diameter plus the skin) for a unique minimum image. Compression and the
/// shear protocol's preparation may go up to phi_max, so a box too small there
/// is refused before any packing is run, with the smallest N that works.
void check_box_fits(const CompressionOptions& c) {
  const double cutoff = std::max(1.0, c.start.size_ratio) + DiskSystemOptions{}.skin;
  auto fits = [&](int n) {
    GenerateOptions g = c.start;
    g.n_disks = n;
    return box_side(g, c.phi_max) > 2.0 * cutoff;
  };
  if (fits(c.start.n_disks)) return;
  int n_min = c.start.n_disks;
  while (!fits(n_min)) n_min += 2;
  std::ostringstream msg;
  msg << "--N " << c.start.n_disks << " is too small: at --phi-max " << c.phi_max
      << " the box side would be " << box_side(c.start, c.phi_max)
      << ", not above twice the neighbour cutoff " << cutoff
      << " (the minimum image would not be unique); use --N " << n_min
      << " or more, or a lower --phi-max";
  throw ConfigError(msg.str());
}

void validate(ProtocolArgs& a) {
  const std::set<std::string> known = {"compress", "shear", "A", "B"};
  if (!known.count(a.protocol))
    throw ConfigError("--protocol must be compress, shear, A or B (got " + a.protocol + ")");
  if (a.count < 1) throw ConfigError("--count must be >= 1 (got " + std::to_string(a.count) + ")");
  if (a.jobs < 1) throw ConfigError("--jobs must be >= 1 (got " + std::to_string(a.jobs) + ")");
  if (!(a.mu >= 0 && std::isfinite(a.mu)))
    throw ConfigError("--mu must be finite and >= 0 (got " + exact(a.mu) + ")");
  if (a.stop != "strict" && a.stop != "paper")
    throw ConfigError("--stop must be strict or paper (got " + a.stop + ")");
  a.minimizer.rule = a.stop == "paper" ? StopRule::paper : StopRule::strict;
  auto named = [](const char* option, const auto& check) {
    try {
      check();
    } catch (const ConfigError& e) {
      throw ConfigError(std::string(option) + ": " + e.what());
    }
  };
  named("--force-tol/--kinetic-tol/--energy-floor/--max-steps/--max-wall",
        [&] { a.minimizer.validate(); });
  a.backend.set_tolerances(a.atol, a.rtol);
  a.backend.set_sundials_roots(a.backend.arkode.sundials_roots);
  a.backend.set_newton_matrix(a.newton_matrix);
  if (a.dt != 0.0) a.backend.set_time_step(a.dt);
  a.backend.set_compensated_drift(a.compensated_drift);
  named("--integrator/--atol/--rtol/--dt/--switch-window/--switch-decay/--stiff-window/--stiff-fraction/--return-window/--return-events", [&] { a.backend.validate(); });
  if (!(a.model.mass > 0 && std::isfinite(a.model.mass)))
    throw ConfigError("--mass must be > 0 (got " + exact(a.model.mass) + ")");
  a.jamming.certify = !a.no_certify;
  named("--u-tol", [&] { a.jamming.validate(); });
  const bool from_file = a.protocol == "A" || a.protocol == "B";
  if (from_file && a.input.empty())
    throw ConfigError("--protocol " + a.protocol + " needs --input, a file of " +
                      (a.protocol == "A" ? "shear" : "compression") + "-jammed packings");
  if (!from_file && !a.input.empty())
    throw ConfigError("--input is for protocols A and B only");
  if (!a.phi_J_from.empty() && a.protocol != "shear")
    throw ConfigError("--phi-J-from is for --protocol shear (with --phi-t-offset, the default)");
  if (a.phi_J_only && a.phi_J_from.empty())
    throw ConfigError("--phi-J-only needs --phi-J-from, the compress file whose seeds it runs");
  if (from_file && a.jamming.regrow_step)
    throw ConfigError("--regrow-step is for --protocol compress and shear (A and B take no "
                      "bisection steps to regrow)");
  a.compression.start.n_disks = a.n_disks;
  a.compression.start.mu = a.mu;
  a.compression.start.seed = a.seed;
  named("--N/--mu/--phi0/--dphi/--phi-max", [&] { a.compression.validate(); });
  if (!from_file) check_box_fits(a.compression);
  if (a.protocol == "shear") {
    if (!a.phi_t_given && std::isnan(a.phi_t_offset)) a.phi_t_offset = kDefaultPhiTOffset;
    if (!a.phi_J_from.empty() && std::isnan(a.phi_t_offset))
      throw ConfigError("--phi-J-from gives each seed's phi_J for --phi-t-offset, not for an "
                        "absolute --phi-t");
    named("--phi-t/--phi-t-offset/--dgamma/--gamma-max", [&] { shear_options(a).validate(); });
  }
  if (a.protocol == "B") named("--delta-gamma/--B-max-strain", [&] { a.b.validate(); });
  if (a.out.empty()) a.out = "jamode-" + a.protocol + ".h5";
  if (!(a.checkpoint_every >= 0 && std::isfinite(a.checkpoint_every)))
    throw ConfigError("--checkpoint-every must be a finite number of seconds >= 0 (got " +
                      exact(a.checkpoint_every) + ")");
  if (!(a.defer_after >= 0 && std::isfinite(a.defer_after)))
    throw ConfigError("--defer-after must be a finite number of seconds >= 0 (got " +
                      exact(a.defer_after) + ")");
}

/// The parameters that define the run: a file made with other values cannot
/// be resumed by this command.
std::map<std::string, std::string> run_parameters(const ProtocolArgs& a) {
  std::map<std::string, std::string> p;
  p["protocol"] = a.protocol;
  p["integrator"] = a.backend.name;
  p["atol"] = exact(a.atol);
  p["rtol"] = exact(a.rtol);
  p["table"] = a.backend.arkode.table;
  p["implicit_table"] = a.backend.arkode.implicit_table;
  p["max_order"] = std::to_string(a.backend.cvode.max_order);
  p["newton_matrix"] = a.newton_matrix;
  p["event_location"] = a.backend.arkode.sundials_roots ? "sundials" : "jamode";
  p["switch_window"] = std::to_string(a.backend.hybrid.window);
  p["switch_decay"] = exact(a.backend.hybrid.decay);
  p["stiff_window"] = std::to_string(a.backend.hybrid.stiff_window);
  p["stiff_fraction"] = exact(a.backend.hybrid.stiff_fraction);
  p["return_window"] = std::to_string(a.backend.hybrid.return_window);
  p["return_events"] = std::to_string(a.backend.hybrid.return_events);
  p["verlet_dt"] = exact(a.backend.verlet.dt);
  // Only when set, so that files made before the option existed resume.
  if (a.compensated_drift) p["drift"] = "compensated";
  p["euler_dt"] = exact(a.backend.euler.dt);
  p["mass"] = exact(a.model.mass);
  p["stop"] = a.stop;
  p["force_tol"] = exact(a.minimizer.force_tol);
  p["kinetic_tol"] = exact(a.minimizer.kinetic_tol);
  p["energy_floor"] = exact(a.minimizer.energy_floor);
  p["max_steps"] = std::to_string(a.minimizer.max_steps);
  p["max_wall"] = exact(a.minimizer.max_wall_seconds);
  p["u_tol"] = exact(a.jamming.u_tol);
  p["certify"] = a.jamming.certify ? "yes" : "no";
  // Only when set, so that files made before the option existed resume.
  if (a.jamming.regrow_step) p["step_rule"] = "regrow";
  if (a.protocol == "A" || a.protocol == "B") {
    p["input"] = a.input;
    if (a.protocol == "B") {
      p["delta_gamma"] = exact(a.b.delta_gamma);
      p["B_max_strain"] = exact(a.b.max_strain);
      if (a.b.reset_nascent_only) p["B_reset"] = "nascent";
      if (a.b.keep_stretches) p["B_reset"] = "none";
    }
  } else {
    p["N"] = std::to_string(a.n_disks);
    p["mu"] = exact(a.mu);
    p["phi0"] = exact(a.compression.start.phi);
    p["dphi"] = exact(a.compression.dphi);
    p["phi_max"] = exact(a.compression.phi_max);
    if (a.protocol == "shear") {
      if (std::isnan(a.phi_t_offset))
        p["phi_t"] = exact(a.phi_t);
      else
        p["phi_t_offset"] = exact(a.phi_t_offset);
      p["dgamma"] = exact(a.dgamma);
      p["gamma_max"] = exact(a.gamma_max);
    }
  }
  return p;
}

/// The first parameter, over the keys of both maps but `skip`, whose values
/// differ (a key one map lacks reads "(absent)"): {key, in a, in b}.
std::optional<std::array<std::string, 3>> first_difference(
    const std::map<std::string, std::string>& a, const std::map<std::string, std::string>& b,
    const std::set<std::string>& skip = {}) {
  std::set<std::string> keys;
  for (const auto& [key, value] : a) keys.insert(key);
  for (const auto& [key, value] : b) keys.insert(key);
  auto value_in = [](const std::map<std::string, std::string>& p, const std::string& key) {
    auto it = p.find(key);
    return it == p.end() ? std::string("(absent)") : it->second;
  };
  for (const std::string& key : keys) {
    if (skip.count(key)) continue;
    std::string in_a = value_in(a, key), in_b = value_in(b, key);
    if (in_a != in_b) return std::array<std::string, 3>{key, in_a, in_b};
  }
  return std::nullopt;
}

/// Seed k of an ensemble is seed + k; its record id is the seed, 6 digits.
std::string seed_id(std::uint64_t seed) {
  std::ostringstream s;
  s << std::setw(6) << std::setfill('0') << seed;
  return s.str();
}

// ---- records ---------------------------------------------------------------

PackingRecord to_record(const ProtocolResult& r, const std::string& id, std::uint64_t seed,
                        const std::string& integrator) {
  PackingRecord rec;
  rec.id = id;
  rec.seed = seed;
  rec.packing = r.packing;
  rec.protocol = r.protocol;
  rec.status = to_string(r.status);
  rec.labels["reason"] = r.reason;
  rec.labels["stop_rule"] = to_string(r.rule);
  rec.labels["integrator"] = integrator;
  if (integrator == "fire")
    rec.labels["fast_mode"] =
        "fire: finds a mechanically stable state, not the one the protocol's dynamics reaches";
  rec.scalars["phi_J"] = r.phi_J;
  rec.scalars["gamma_J"] = r.gamma_J;
  rec.scalars["phi_t"] = r.phi_t;
  rec.scalars["phi_J_compression"] = r.phi_J_compression;
  rec.scalars["minimizations"] = static_cast<double>(r.counts.minimizations);
  rec.scalars["bisection_halvings"] = static_cast<double>(r.counts.halvings);
  rec.scalars["accepted_steps"] = static_cast<double>(r.counts.accepted_steps);
  record_solver_stats(rec, r.stats);
  rec.scalars["wall_seconds"] = r.wall_seconds;
  const Certification& c = r.certification;
  rec.scalars["certification_done"] = c.done ? 1.0 : 0.0;
  if (c.done) {
    rec.scalars["certified"] = c.certified ? 1.0 : 0.0;
    rec.scalars["certification_U_per_N"] = c.energy_per_disk;
    rec.scalars["certification_energy_ratio"] = c.energy_ratio;
    rec.scalars["certification_same_network"] = c.same_network ? 1.0 : 0.0;
    rec.labels["certification_reason"] = c.reason;
  }
  if (r.has_comparison) {
    rec.scalars["same_network"] = r.comparison.same_network ? 1.0 : 0.0;
    rec.scalars["delta_r"] = r.comparison.delta_r;
    rec.scalars["delta_sigma_hat_xy"] = r.comparison.delta_sigma_hat_xy;
  }
  if (!std::isnan(r.delta)) rec.scalars[r.protocol == "A" ? "delta_phi" : "delta_gamma"] = r.delta;
  return rec;
}

bool is_jammed_status(const std::string& status) {
  return status == "jammed_certified" || status == "jammed_uncertified" ||
         status == "jammed_before_phi_t" ||
         status == "false_jam";
}

// ---- progress --------------------------------------------------------------

class Progress {
 public:
  Progress(std::ostream& err, bool enabled, std::size_t total)
      : err_(err), enabled_(enabled), total_(total), start_(Clock::now()) {}
  void update(std::size_t done, std::size_t jammed) {
    if (!enabled_) return;
    const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
    const double rate = done > 0 ? static_cast<double>(done) / elapsed : 0.0;  // packings per second
    err_ << "\r" << done << "/" << total_ << " done, " << jammed << " jammed";
    if (rate > 0) {
      err_ << ", " << std::setprecision(3) << rate * 60.0 << " per min, ~"
           << std::setprecision(3) << static_cast<double>(total_ - done) / rate << " s left";
    }
    err_ << "   " << std::flush;
  }
  void finish() {
    if (enabled_) err_ << "\n";
  }

 private:
  using Clock = std::chrono::steady_clock;
  std::ostream& err_;
  bool enabled_;
  std::size_t total_;
  Clock::time_point start_;
};

// ---- the run ---------------------------------------------------------------

struct Task {
  std::string id;
  std::uint64_t seed = 0;
  const PackingRecord* source = nullptr;  // A and B
};

// ---- checkpoints: a packing in progress survives a kill ------------------
//
// A compress or shear packing in progress writes its last accepted state
// (protocols/checkpoint.hpp) every --checkpoint-every seconds to
// <out>.checkpoints/<id>.ckpt, atomically (a kill mid-write leaves the last
// one whole). Rerunning the command goes on from there, to the same bits as
// a run never stopped. The file goes once the packing's record is written,
// the folder once the run is complete. A checkpoint carries the run's
// parameters, the packing's id and seed (checkpoint_file.hpp): one of
// another run is not used.

std::string checkpoint_dir(const std::string& out) { return out + ".checkpoints"; }

std::string checkpoint_path(const std::string& out, const std::string& id) {
  return checkpoint_dir(out) + "/" + id + ".ckpt";
}

class FileCheckpointer : public Checkpointer {
 public:
  using Say = std::function<void(const std::string&)>;
  /// `say` prints a line for the user (unless --quiet), `warn` one on stderr.
  /// With `may_defer` (run_deferrable_tasks), a packing that has run for
  /// `defer_after` seconds (> 0) of wall time, counting the runs it was
  /// resumed from, saves a checkpoint and steps aside (throws TaskDeferred
  /// from save()) when may_defer() allows: it goes on from there after the
  /// packings not yet started.
  FileCheckpointer(std::string path, const Task& task,
                   const std::map<std::string, std::string>& parameters, double every, Say say,
                   Say warn, const MayDefer* may_defer = nullptr, double defer_after = 0.0)
      : path_(std::move(path)), task_(task), parameters_(parameters), every_(every),
        say_(std::move(say)), warn_(std::move(warn)), may_defer_(may_defer),
        defer_after_(defer_after) {}

  std::optional<ProtocolCheckpoint> resume() override {
    std::error_code ec;
    if (!std::filesystem::exists(path_, ec)) return std::nullopt;
    std::string why;
    try {
      CheckpointFile file = read_checkpoint_file(path_);
      if (file.id != task_.id || file.seed != task_.seed) {
        why = "it is packing " + file.id + "'s";
      } else if (file.parameters != parameters_) {
        why = "it is of a run with other parameters";
      } else {
        const ProtocolCheckpoint& c = file.checkpoint;
        std::ostringstream note;
        note << "packing " << task_.id << ": resuming from its checkpoint (stage " << c.stage
             << ", control " << std::setprecision(10) << c.run.control << ", "
             << c.counts_before.minimizations + c.run.counts.trials << " minimizations and "
             << std::setprecision(4) << c.wall_seconds << " s done)";
        say_(note.str());
        wall_before_ = c.wall_seconds;
        return std::move(file.checkpoint);
      }
    } catch (const InputError& e) {
      why = e.what();
    }
    say_("packing " + task_.id + ": its checkpoint " + path_ + " is not used (" + why +
         "); the packing starts afresh");
    std::filesystem::remove(path_, ec);
    return std::nullopt;
  }

  bool due() override {
    return !failed_ && (std::chrono::duration<double>(Clock::now() - last_).count() >= every_ ||
                        wants_to_step_aside());
  }

  void save(const ProtocolCheckpoint& c) override {
    const std::string bytes = checkpoint_file_bytes({task_.id, task_.seed, parameters_, c});
    try {
      std::error_code ec;
      const std::filesystem::path dir = std::filesystem::path(path_).parent_path();
      std::filesystem::create_directories(dir, ec);
      if (ec) throw OutputError("cannot make the folder '" + dir.string() + "': " + ec.message());
      write_file_atomically(path_, [&](std::ostream& out) { out.write(bytes.data(), bytes.size()); });
    } catch (const OutputError& e) {
      // The packing goes on without checkpoints; only its progress is at risk.
      failed_ = true;
      warn_("packing " + task_.id + ": checkpoints stopped (" + e.what() + ")");
    }
    last_ = Clock::now();
    if (!failed_ && wants_to_step_aside()) {
      std::ostringstream note;
      note << "packing " << task_.id << ": steps aside after " << std::setprecision(4)
           << c.wall_seconds << " s (--defer-after), to go on from its checkpoint once the "
           << "packings not yet started have started";
      say_(note.str());
      throw TaskDeferred{};
    }
  }

 private:
  using Clock = std::chrono::steady_clock;
  std::string path_;
  Task task_;
  const std::map<std::string, std::string>& parameters_;
  double every_;
  Say say_, warn_;
  bool wants_to_step_aside() const {
    return may_defer_ && defer_after_ > 0.0 &&
           wall_before_ + std::chrono::duration<double>(Clock::now() - started_).count() >=
               defer_after_ &&
           (*may_defer_)();
  }

  const MayDefer* may_defer_;
  double defer_after_;
  Clock::time_point started_ = Clock::now();
  double wall_before_ = 0.0;  ///< of the runs resumed from
  Clock::time_point last_ = Clock::now();
  bool failed_ = false;
};

/// Mean of the finite values (NaN if none).
struct Mean {
  double sum = 0;
  int n = 0;
  void add(double v) {
    if (std::isfinite(v)) {
      sum += v;
      ++n;
    }
  }
  double value() const { return n ? sum / n : std::numeric_limits<double>::quiet_NaN(); }
};

/// The kind of a failure, from its recorded reason: the text before the
/// first ':' (the minimizer's status, "wall_cap", "solver_error", ..., or the
/// protocol phase, "shear unjamming"), else the reason with its numbers
/// replaced by '#', so that failures of one kind count together.
std::string failure_kind(const std::string& reason) {
  if (reason.empty()) return "(no reason recorded)";
  const std::size_t colon = reason.find(':');
  if (colon != std::string::npos && colon > 0 && colon <= 40) return reason.substr(0, colon);
  std::string kind;
  bool in_number = false;
  for (std::size_t k = 0; k < reason.size() && kind.size() < 60; ++k) {
    const char c = reason[k];
    const bool digit = std::isdigit(static_cast<unsigned char>(c)) != 0;
    const bool number_part = digit || (in_number && (c == '.' || c == 'e' || c == '-' || c == '+'));
    if (number_part) {
      if (!in_number) kind += '#';
      in_number = true;
    } else {
      in_number = false;
      kind += c;
    }
  }
  return kind;
}

/// Prints counts by status (failures also by kind of reason) and the means
/// over the jammed packings of the whole file (resumed packings included).
void print_summary(const std::string& path, const ModelParams& model, std::ostream& out) {
  const std::vector<PackingRecord> records = read_packings(path);
  std::map<std::string, int> by_status;
  Mean phi_j, z, sxy, gamma_j, same, dr, dsxy;
  int jammed = 0;
  for (const PackingRecord& r : records) {
    ++by_status[r.status];
    auto scalar = [&](const char* name) {
      auto it = r.scalars.find(name);
      return it == r.scalars.end() ? std::numeric_limits<double>::quiet_NaN() : it->second;
    };
    if (r.status != "jammed_certified" && r.status != "jammed_uncertified") continue;
    // A and B: the comparison counts over the rejammed packings only, as
    // the paper's Table 1 (and `jamode compare`) count the unjammed apart.
    same.add(scalar("same_network"));
    dr.add(scalar("delta_r"));
    dsxy.add(scalar("delta_sigma_hat_xy"));
    ++jammed;
    const Measurements m = measure(r.packing, model);
    phi_j.add(scalar("phi_J"));
    gamma_j.add(scalar("gamma_J"));
    z.add(m.z);
    sxy.add(m.sigma_hat_xy);
  }
  out << path << ": " << records.size() << " packings:";
  for (const auto& [status, n] : by_status) out << " " << n << " " << status << ";";
  out << "\n";
  std::map<std::string, int> failed_by_reason;
  for (const PackingRecord& r : records)
    if (r.status == "failed") {
      auto it = r.labels.find("reason");
      ++failed_by_reason[failure_kind(it == r.labels.end() ? std::string() : it->second)];
    }
  if (!failed_by_reason.empty()) {
    out << "failed by reason:";
    for (const auto& [kind, n] : failed_by_reason) out << " " << n << " " << kind << ";";
    out << "\n";
  }
  out << std::setprecision(6) << "jammed: " << jammed << "/" << records.size()
      << " (fraction " << (records.empty() ? 0.0 : double(jammed) / static_cast<double>(records.size())) << ")";
  if (jammed)
    out << "; means over them: phi_J " << phi_j.value() << ", gamma_J " << gamma_j.value()
        << ", z " << z.value() << ", Sigma_hat_xy " << sxy.value();
  out << "\n";
  if (same.n)
    out << "rejammed versus the source: same contact network " << same.sum << "/" << same.n
        << ", mean Delta r " << dr.value() << ", mean Delta Sigma_hat_xy " << dsxy.value()
        << "\n";
}

/// What the writer needs of a finished packing besides its Task: the record
/// (to_record, made where the packing was computed) and the U/N printed on its
/// line. This is what crosses between processes under MPI.
struct Finished {
  PackingRecord record;
  double energy_per_disk = 0.0;
};

// ---- bytes of tasks and results (jamode-mpi; io/record_bytes.hpp) ----------

std::string task_bytes(const Task& t) {
  ByteWriter w;
  w.str(t.id);
  w.u64(t.seed);
  w.u8(t.source ? 1 : 0);
  if (t.source) w.record(*t.source);
  return w.take();
}

/// A Task read back, owning its source record.
struct ReceivedTask {
  Task task;
  PackingRecord source;
  explicit ReceivedTask(const std::string& bytes) {
    ByteReader in(bytes);
    task.id = in.str();
    task.seed = in.u64();
    if (in.u8()) {
      source = in.record();
      task.source = &source;
    }
    in.expect_end();
  }
  ReceivedTask(const ReceivedTask&) = delete;
  ReceivedTask& operator=(const ReceivedTask&) = delete;
};

std::string finished_bytes(const Finished& f) {
  ByteWriter w;
  w.record(f.record);
  w.f64(f.energy_per_disk);
  return w.take();
}

Finished finished_from_bytes(const std::string& bytes) {
  ByteReader in(bytes);
  Finished f;
  f.record = in.record();
  f.energy_per_disk = in.f64();
  in.expect_end();
  return f;
}

/// Clears the checkpoint folder of `out` of what no rerun needs: the
/// checkpoints of packings already written and the temporaries of writes a
/// kill interrupted.
void clean_checkpoint_dir(const std::string& out, const std::set<std::string>& done_ids) {
  namespace fs = std::filesystem;
  const fs::path dir = checkpoint_dir(out);
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return;
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    const bool partial = name.find(".partial-") != std::string::npos;
    const bool done = e.path().extension() == ".ckpt" && done_ids.count(e.path().stem().string());
    if (partial || done) fs::remove(e.path(), ec);
  }
}

void run_protocol(ProtocolArgs& a, Context& ctx) {
  validate(a);
  const Relaxer relaxer = Relaxer::for_backend(a.backend, a.minimizer, a.model);
  const ShearOptions shear = shear_options(a);

  const std::map<std::string, std::string> parameters = run_parameters(a);
  // Checkpoints of packings in progress (compress and shear; not under MPI,
  // where the ranks need not share a file system).
  const bool checkpoints = !a.no_checkpoints && !ctx.distributor &&
                           (a.protocol == "compress" || a.protocol == "shear");
  std::mutex say_mutex;  // lines from the worker threads
  auto say = [&](const std::string& line) {
    if (a.quiet) return;
    std::lock_guard<std::mutex> lock(say_mutex);
    ctx.out << line << "\n" << std::flush;
  };
  auto warn = [&](const std::string& line) {
    std::lock_guard<std::mutex> lock(say_mutex);
    ctx.err << "warning: " << line << "\n" << std::flush;
  };

  // One packing from its Task alone: the same on every thread and process
  // (and from its checkpoint, when it has one, the same again).
  // With `may_defer`, a long packing may step aside (--defer-after).
  auto run_one = [&](const Task& t, const MayDefer* may_defer) -> ProtocolResult {
    if (a.protocol == "A") return protocol_a(t.source->packing, relaxer, a.jamming);
    if (a.protocol == "B") return protocol_b(t.source->packing, a.b, relaxer, a.jamming);
    std::unique_ptr<FileCheckpointer> store;
    if (checkpoints)
      store = std::make_unique<FileCheckpointer>(checkpoint_path(a.out, t.id), t, parameters,
                                                 a.checkpoint_every, say, warn, may_defer,
                                                 a.defer_after);
    if (a.protocol == "compress") {
      CompressionOptions c = a.compression;
      c.start.seed = t.seed;
      return compression_jam(c, relaxer, a.jamming, store.get());
    }
    ShearOptions s = shear;
    s.compression.start.seed = t.seed;
    if (t.source && t.source->status == "failed") {
      // --phi-J-from, a seed whose compression failed in a minimization (or
      // by the bisection's step or trial cap): this run's compression to
      // phi_J is the same one and would fail the same way, at the same
      // state, so its record is made from the file's.
      ProtocolResult r;
      r.protocol = "shear";
      r.rule = relaxer.minimizer.rule;
      r.status = ProtocolStatus::failed;
      r.packing = t.source->packing;
      r.reason = "compression to phi_J: " + t.source->labels.at("reason");
      r.energy_per_disk = measure(r.packing, relaxer.model).energy_per_disk;
      return r;
    }
    if (t.source) s.phi_J_known = t.source->scalars.at("phi_J");  // --phi-J-from
    return shear_jam(s, relaxer, a.jamming, store.get());
  };
  // A result that run_guarded made from an exception knows no protocol.
  auto finish = [&](const Task& t, const ProtocolResult& r) {
    PackingRecord rec = to_record(r, t.id, t.seed, a.backend.name);
    if (rec.protocol.empty()) rec.protocol = a.protocol;
    // Its counts and statistics leave out the compression past phi_t.
    if (a.protocol == "shear" && t.source)
      rec.labels["phi_J_compression_from"] =
          std::filesystem::path(a.phi_J_from).filename().string();
    return Finished{std::move(rec), r.energy_per_disk};
  };
  // Under MPI: task bytes in, result bytes out, a task's exception becoming a
  // failed result as in run_tasks.
  auto compute_bytes = [&](const std::string& bytes) {
    const ReceivedTask received(bytes);
    const Task& t = received.task;
    return finished_bytes(finish(t, run_guarded([&] { return run_one(t, nullptr); })));
  };

  // A process of an MPI ensemble other than the writer only computes what the
  // writer hands it: it reads no input and writes nothing.
  if (ctx.distributor && !ctx.distributor->is_writer()) {
    ctx.distributor->serve(a.jobs, compute_bytes);
    return;
  }

  // Every input is read and checked before any output exists.
  std::vector<PackingRecord> inputs;
  std::vector<Task> tasks;
  if (a.protocol == "A" || a.protocol == "B") {
    const std::string wanted = a.protocol == "A" ? "shear" : "compress";
    std::vector<PackingRecord> all = read_packings(a.input);
    std::size_t skipped = 0;
    for (PackingRecord& r : all) {
      if (r.protocol == wanted &&
          (r.status == "jammed_certified" || r.status == "jammed_uncertified"))
        inputs.push_back(std::move(r));
      else
        ++skipped;
    }
    if (inputs.empty())
      throw InputError("--input " + a.input + ": no " + wanted +
                       "-jammed packing (protocol " + wanted +
                       ", status jammed_certified or jammed_uncertified) among its " + std::to_string(all.size()) +
                       " packings; protocol " + a.protocol + " starts from those");
    if (skipped && !a.quiet)
      ctx.out << "protocol " << a.protocol << ": " << inputs.size() << " " << wanted
              << "-jammed packings of " << a.input << ", " << skipped
              << " others skipped (not protocol " << wanted << ", jammed)\n";
    for (const PackingRecord& r : inputs) tasks.push_back(Task{r.id, r.seed, &r});
  } else {
    // --phi-J-from: each seed's compression phi_J, from a compress file of the
    // same compression (every parameter but the shear's own), carried by the
    // task as its source record. A seed it has no jammed packing of runs its
    // own compression to phi_J, or under --phi-J-only is left for a later run
    // (the compress run may still be making it).
    std::map<std::uint64_t, const PackingRecord*> cj_by_seed;
    if (!a.phi_J_from.empty()) {
      const FileHeader cj_header = read_header(a.phi_J_from);
      std::map<std::string, std::string> cj_params = cj_header.parameters;
      if (cj_params["protocol"] != "compress")
        throw InputError("--phi-J-from " + a.phi_J_from + ": not a compress run (protocol " +
                         cj_params["protocol"] + ")");
      if (auto d = first_difference(cj_params, parameters,
                                    {"protocol", "phi_t", "phi_t_offset", "dgamma", "gamma_max",
                                     "certify"}))
        throw InputError("--phi-J-from " + a.phi_J_from + ": its compression differs from this "
                         "run's (" + (*d)[0] + " = " + (*d)[1] + ", this command: " + (*d)[2] +
                         "), so its phi_J values are not this run's");
      inputs = read_packings(a.phi_J_from);
      // A failed compression whose failure is the bisection's own (a failed
      // minimization, the step underflow or the trial cap) is the same failure
      // here; phi_max reached and an RSA start that could not be made are
      // left to this run, whose records of them read otherwise.
      auto same_failure = [](const PackingRecord& r) {
        auto why = r.labels.find("reason");
        return r.status == "failed" && why != r.labels.end() && !why->second.empty() &&
               why->second.rfind("reached phi_max", 0) != 0 &&
               why->second.rfind("rsa_cap", 0) != 0;
      };
      for (const PackingRecord& r : inputs)
        if (r.protocol == "compress" &&
            // A false jam is jammed by the rule: its phi_J is the bisection's,
            // the one the shear run's own compression stops at.
            (((r.status == "jammed_certified" || r.status == "jammed_uncertified" ||
               r.status == "false_jam") &&
              r.scalars.count("phi_J") && std::isfinite(r.scalars.at("phi_J"))) ||
             same_failure(r)))
          cj_by_seed[r.seed] = &r;
    }
    std::size_t left = 0;  // --phi-J-only: seeds the file has no compression of
    for (int k = 0; k < a.count; ++k) {
      const std::uint64_t seed = a.seed + static_cast<std::uint64_t>(k);
      auto it = cj_by_seed.find(seed);
      if (it == cj_by_seed.end() && a.phi_J_only)
        ++left;
      else
        tasks.push_back(Task{seed_id(seed), seed, it == cj_by_seed.end() ? nullptr : it->second});
    }
    if (tasks.empty() && a.phi_J_only)
      throw InputError("--phi-J-only: " + a.phi_J_from + " has no jammed or failed compression "
                       "of any of seeds " + std::to_string(a.seed) + "-" +
                       std::to_string(a.seed + static_cast<std::uint64_t>(a.count) - 1) +
                       ", so there is nothing to run");
    if (!a.phi_J_from.empty() && !a.quiet) {
      ctx.out << "--phi-J-from " << a.phi_J_from << ": the phi_J of "
              << std::count_if(tasks.begin(), tasks.end(),
                               [](const Task& t) { return t.source && t.source->status != "failed"; })
              << " of " << tasks.size() + left << " seeds, the failed compression of "
              << std::count_if(tasks.begin(), tasks.end(),
                               [](const Task& t) { return t.source && t.source->status == "failed"; });
      if (a.phi_J_only)
        ctx.out << " (--phi-J-only: the other " << left
                << " are left for a later run of this command)\n";
      else
        ctx.out << " (the others compress to their own)\n";
    }
  }

  FileHeader header;
  header.command_line = ctx.command_line;
  header.parameters = parameters;
  const bool exists = std::filesystem::exists(a.out);
  if (exists && a.overwrite) {
    check_output_path(a.out, true);
    std::filesystem::remove(a.out);
    std::filesystem::remove_all(checkpoint_dir(a.out));
  } else if (exists) {
    // Resume: the file must be a jamode file of the same run.
    // Both ways: a parameter written only when its option is set (drift,
    // step_rule, B_reset) is in the file and not in this command when the
    // file's run set it and this one does not.
    const FileHeader old = read_header(a.out);
    if (auto d = first_difference(old.parameters, header.parameters))
      throw ConfigError("--out " + a.out + " holds a run with other parameters (" + (*d)[0] +
                        " = " + (*d)[1] + ", this command: " + (*d)[2] +
                        "); give another --out, or --overwrite to replace it");
  } else {
    check_output_path(a.out, false);
  }

  SignalGuard guard;
  g_writing.store(true);  // a signal during creation waits for it
  PackingWriter writer(a.out, header, WriteMode::append);
  g_writing.store(false);
  if (int sig = g_signal.load()) {
    writer.commit();
    _exit(128 + sig);
  }
  std::set<std::string> done_ids;
  for (const std::string& id : writer.ids()) done_ids.insert(id);
  std::vector<Task> todo;
  for (const Task& t : tasks)
    if (!done_ids.count(t.id)) todo.push_back(t);
  if (todo.size() < tasks.size() && !a.quiet)
    ctx.out << a.out << ": resuming, " << tasks.size() - todo.size() << " of " << tasks.size()
            << " packings already done\n";
  if (checkpoints) clean_checkpoint_dir(a.out, done_ids);

  Progress progress(ctx.err, !a.quiet && isatty(fileno(stderr)), todo.size());
  std::size_t n_done = 0, n_jammed = 0;
  // Writes and reports one finished packing; on the writer only, one at a time.
  auto sink = [&](const Task& t, Finished& f) {
    PackingRecord& rec = f.record;
    if (t.source) rec.labels["source_id"] = t.source->id;
    if (rec.status == to_string(ProtocolStatus::failed) && rec.packing.size() == 0) {
      // A run that failed before it had a packing (an exception): record the
      // start so that the failure and its reason are kept.
      rec.packing = t.source ? t.source->packing : generate_packing([&] {
        GenerateOptions g = a.compression.start;
        g.seed = t.seed;
        return g;
      }());
    }
    g_writing.store(true);
    writer.write(rec, a.model);
    g_writing.store(false);
    if (checkpoints) {
      std::error_code ec;
      std::filesystem::remove(checkpoint_path(a.out, t.id), ec);
    }
    if (int sig = g_signal.load()) {
      writer.commit();
      _exit(128 + sig);
    }
    ++n_done;
    if (is_jammed_status(rec.status)) ++n_jammed;
    if (a.quiet) {
      progress.update(n_done, n_jammed);
      return;
    }
    progress.finish();
    // Counts are stored as doubles; they are integers far below 2^53.
    auto count = [&](const char* name) { return static_cast<std::int64_t>(rec.scalars.at(name)); };
    const double phi_J = rec.scalars.at("phi_J"), gamma_J = rec.scalars.at("gamma_J");
    ctx.out << "packing " << t.id << ": " << rec.protocol << " " << rec.status << " ("
            << rec.labels.at("reason") << ")" << std::setprecision(10);
    if (std::isfinite(phi_J)) ctx.out << ", phi_J " << phi_J;
    if (std::isfinite(gamma_J) && a.protocol == "shear") ctx.out << ", gamma_J " << gamma_J;
    ctx.out << std::setprecision(4) << ", U/N " << f.energy_per_disk << ", "
            << count("minimizations") << " minimizations, " << count("solver_rhs_evals")
            << " RHS, " << rec.scalars.at("wall_seconds") << " s\n"
            << std::flush;
    progress.update(n_done, n_jammed);
  };
  progress.update(0, 0);
  if (ctx.distributor) {
    ctx.distributor->run(
        todo.size(), a.jobs, [&](std::size_t k) { return task_bytes(todo[k]); }, compute_bytes,
        [&](std::size_t k, const std::string& bytes) {
          Finished f = finished_from_bytes(bytes);
          if (f.record.id != todo[k].id)
            throw Error("the result for packing " + todo[k].id + " came back as packing " +
                        f.record.id);
          sink(todo[k], f);
        });
  } else {
    run_deferrable_tasks(
        todo.size(), a.jobs,
        [&](std::size_t k, const MayDefer& may_defer) { return run_one(todo[k], &may_defer); },
        [&](std::size_t k, ProtocolResult& r) {
          Finished f = finish(todo[k], r);
          sink(todo[k], f);
        });
  }
  progress.finish();
  writer.commit();
  if (checkpoints && std::filesystem::is_directory(checkpoint_dir(a.out))) {
    std::error_code ec;
    std::filesystem::remove(checkpoint_dir(a.out), ec);  // only if empty
  }
  if (ctx.distributor && !a.quiet) ctx.out << ctx.distributor->report() << "\n";
  if (!a.quiet) print_summary(a.out, a.model, ctx.out);
}

}  // namespace

std::map<std::string, std::string> default_run_parameters(const std::string& protocol) {
  ProtocolArgs a;
  a.protocol = protocol;
  if (protocol == "A" || protocol == "B") a.input = "-";
  try {
    validate(a);
  } catch (const ConfigError&) {
    return {};  // not a protocol of this version
  }
  return run_parameters(a);
}

void add_switch_options(CLI::App& app, HybridOptions& hybrid, const std::string& g) {
  app.add_option("--switch-window", hybrid.window,
                 "erk-bdf: accepted ERK steps between progress checks")
      ->capture_default_str()
      ->group(g);
  app.add_option("--switch-decay", hybrid.decay,
                 "erk-bdf: hand over to BDF after a window in which neither U nor max|F|/<f_n> fell by "
                 "this factor and at most 2 events occurred")
      ->capture_default_str()
      ->group(g);
  app.add_option("--stiff-window", hybrid.stiff_window,
                 "erk-bdf: ERK steps between stiffness checks (0: none)")
      ->capture_default_str()
      ->group(g);
  app.add_option("--stiff-fraction", hybrid.stiff_fraction,
                 "erk-bdf: hand over to BDF when a window's mean ERK step times the Jacobian's "
                 "spectral radius reaches this fraction of the table's real stability interval "
                 "(and at most 2 events occurred)")
      ->capture_default_str()
      ->group(g);
  app.add_option("--return-window", hybrid.return_window,
                 "erk-bdf: hand back to ERK when a BDF phase meets more than --return-events "
                 "events within this many of its steps (0: never; measured no gain at N <= 128 "
                 "so far)")
      ->capture_default_str()
      ->group(g);
  app.add_option("--return-events", hybrid.return_events,
                 "erk-bdf: the event count of --return-window")
      ->capture_default_str()
      ->group(g);
}

void add_protocol_options(CLI::App& app, Context& ctx) {
  auto a = std::make_shared<ProtocolArgs>();
  const char* g = "Protocol run (jamode --protocol compress|shear|A|B)";
  auto* protocol =
      app.add_option("--protocol", a->protocol,
                     "run a jamming protocol (docs/PHYSICS.md): compress (to phi_J at fixed gamma), shear "
                     "(compress to phi_t, then shear to gamma_J), A (decompress and recompress "
                     "shear-jammed packings of --input), B (shear-unjam and rejam "
                     "compression-jammed packings of --input)")
          ->check(CLI::IsMember({"compress", "shear", "A", "B"}))
          ->group(g);
  app.add_option("--N", a->n_disks, "number of disks (even)")->capture_default_str()->group(g);
  app.add_option("--mu", a->mu, "friction coefficient")->capture_default_str()->group(g);
  app.add_option("--seed", a->seed, "first seed; packing k has seed + k")
      ->capture_default_str()
      ->group(g);
  app.add_option("--count", a->count, "number of packings (seeds)")->capture_default_str()->group(g);
  app.add_option("--phi0", a->compression.start.phi,
                 "packing fraction of the random sequential addition start")
      ->capture_default_str()
      ->group(g);
  app.add_option("--dphi", a->compression.dphi, "initial compression step")
      ->capture_default_str()
      ->group(g);
  app.add_option("--phi-max", a->compression.phi_max,
                 "a compression reaching this unjammed is a failure")
      ->capture_default_str()
      ->group(g);
  auto* phi_t = app.add_option("--phi-t", a->phi_t,
                               "shear: target packing fraction (absolute, instead of --phi-t-offset)")
                    ->each([a](const std::string&) { a->phi_t_given = true; })
                    ->group(g);
  app.add_option("--phi-t-offset", a->phi_t_offset,
                 "shear: phi_t = (the seed's own compression phi_J) - this; the default, "
                 "at " + exact(kDefaultPhiTOffset) + ", when --phi-t is not given")
      ->excludes(phi_t)
      ->group(g);
  app.add_option("--phi-J-from", a->phi_J_from,
                 "shear: each seed's compression phi_J from this compress file of the same "
                 "parameters; its compression then stops at phi_J - offset (the same packings, "
                 "without the run to phi_J)")
      ->group(g);
  app.add_flag("--phi-J-only", a->phi_J_only,
               "shear, with --phi-J-from: run only the seeds that file has a compression of; "
               "the others are left for a later run of the same command (while the compress "
               "run is still making them)")
      ->group(g);
  app.add_option("--dgamma", a->dgamma, "shear: initial strain step")->capture_default_str()->group(g);
  app.add_option("--gamma-max", a->gamma_max, "shear: strain at which a run is unjammed")
      ->capture_default_str()
      ->group(g);
  app.add_option("--delta-gamma", a->b.delta_gamma, "B: shear-unjamming increment")
      ->capture_default_str()
      ->group(g);
  app.add_option("--B-max-strain", a->b.max_strain,
                 "B: give up (failed) if still jammed after this strain")
      ->capture_default_str()
      ->group(g);
  app.add_flag("--B-reset-nascent", a->b.reset_nascent_only,
               "B: after unjamming zero only the stretches of contacts the source lacks (an "
               "experiment; SPEC 6.4 zeroes every one)")
      ->group(g);
  app.add_flag("--B-keep-stretches", a->b.keep_stretches,
               "B: zero no stretch after unjamming (an experiment, to measure what SPEC 6.4's "
               "reset changes)")
      ->group(g)
      ->excludes("--B-reset-nascent");
  app.add_flag("--regrow-step", a->jamming.regrow_step,
               "compress/shear: double the step after each accepted one, back up to --dphi / "
               "--dgamma (an experiment; SPEC 6.1 halves it and never lets it grow)")
      ->group(g);
  app.add_option("--u-tol", a->jamming.u_tol, "jammed: U_tol < U/N < 2 U_tol")
      ->capture_default_str()
      ->group(g);
  app.add_flag("--no-certify", a->no_certify,
               "skip the certification of jammed packings (SPEC 5)")
      ->group(g);
  app.add_option("--integrator", a->backend.name, "backend")
      ->check(CLI::IsMember(backend_names()))
      ->capture_default_str()
      ->group(g);
  app.add_option("--atol", a->atol, "absolute tolerance on positions and stretches")
      ->capture_default_str()
      ->group(g);
  app.add_option("--rtol", a->rtol, "relative tolerance (every adaptive backend)")
      ->capture_default_str()
      ->group(g);
  app.add_option("--table", a->backend.arkode.table, "ARKODE explicit table (arkode-erk)")
      ->check(CLI::IsMember(arkode_erk_tables()))
      ->capture_default_str()
      ->group(g);
  app.add_option("--implicit-table", a->backend.arkode.implicit_table,
                 "ARKODE implicit table (arkode-dirk)")
      ->check(CLI::IsMember(arkode_dirk_tables()))
      ->capture_default_str()
      ->group(g);
  app.add_option("--max-order", a->backend.cvode.max_order, "maximum BDF order (cvode-bdf, erk-bdf)")
      ->capture_default_str()
      ->group(g);
  app.add_option("--newton-matrix", a->newton_matrix,
                 "Newton systems (arkode-dirk, cvode-bdf, erk-bdf): condensed onto the disk "
                 "unknowns, or the full I - gamma J (cross-check)")
      ->check(CLI::IsMember({"condensed", "full"}))
      ->capture_default_str()
      ->group(g);
  add_switch_options(app, a->backend.hybrid, g);
  app.add_flag("--sundials-roots", a->backend.arkode.sundials_roots,
               "locate events with SUNDIALS' root finder instead of jamode's (cross-check)")
      ->group(g);
  app.add_option("--dt", a->dt, "time step of the fixed-step backends (default: verlet 0.05, euler 0.1)")->group(g);
  app.add_flag("--compensated-drift", a->compensated_drift,
               "verlet, euler: Kahan-compensated drift, so that moves below an ulp of a position "
               "are not lost (needed for the strict rule near jamming; the paper's method is "
               "plain)")
      ->group(g);
  app.add_option("--mass", a->model.mass, "disk mass of the inertial model (verlet, fire)")
      ->capture_default_str()
      ->group(g);
  app.add_option("--stop", a->stop, "stopping rule of every minimization: strict or paper")
      ->check(CLI::IsMember({"strict", "paper"}))
      ->capture_default_str()
      ->group(g);
  app.add_option("--force-tol", a->minimizer.force_tol,
                 "strict rule: relative force and torque residual")
      ->capture_default_str()
      ->group(g);
  app.add_option("--kinetic-tol", a->minimizer.kinetic_tol, "paper rule: K_max below this")
      ->capture_default_str()
      ->group(g);
  app.add_option("--energy-floor", a->minimizer.energy_floor,
                 "a minimization stops as unjammed when U/N falls below this")
      ->capture_default_str()
      ->group(g);
  app.add_option("--max-steps", a->minimizer.max_steps, "step cap per minimization")
      ->capture_default_str()
      ->group(g);
  app.add_option("--max-wall", a->minimizer.max_wall_seconds,
                 "wall-time cap per minimization in seconds (0: none)")
      ->capture_default_str()
      ->group(g);
  app.add_option("--input", a->input, "A, B: HDF5 file of shear- (A) or compression- (B) "
                                      "jammed packings")
      ->group(g);
  app.add_option("--out", a->out, "output HDF5 file (default jamode-<protocol>.h5); an "
                                  "existing one of the same run is resumed")
      ->group(g);
  app.add_flag("--overwrite", a->overwrite, "replace the output file instead of resuming")
      ->group(g);
  app.add_option("--jobs", a->jobs,
                 "threads (one packing each; same results as 1); under jamode-mpi, threads "
                 "on every rank")
      ->capture_default_str()
      ->group(g);
  app.add_flag("--quiet", a->quiet, "print nothing but errors")->group(g);
  app.add_option("--checkpoint-every", a->checkpoint_every,
                 "compress, shear: seconds between checkpoints of a packing in progress, kept in "
                 "<out>.checkpoints/ until its record is written; a rerun goes on from them to "
                 "the same bits (0: after every accepted step)")
      ->capture_default_str()
      ->group(g);
  app.add_flag("--no-checkpoints", a->no_checkpoints,
               "keep no checkpoints (a killed packing then starts afresh); none are kept under "
               "jamode-mpi")
      ->group(g);
  app.add_option("--defer-after", a->defer_after,
                 "compress, shear: a packing still running after this many seconds saves its "
                 "checkpoint and goes on after the packings not yet started, so that a few slow "
                 "ones do not hold every thread (same results; only the order of the records "
                 "changes; 0: never; needs checkpoints)")
      ->capture_default_str()
      ->group(g);
  app.callback([a, protocol, &app, &ctx] {
    if (!app.get_subcommands().empty()) {
      if (protocol->count() > 0)
        throw ConfigError("--protocol runs on its own; it cannot be combined with a command");
      return;
    }
    if (protocol->count() == 0)
      throw ConfigError(
          "give a command (generate, info, draw, relax, analyze, compare, nullspace) or "
          "--protocol compress|shear|A|B; run 'jamode --help' for usage");
    run_protocol(*a, ctx);
  });
}

}  // namespace jamode::cli
