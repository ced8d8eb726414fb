// Resuming a packing from a checkpoint (protocols/checkpoint.hpp): a run
// resumed from any accepted step of any stage ends with the packing, counts
// and solver statistics of the run that was never stopped, to the bit. The
// checkpoints go through their bytes on the way, as they do through a file.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "jamode/core/error.hpp"
#include "jamode/io/record_bytes.hpp"
#include "jamode/protocols/checkpoint.hpp"
#include "jamode/protocols/compression.hpp"
#include "jamode/protocols/shear.hpp"
#include "support.hpp"

using namespace jamode;

namespace {

/// Keeps every checkpoint offered (as bytes), and resumes from a given one;
/// a checkpoint keeps at most `window` states of a window.
class Recorder : public Checkpointer {
 public:
  explicit Recorder(std::string resume_from = {}, std::size_t window = 64)
      : resume_from_(std::move(resume_from)), window_(window) {}
  std::size_t max_window() const override { return window_; }
  std::optional<ProtocolCheckpoint> resume() override {
    if (resume_from_.empty()) return std::nullopt;
    return checkpoint_from_bytes(resume_from_);
  }
  bool due() override { return true; }
  void save(const ProtocolCheckpoint& c) override { saved.push_back(checkpoint_to_bytes(c)); }
  std::vector<std::string> saved;

 private:
  std::string resume_from_;
  std::size_t window_;
};

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

/// What a record keeps of a result's outcome: status, the packing fractions
/// and strains, U/N, the certification and the packing to the bit.
void check_same_outcome(const ProtocolResult& a, const ProtocolResult& b) {
  CHECK(a.protocol == b.protocol);
  CHECK(a.status == b.status);
  CHECK(a.reason == b.reason);
  CHECK(same_bits(a.phi_J, b.phi_J));
  CHECK(same_bits(a.gamma_J, b.gamma_J));
  CHECK(same_bits(a.phi_t, b.phi_t));
  CHECK(same_bits(a.phi_J_compression, b.phi_J_compression));
  CHECK(same_bits(a.energy_per_disk, b.energy_per_disk));
  CHECK(a.certification.certified == b.certification.certified);
  CHECK(same_bits(a.certification.energy_per_disk, b.certification.energy_per_disk));
  // The packing, through the record bytes (every double to the bit).
  PackingRecord ra, rb;
  ra.packing = a.packing;
  rb.packing = b.packing;
  CHECK(record_to_bytes(ra) == record_to_bytes(rb));
}

/// Everything a record keeps of a result, but its wall time: the outcome and
/// what the run cost.
void check_same_result(const ProtocolResult& a, const ProtocolResult& b) {
  check_same_outcome(a, b);
  CHECK(a.counts.minimizations == b.counts.minimizations);
  CHECK(a.counts.halvings == b.counts.halvings);
  CHECK(a.counts.accepted_steps == b.counts.accepted_steps);
  CHECK(a.stats.steps == b.stats.steps);
  CHECK(a.stats.failed_steps == b.stats.failed_steps);
  CHECK(a.stats.rhs_evals == b.stats.rhs_evals);
  CHECK(a.stats.root_evals == b.stats.root_evals);
  CHECK(a.stats.jac_evals == b.stats.jac_evals);
  CHECK(a.stats.lin_solves == b.stats.lin_solves);
  CHECK(a.stats.restarts == b.stats.restarts);
  CHECK(a.stats.events.creation == b.stats.events.creation);
  CHECK(a.stats.events.breakage == b.stats.events.breakage);
  CHECK(a.stats.events.stick_to_slip == b.stats.events.stick_to_slip);
}

/// The saved checkpoints' stages, in order, each with its indices.
std::map<std::string, std::vector<std::size_t>> by_stage(const std::vector<std::string>& saved) {
  std::map<std::string, std::vector<std::size_t>> stages;
  for (std::size_t k = 0; k < saved.size(); ++k)
    stages[checkpoint_from_bytes(saved[k]).stage].push_back(k);
  return stages;
}

}  // namespace

