#include "jamode/protocols/checkpoint.hpp"

#include "jamode/core/error.hpp"
#include "jamode/io/record_bytes.hpp"

namespace jamode {

// Layout (record_bytes.hpp's types):
//   "JMC1" str:protocol str:stage run f64:limit u64:n run^n (window)
//   counts stats stats f64:phi_t f64:phi_J_compression f64:wall_seconds
//   run    = record (the state, as a record with empty id and labels)
//            f64:control f64:step f64:energy_per_disk u64:trials u64:accepted u64:halvings
//   counts = u64:minimizations u64:halvings u64:accepted_steps
//   stats  = u64 x 15 (SolverStats' counters, events included) f64:wall_seconds

namespace {

constexpr std::string_view k_tag = "JMC1";

// A field added to SolverStats or EventCounts must be added to the bytes.
static_assert(sizeof(SolverStats) == 16 * 8, "SolverStats changed: update checkpoint bytes");

void put_run(ByteWriter& w, const BisectionResult<Packing>& r) {
  PackingRecord rec;
  rec.packing = r.state;
  w.record(rec);
  w.f64(r.control);
  w.f64(r.step);
  w.f64(r.energy_per_disk);
  w.u64(static_cast<std::uint64_t>(r.counts.trials));
  w.u64(static_cast<std::uint64_t>(r.counts.accepted));
  w.u64(static_cast<std::uint64_t>(r.counts.halvings));
}

std::int64_t count_of(ByteReader& in) { return static_cast<std::int64_t>(in.u64()); }

BisectionResult<Packing> get_run(ByteReader& in) {
  BisectionResult<Packing> r;
  r.state = in.record().packing;
  validate_packing(r.state);
  r.control = in.f64();
  r.step = in.f64();
  r.energy_per_disk = in.f64();
  r.counts.trials = count_of(in);
  r.counts.accepted = count_of(in);
  r.counts.halvings = count_of(in);
  return r;
}

void put_stats(ByteWriter& w, const SolverStats& s) {
  for (std::int64_t v : {s.steps, s.failed_steps, s.rhs_evals, s.root_evals, s.jac_evals,
                         s.lin_setups, s.lin_solves, s.restarts, s.resizes, s.events.creation,
                         s.events.breakage, s.events.stick_to_slip, s.events.slip_to_stick,
                         s.events.neighbour_rebuilds, s.events.chatter_holds})
    w.u64(static_cast<std::uint64_t>(v));
  w.f64(s.wall_seconds);
}

SolverStats get_stats(ByteReader& in) {
  SolverStats s;
  for (std::int64_t* v : {&s.steps, &s.failed_steps, &s.rhs_evals, &s.root_evals, &s.jac_evals,
                          &s.lin_setups, &s.lin_solves, &s.restarts, &s.resizes,
                          &s.events.creation, &s.events.breakage, &s.events.stick_to_slip,
                          &s.events.slip_to_stick, &s.events.neighbour_rebuilds,
                          &s.events.chatter_holds})
    *v = count_of(in);
  s.wall_seconds = in.f64();
  return s;
}

}  // namespace

std::string checkpoint_to_bytes(const ProtocolCheckpoint& c) {
  ByteWriter w;
  w.tag(k_tag);
  w.str(c.protocol);
  w.str(c.stage);
  put_run(w, c.run);
  w.f64(c.limit);
  w.u64(c.window.size());
  for (const auto& r : c.window) put_run(w, r);
  w.u64(static_cast<std::uint64_t>(c.counts_before.minimizations));
  w.u64(static_cast<std::uint64_t>(c.counts_before.halvings));
  w.u64(static_cast<std::uint64_t>(c.counts_before.accepted_steps));
  put_stats(w, c.stats_before);
  put_stats(w, c.stats);
  w.f64(c.phi_t);
  w.f64(c.phi_J_compression);
  w.f64(c.wall_seconds);
  return w.take();
}

ProtocolCheckpoint checkpoint_from_bytes(std::string_view bytes) {
  ByteReader in(bytes);
  in.expect_tag(k_tag, "checkpoint");
  ProtocolCheckpoint c;
  c.protocol = in.str();
  c.stage = in.str();
  c.run = get_run(in);
  c.limit = in.f64();
  // Each run holds at least its record tag and six 8-byte fields.
  const std::uint64_t n = in.u64();
  if (n > bytes.size() / 52)
    throw InputError("checkpoint bytes: window count " + std::to_string(n) +
                     " exceeds the bytes given");
  c.window.reserve(static_cast<std::size_t>(n));
  for (std::uint64_t k = 0; k < n; ++k) c.window.push_back(get_run(in));
  c.counts_before.minimizations = count_of(in);
  c.counts_before.halvings = count_of(in);
  c.counts_before.accepted_steps = count_of(in);
  c.stats_before = get_stats(in);
  c.stats = get_stats(in);
  c.phi_t = in.f64();
  c.phi_J_compression = in.f64();
  c.wall_seconds = in.f64();
  in.expect_end();
  return c;
}

std::optional<ProtocolCheckpoint> checkpoint_to_resume(
    Checkpointer* checkpoints, const std::string& protocol,
    std::initializer_list<const char*> stages) {
  if (!checkpoints) return std::nullopt;
  std::optional<ProtocolCheckpoint> c = checkpoints->resume();
  if (!c) return c;
  if (c->protocol == protocol)
    for (const char* stage : stages)
      if (c->stage == stage) return c;
  throw Error("a checkpoint of protocol " + c->protocol + " at stage " + c->stage +
              " cannot resume a packing of protocol " + protocol);
}

}  // namespace jamode
