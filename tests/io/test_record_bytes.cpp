// Packing records as bytes (io/record_bytes.hpp), the form in which jamode-mpi
// moves finished packings to the writer: a round trip keeps every bit, the
// record written from the bytes is the record written directly, and damaged
// bytes are refused with an InputError naming the offset.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>

#include "jamode/core/error.hpp"
#include "jamode/io/packing_file.hpp"
#include "jamode/io/record_bytes.hpp"
#include "support.hpp"

using namespace jamode;
using Catch::Matchers::Contains;

namespace {

std::uint64_t bits(double v) {
  std::uint64_t b = 0;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

double from_bits(std::uint64_t b) {
  double v = 0;
  std::memcpy(&v, &b, sizeof v);
  return v;
}

/// A record that exercises every field, with doubles whose bits a text or
/// value comparison would lose: a NaN with a payload, -0, infinities, a
/// subnormal, and numbers that need all 17 digits.
PackingRecord awkward_record() {
  PackingRecord r;
  r.id = "000042";
  r.seed = std::numeric_limits<std::uint64_t>::max();
  r.protocol = "shear";
  r.status = "jammed_certified";
  r.packing = test::random_packing(16, 0.86, 7, 0.3, 0.123456789012345678);
  REQUIRE(!r.packing.contacts.empty());
  r.packing.contacts.front().sliding = true;
  r.packing.angles[3] = -0.0;
  r.packing.angles[4] = std::numeric_limits<double>::denorm_min();
  r.scalars["phi_J"] = 0.1 + 0.2;
  r.scalars["gamma_J"] = std::numeric_limits<double>::quiet_NaN();
  r.scalars["payload_nan"] = from_bits(0x7ff8000000000123ull);
  r.scalars["minus_zero"] = -0.0;
  r.scalars["inf"] = -std::numeric_limits<double>::infinity();
  r.scalars["huge_count"] = 9007199254740992.0;  // 2^53
  r.labels["reason"] = "U_tol < U/N < 2 U_tol";
  r.labels["empty"] = "";
  r.labels["utf8 and nul"] = std::string("\xce\xbc = 0.1\0tail", 13);
  return r;
}

void check_identical(const PackingRecord& a, const PackingRecord& b) {
  CHECK(a.id == b.id);
  CHECK(a.seed == b.seed);
  CHECK(a.protocol == b.protocol);
  CHECK(a.status == b.status);
  const Packing &p = a.packing, &q = b.packing;
  REQUIRE(p.diameters.size() == q.diameters.size());
  for (std::size_t i = 0; i < p.diameters.size(); ++i)
    CHECK(bits(p.diameters[i]) == bits(q.diameters[i]));
  REQUIRE(p.positions.size() == q.positions.size());
  for (std::size_t i = 0; i < p.positions.size(); ++i) {
    CHECK(bits(p.positions[i].x) == bits(q.positions[i].x));
    CHECK(bits(p.positions[i].y) == bits(q.positions[i].y));
  }
  REQUIRE(p.angles.size() == q.angles.size());
  for (std::size_t i = 0; i < p.angles.size(); ++i) CHECK(bits(p.angles[i]) == bits(q.angles[i]));
  CHECK(bits(p.box.L) == bits(q.box.L));
  CHECK(bits(p.box.gamma) == bits(q.box.gamma));
  CHECK(bits(p.mu) == bits(q.mu));
  REQUIRE(p.contacts.size() == q.contacts.size());
  for (std::size_t c = 0; c < p.contacts.size(); ++c) {
    CHECK(p.contacts[c].i == q.contacts[c].i);
    CHECK(p.contacts[c].j == q.contacts[c].j);
    CHECK(bits(p.contacts[c].xi) == bits(q.contacts[c].xi));
    CHECK(p.contacts[c].sliding == q.contacts[c].sliding);
  }
  REQUIRE(a.scalars.size() == b.scalars.size());
  for (const auto& [name, v] : a.scalars) {
    INFO(name);
    REQUIRE(b.scalars.count(name));
    CHECK(bits(v) == bits(b.scalars.at(name)));
  }
  CHECK(a.labels == b.labels);
}

}  // namespace

TEST_CASE("a record survives bytes bit for bit", "[io][bytes]") {
  const PackingRecord r = awkward_record();
  const std::string bytes = record_to_bytes(r);
  const PackingRecord back = record_from_bytes(bytes);
  check_identical(r, back);
  CHECK(std::isnan(back.scalars.at("payload_nan")));
  CHECK(bits(back.scalars.at("payload_nan")) == 0x7ff8000000000123ull);
  CHECK(std::signbit(back.scalars.at("minus_zero")));
  // The same bytes again: the form is a function of the record alone.
  CHECK(record_to_bytes(back) == bytes);

  // The layout is fixed (io/record_bytes.hpp): a packing of 16 disks with
  // C contacts and these scalars and labels has exactly this many bytes.
  std::size_t expected = 4 + (8 + 6) + 8 + (8 + 5) + (8 + 16);
  expected += 8 + 16 * 8 + 8 + 16 * 16 + 8 + 16 * 8 + 3 * 8;
  expected += 8 + r.packing.contacts.size() * 17;
  expected += 8;
  for (const auto& [name, v] : r.scalars) expected += 8 + name.size() + 8;
  expected += 8;
  for (const auto& [name, v] : r.labels) expected += 8 + name.size() + 8 + v.size();
  CHECK(bytes.size() == expected);
}

TEST_CASE("an empty record and values framed around a record read back in order", "[io][bytes]") {
  const PackingRecord empty;
  check_identical(empty, record_from_bytes(record_to_bytes(empty)));

  ByteWriter w;
  w.u64(7);
  w.record(awkward_record());
  w.f64(1.0 / 3.0);
  w.u8(255);
  w.u32(0xdeadbeefu);
  w.str("end");
  const std::string bytes = w.take();
  ByteReader in(bytes);
  CHECK(in.u64() == 7);
  check_identical(in.record(), awkward_record());
  CHECK(bits(in.f64()) == bits(1.0 / 3.0));
  CHECK(in.u8() == 255);
  CHECK(in.u32() == 0xdeadbeefu);
  CHECK(in.str() == "end");
  CHECK_NOTHROW(in.expect_end());
}

TEST_CASE("the file written from a record's bytes equals the file written from the record",
          "[io][bytes]") {
  // What jamode-mpi's writer does (bytes in, record out, PackingWriter) against
  // what the threaded run does (the record itself).
  PackingRecord r = awkward_record();
  r.labels.erase("utf8 and nul");  // HDF5 strings end at a NUL
  validate_packing(r.packing);
  const std::string direct = test::temp_path("bytes_direct.h5");
  const std::string via = test::temp_path("bytes_via.h5");
  FileHeader h;
  h.parameters["protocol"] = "shear";
  {
    PackingWriter w(direct, h, WriteMode::atomic);
    w.write(r);
    w.commit();
  }
  {
    PackingWriter w(via, h, WriteMode::atomic);
    w.write(record_from_bytes(record_to_bytes(r)));
    w.commit();
  }
  const auto a = read_packings(direct), b = read_packings(via);
  REQUIRE(a.size() == 1);
  REQUIRE(b.size() == 1);
  check_identical(a[0], b[0]);
  check_identical(a[0], r);
}

TEST_CASE("damaged record bytes are refused with an InputError naming the offset", "[io][bytes]") {
  const std::string bytes = record_to_bytes(awkward_record());
  // Every truncation, at every length.
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    INFO("first " << n << " bytes");
    CHECK_THROWS_AS(record_from_bytes(bytes.substr(0, n)), InputError);
  }
  CHECK_THROWS_WITH(record_from_bytes(bytes.substr(0, 10)), Contains("at byte"));
  // A byte too many.
  CHECK_THROWS_WITH(record_from_bytes(bytes + "x"), Contains("1 trailing bytes"));
  // A wrong tag.
  std::string tag = bytes;
  tag[0] = 'X';
  CHECK_THROWS_WITH(record_from_bytes(tag), Contains("no record tag"));
  // A count far beyond the bytes left is refused before anything is allocated:
  // the id's length field set to 2^62.
  std::string count = bytes;
  count[4 + 7] = 0x40;
  CHECK_THROWS_WITH(record_from_bytes(count), Contains("exceeds"));
  // A sliding flag that is neither 0 nor 1 (the last byte of the first contact).
  const std::size_t contacts_at =
      4 + (8 + 6) + 8 + (8 + 5) + (8 + 16) + 8 + 16 * 8 + 8 + 16 * 16 + 8 + 16 * 8 + 3 * 8 + 8;
  std::string flag = bytes;
  REQUIRE(flag[contacts_at + 16] == 1);  // awkward_record's first contact slides
  flag[contacts_at + 16] = 2;
  CHECK_THROWS_WITH(record_from_bytes(flag), Contains("sliding flag 2"));
}