TEST_CASE("checkpoint bytes round-trip to the bit - malformed bytes are refused",
          "[protocols][checkpoint]") {
  Recorder rec;
  const ProtocolResult r =
      compression_jam(test::small_compression(2, 0.1), test::relaxer_for("fire"), JammingOptions{}, &rec);
  REQUIRE(r.status == ProtocolStatus::jammed_certified);
  // One after every accepted step but the last (where the run stopped).
  REQUIRE(rec.saved.size() == static_cast<std::size_t>(r.counts.accepted_steps) - 1);
  const std::string& bytes = rec.saved[rec.saved.size() / 2];
  const ProtocolCheckpoint c = checkpoint_from_bytes(bytes);
  CHECK(c.protocol == "compress");
  CHECK(c.stage == "compress");
  CHECK(c.run.counts.accepted == static_cast<std::int64_t>(rec.saved.size() / 2 + 1));
  CHECK(checkpoint_to_bytes(c) == bytes);
  CHECK_THROWS_AS(checkpoint_from_bytes(bytes.substr(0, bytes.size() - 1)), InputError);
  CHECK_THROWS_AS(checkpoint_from_bytes(bytes + "x"), InputError);
  CHECK_THROWS_AS(checkpoint_from_bytes("JMR1" + bytes.substr(4)), InputError);
  // A checkpoint of one protocol does not resume another.
  Recorder wrong(bytes);
  ShearOptions s;
  s.compression = test::small_compression(2, 0.1);
  s.phi_t = 0.7;
  CHECK_THROWS_AS(shear_jam(s, test::relaxer_for("fire"), JammingOptions{}, &wrong), Error);
}

TEST_CASE("compression resumed from a checkpoint ends as the run never stopped - to the bit",
          "[protocols][checkpoint]") {
  for (const std::string backend : {"erk-bdf", "fire"}) {
    for (const double mu : {0.1, 1.0}) {
      INFO(backend << ", mu = " << mu);
      const Relaxer relaxer = test::relaxer_for(backend);
      const CompressionOptions c = test::small_compression(3, mu);
      Recorder rec;
      const ProtocolResult whole = compression_jam(c, relaxer, JammingOptions{}, &rec);
      CHECK(whole.status == ProtocolStatus::jammed_certified);
      check_same_result(whole, compression_jam(c, relaxer, JammingOptions{}));  // no checkpoints
      REQUIRE(rec.saved.size() >= 3);
      for (const std::size_t k : {std::size_t{0}, rec.saved.size() / 2, rec.saved.size() - 1}) {
        INFO("resumed from checkpoint " << k << " of " << rec.saved.size());
        Recorder again(rec.saved[k]);
        const ProtocolResult resumed = compression_jam(c, relaxer, JammingOptions{}, &again);
        check_same_result(whole, resumed);
        // It offers the later checkpoints of the whole run, the same bytes
        // but the wall time.
        REQUIRE(again.saved.size() == rec.saved.size() - k - 1);
        if (again.saved.empty()) continue;
        ProtocolCheckpoint a = checkpoint_from_bytes(again.saved.front());
        ProtocolCheckpoint b = checkpoint_from_bytes(rec.saved[k + 1]);
        a.wall_seconds = b.wall_seconds = 0;
        a.stats.wall_seconds = b.stats.wall_seconds = 0;
        CHECK(checkpoint_to_bytes(a) == checkpoint_to_bytes(b));
      }
    }
  }
}

TEST_CASE("a compression under --regrow-step resumes from a checkpoint to the bit",
          "[protocols][checkpoint]") {
  // The regrowth depends on the step alone, which the checkpoint holds.
  JammingOptions regrow;
  regrow.regrow_step = true;
  const Relaxer relaxer = test::relaxer_for("fire");
  const CompressionOptions c = test::small_compression(3, 1.0);
  Recorder rec;
  const ProtocolResult whole = compression_jam(c, relaxer, regrow, &rec);
  CHECK(whole.status == ProtocolStatus::jammed_certified);
  REQUIRE(whole.counts.halvings > 0);
  // After a halving the step grew back to dphi (a checkpoint after a halving
  // whose next step is dphi), which SPEC's rule never lets it do.
  bool grew = false;
  for (const std::string& bytes : rec.saved) {
    const ProtocolCheckpoint ck = checkpoint_from_bytes(bytes);
    grew = grew || (ck.run.counts.halvings > 0 && std::fabs(ck.run.step) == c.dphi);
  }
  CHECK(grew);
  REQUIRE(rec.saved.size() >= 3);
  for (const std::size_t k : {rec.saved.size() / 3, rec.saved.size() - 1}) {
    INFO("resumed from checkpoint " << k << " of " << rec.saved.size());
    Recorder again(rec.saved[k]);
    check_same_result(whole, compression_jam(c, relaxer, regrow, &again));
  }
}

