#include "jamode/io/record_bytes.hpp"

#include <cstring>

#include "jamode/core/error.hpp"

namespace jamode {

namespace {

constexpr std::string_view k_record_tag = "JMR1";

[[noreturn]] void malformed(std::size_t offset, const std::string& what) {
  throw InputError("packing record bytes: " + what + " at byte " + std::to_string(offset));
}

}  // namespace

// ---- writing -----------------------------------------------------------------

void ByteWriter::u32(std::uint32_t v) {
  for (int b = 0; b < 4; ++b) bytes_.push_back(static_cast<char>((v >> (8 * b)) & 0xffu));
}

void ByteWriter::u64(std::uint64_t v) {
  for (int b = 0; b < 8; ++b) bytes_.push_back(static_cast<char>((v >> (8 * b)) & 0xffu));
}

void ByteWriter::f64(double v) {
  static_assert(sizeof(double) == sizeof(std::uint64_t), "IEEE 754 binary64 expected");
  std::uint64_t bits = 0;
  std::memcpy(&bits, &v, sizeof bits);
  u64(bits);
}

void ByteWriter::str(std::string_view s) {
  u64(s.size());
  bytes_.append(s.data(), s.size());
}

void ByteWriter::record(const PackingRecord& r) {
  tag(k_record_tag);
  str(r.id);
  u64(r.seed);
  str(r.protocol);
  str(r.status);
  const Packing& p = r.packing;
  u64(p.diameters.size());
  for (double d : p.diameters) f64(d);
  u64(p.positions.size());
  for (const Vec2& x : p.positions) {
    f64(x.x);
    f64(x.y);
  }
  u64(p.angles.size());
  for (double a : p.angles) f64(a);
  f64(p.box.L);
  f64(p.box.gamma);
  f64(p.mu);
  u64(p.contacts.size());
  for (const Contact& c : p.contacts) {
    u32(static_cast<std::uint32_t>(c.i));
    u32(static_cast<std::uint32_t>(c.j));
    f64(c.xi);
    u8(c.sliding ? 1 : 0);
  }
  u64(r.scalars.size());
  for (const auto& [name, value] : r.scalars) {
    str(name);
    f64(value);
  }
  u64(r.labels.size());
  for (const auto& [name, value] : r.labels) {
    str(name);
    str(value);
  }
}

// ---- reading -----------------------------------------------------------------

std::string_view ByteReader::take(std::size_t n, const char* what) {
  if (n > bytes_.size() - offset_)
    malformed(offset_, std::string("truncated ") + what + " (" + std::to_string(n) +
                           " bytes wanted, " + std::to_string(bytes_.size() - offset_) + " left)");
  const std::string_view s = bytes_.substr(offset_, n);
  offset_ += n;
  return s;
}

std::uint8_t ByteReader::u8() { return static_cast<std::uint8_t>(take(1, "u8")[0]); }

std::uint32_t ByteReader::u32() {
  const std::string_view s = take(4, "u32");
  std::uint32_t v = 0;
  for (int b = 0; b < 4; ++b) v |= std::uint32_t(static_cast<unsigned char>(s[b])) << (8 * b);
  return v;
}

std::uint64_t ByteReader::u64() {
  const std::string_view s = take(8, "u64");
  std::uint64_t v = 0;
  for (int b = 0; b < 8; ++b) v |= std::uint64_t(static_cast<unsigned char>(s[b])) << (8 * b);
  return v;
}

double ByteReader::f64() {
  const std::uint64_t bits = u64();
  double v = 0;
  std::memcpy(&v, &bits, sizeof v);
  return v;
}

std::size_t ByteReader::count(std::size_t item_bytes, const char* what) {
  const std::size_t at = offset_;
  const std::uint64_t n = u64();
  // Checked before anything is allocated, so a corrupt count cannot ask for
  // terabytes.
  if (n > (bytes_.size() - offset_) / item_bytes)
    malformed(at, std::string(what) + " count " + std::to_string(n) + " exceeds the " +
                      std::to_string(bytes_.size() - offset_) + " bytes left");
  return static_cast<std::size_t>(n);
}

std::string ByteReader::str() {
  const std::size_t n = count(1, "string length");
  return std::string(take(n, "string"));
}

void ByteReader::expect_tag(std::string_view t, const std::string& what) {
  const std::size_t at = offset_;
  if (t.size() > bytes_.size() - offset_ || bytes_.substr(offset_, t.size()) != t)
    malformed(at, "no " + what + " tag (expected \"" + std::string(t) + "\")");
  offset_ += t.size();
}

PackingRecord ByteReader::record() {
  expect_tag(k_record_tag, "record");
  PackingRecord r;
  r.id = str();
  r.seed = u64();
  r.protocol = str();
  r.status = str();
  Packing& p = r.packing;
  p.diameters.resize(count(8, "diameter"));
  for (double& d : p.diameters) d = f64();
  p.positions.resize(count(16, "position"));
  for (Vec2& x : p.positions) {
    x.x = f64();
    x.y = f64();
  }
  p.angles.resize(count(8, "angle"));
  for (double& a : p.angles) a = f64();
  p.box.L = f64();
  p.box.gamma = f64();
  p.mu = f64();
  p.contacts.resize(count(17, "contact"));
  for (Contact& c : p.contacts) {
    c.i = static_cast<std::int32_t>(u32());
    c.j = static_cast<std::int32_t>(u32());
    c.xi = f64();
    const std::size_t at = offset_;
    const std::uint8_t sliding = u8();
    if (sliding > 1) malformed(at, "contact sliding flag " + std::to_string(sliding));
    c.sliding = sliding == 1;
  }
  const std::size_t n_scalars = count(16, "scalar");
  for (std::size_t k = 0; k < n_scalars; ++k) {
    const std::size_t at = offset_;
    std::string name = str();
    const double value = f64();
    if (!r.scalars.emplace(name, value).second) malformed(at, "scalar '" + name + "' twice");
  }
  const std::size_t n_labels = count(16, "label");
  for (std::size_t k = 0; k < n_labels; ++k) {
    const std::size_t at = offset_;
    std::string name = str();
    std::string value = str();
    if (!r.labels.emplace(name, std::move(value)).second)
      malformed(at, "label '" + name + "' twice");
  }
  return r;
}

void ByteReader::expect_end() const {
  if (offset_ != bytes_.size())
    malformed(offset_, std::to_string(bytes_.size() - offset_) + " trailing bytes");
}

std::string record_to_bytes(const PackingRecord& r) {
  ByteWriter w;
  w.record(r);
  return w.take();
}

PackingRecord record_from_bytes(std::string_view bytes) {
  ByteReader in(bytes);
  PackingRecord r = in.record();
  in.expect_end();
  return r;
}

}  // namespace jamode
