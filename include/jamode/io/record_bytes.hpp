// A packing record as bytes, for messages between processes (jamode-mpi).
//
// The writer process of an MPI ensemble receives each finished packing from
// the process that computed it and writes it with the same PackingWriter as
// the threaded run, so the bytes must carry the record exactly: every double
// travels as its 64 bits (NaN payloads and signed zeros included), every
// string and container with its length. Integers are written little-endian
// whatever the host, so two machines of different byte order agree.
//
// Layout (u64: 8 bytes little-endian; f64: the IEEE 754 bits as a u64; str:
// u64 length then the bytes):
//   record  = "JMR1" str:id u64:seed str:protocol str:status packing
//             u64:n {str:name f64:value}^n        (scalars, in name order)
//             u64:n {str:name str:value}^n        (labels, in name order)
//   packing = u64:n f64^n                         (diameters)
//             u64:n {f64:x f64:y}^n               (positions)
//             u64:n f64^n                         (angles)
//             f64:L f64:gamma f64:mu
//             u64:n {u32:i u32:j f64:xi u8:sliding}^n   (contacts)
// A reader that meets a wrong tag, a length beyond the end or trailing bytes
// throws InputError naming the offset: it never guesses.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "jamode/io/packing_file.hpp"

namespace jamode {

/// Appends values to a byte string in the layout above.
class ByteWriter {
 public:
  void u8(std::uint8_t v) { bytes_.push_back(static_cast<char>(v)); }
  void u32(std::uint32_t v);
  void u64(std::uint64_t v);
  void f64(double v);  ///< the 64 bits of v, exactly
  void str(std::string_view s);
  /// The bytes of `t` as they are: a format's tag.
  void tag(std::string_view t) { bytes_.append(t.data(), t.size()); }
  void record(const PackingRecord& r);
  /// The bytes written so far (the writer is left empty).
  std::string take() { return std::move(bytes_); }

 private:
  std::string bytes_;
};

/// Reads values back in the order they were written. Every read past the end
/// throws InputError; it does not own the bytes, which must outlive it.
class ByteReader {
 public:
  explicit ByteReader(std::string_view bytes) : bytes_(bytes) {}
  std::uint8_t u8();
  std::uint32_t u32();
  std::uint64_t u64();
  double f64();
  std::string str();
  /// Reads a tag; throws InputError ("no <what> tag (expected "<t>")")
  /// unless the next bytes are `t`.
  void expect_tag(std::string_view t, const std::string& what);
  PackingRecord record();
  /// Throws InputError unless every byte has been read.
  void expect_end() const;

 private:
  /// The next n bytes (throws InputError naming `what` if fewer are left).
  std::string_view take(std::size_t n, const char* what);
  /// A count of items of at least `item_bytes` each, checked against what is left.
  std::size_t count(std::size_t item_bytes, const char* what);
  std::string_view bytes_;
  std::size_t offset_ = 0;
};

/// One record alone as bytes, and back (trailing bytes are an error).
std::string record_to_bytes(const PackingRecord& r);
PackingRecord record_from_bytes(std::string_view bytes);

}  // namespace jamode