/// Runs `s` keeping every checkpoint, checks which stages offered them, and
/// resumes from one mid-way through each stage (and from the last one before
/// phi_J, whose window the run to phi_t starts from): each resumed run ends
/// with the same bits and offers the whole run's later checkpoints.
void check_resumed_shear(const ShearOptions& s, const Relaxer& relaxer,
                         const std::vector<std::string>& stages_offered,
                         std::size_t max_window = 64) {
  Recorder rec({}, max_window);
  const ProtocolResult whole = shear_jam(s, relaxer, JammingOptions{}, &rec);
  INFO(to_string(whole.status) << ": " << whole.reason);
  REQUIRE(whole.status != ProtocolStatus::failed);
  const auto stages = by_stage(rec.saved);
  std::vector<std::string> offered;
  for (const auto& [stage, indices] : stages) offered.push_back(stage);
  REQUIRE(offered == stages_offered);
  for (const auto& [stage, indices] : stages) {
    std::vector<std::size_t> picks{indices[indices.size() / 2]};
    if (stage == "to_phi_J") {
      picks.push_back(indices.back());
      // The window holds the states the run to phi_t can start from.
      CHECK(checkpoint_from_bytes(rec.saved[indices.back()]).window.size() >= 2);
    }
    for (const std::size_t k : picks) {
      INFO("stage " << stage << ", checkpoint " << k << " of " << rec.saved.size());
      Recorder again(rec.saved[k], max_window);
      check_same_result(whole, shear_jam(s, relaxer, JammingOptions{}, &again));
      CHECK(again.saved.size() == rec.saved.size() - k - 1);
    }
  }
}

/// The accepted-state numbers of a checkpoint's window.
std::vector<std::int64_t> window_of(const std::string& bytes) {
  std::vector<std::int64_t> accepted;
  for (const auto& w : checkpoint_from_bytes(bytes).window) accepted.push_back(w.counts.accepted);
  return accepted;
}

TEST_CASE("shear resumed from a checkpoint in each stage ends as the run never stopped",
          "[protocols][checkpoint]") {
  ShearOptions s;
  s.dgamma = 1e-3;
  SECTION("phi_t as an offset below the seed's phi_J: stages to_phi_J and shear") {
    s.compression = test::small_compression(5, 0.1);
    s.phi_t_offset = 0.005;
    // The run to phi_t starts at the last accepted state at or below it, a
    // step or a few halvings short: it seldom gets to offer a checkpoint.
    check_resumed_shear(s, test::relaxer_for("erk-bdf"), {"shear", "to_phi_J"});
  }
  SECTION("a window thinned in the checkpoints: the state it starts from at phi_t made again") {
    s.compression = test::small_compression(5, 0.1);
    s.phi_t_offset = 0.005;
    const Relaxer relaxer = test::relaxer_for("erk-bdf");
    // At most 3 of a window's states are kept. The run to phi_t starts from
    // the last accepted state at or below phi_t: a checkpoint whose window
    // spans it but left it out needs it made again when resumed.
    Recorder rec({}, 3);
    const ProtocolResult whole = shear_jam(s, relaxer, JammingOptions{}, &rec);
    REQUIRE(whole.status != ProtocolStatus::failed);
    std::int64_t start_at_phi_t = 0;
    for (const std::string& bytes : rec.saved) {
      const ProtocolCheckpoint c = checkpoint_from_bytes(bytes);
      if (c.stage == "to_phi_J" && c.run.control <= whole.phi_t)
        start_at_phi_t = c.run.counts.accepted;
    }
    std::vector<std::size_t> gaps;  // checkpoints whose window hides that state
    for (std::size_t k = 0; k < rec.saved.size(); ++k) {
      if (checkpoint_from_bytes(rec.saved[k]).stage != "to_phi_J") continue;
      const std::vector<std::int64_t> kept = window_of(rec.saved[k]);
      CHECK(kept.size() <= 3);
      if (kept.front() < start_at_phi_t && start_at_phi_t < kept.back() &&
          std::find(kept.begin(), kept.end(), start_at_phi_t) == kept.end())
        gaps.push_back(k);
    }
    INFO("the run to phi_t starts at accepted state " << start_at_phi_t);
    REQUIRE(gaps.size() >= 1);
    for (const std::size_t k : {gaps.front(), gaps.back()}) {
      INFO("resumed from checkpoint " << k);
      Recorder again(rec.saved[k], 3);
      check_same_result(whole, shear_jam(s, relaxer, JammingOptions{}, &again));
    }
  }
  SECTION("an absolute phi_t: stages to_phi_t and shear (FIRE)") {
    s.compression = test::small_compression(4, 0.1);
    s.phi_t = 0.78;
    check_resumed_shear(s, test::relaxer_for("fire"), {"shear", "to_phi_t"});
  }
}

TEST_CASE("shear by offset from a known compression phi_J: the same packing without the run to phi_J",
          "[protocols][checkpoint]") {
  const std::vector<std::pair<std::string, std::uint64_t>> runs = {{"erk-bdf", 3}, {"fire", 5}};
  for (const auto& [backend, seed] : runs) {
    {
      INFO(backend << ", seed " << seed);
      const Relaxer relaxer = test::relaxer_for(backend);
      ShearOptions s;
      s.dgamma = 1e-3;
      s.compression = test::small_compression(seed, 0.3);
      s.phi_t_offset = 0.005;
      const ProtocolResult whole = shear_jam(s, relaxer, JammingOptions{});
      const ProtocolResult cj = compression_jam(s.compression, relaxer, JammingOptions{});
      REQUIRE(cj.status == ProtocolStatus::jammed_certified);
      // The shear run's own compression is the compress run.
      REQUIRE(same_bits(whole.phi_J_compression, cj.phi_J));
      ShearOptions known = s;
      known.phi_J_known = cj.phi_J;
      Recorder rec;
      const ProtocolResult fast = shear_jam(known, relaxer, JammingOptions{}, &rec);
      check_same_outcome(fast, whole);
      // It skipped the part of the compression past phi_t.
      CHECK(fast.counts.minimizations < whole.counts.minimizations);
      CHECK(fast.stats.rhs_evals < whole.stats.rhs_evals);
      // Resumed from a checkpoint in the shortened compression: the same again.
      const auto stages = by_stage(rec.saved);
      REQUIRE(stages.count("to_phi_J"));
      const std::size_t k = stages.at("to_phi_J")[stages.at("to_phi_J").size() / 2];
      Recorder again(rec.saved[k]);
      check_same_result(fast, shear_jam(known, relaxer, JammingOptions{}, &again));
    }
  }
  SECTION("a phi_J the run does not reach before jamming is refused as not this run's") {
    ShearOptions s;
    s.dgamma = 1e-3;
    s.compression = test::small_compression(3, 0.3);
    s.phi_t_offset = 0.005;
    s.phi_J_known = 0.99;  // phi_t 0.985: the run jams long before passing it
    const ProtocolResult r = shear_jam(s, test::relaxer_for("fire"), JammingOptions{});
    CHECK(r.status == ProtocolStatus::failed);
    CHECK_THAT(r.reason, Catch::Matchers::Contains("is not this run's"));
    ShearOptions absolute;
    absolute.compression = s.compression;
    absolute.phi_t = 0.8;
    absolute.phi_J_known = 0.83;
    CHECK_THROWS_AS(shear_jam(absolute, test::relaxer_for("fire"), JammingOptions{}), ConfigError);
  }
}
