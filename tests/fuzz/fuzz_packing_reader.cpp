// libFuzzer target for the packing reader: the bytes are a file given to
// read_packings, the function behind `jamode info` and every --input, and
// each packing read is measured as `info` measures it.
//
// The promise (docs/ROBUSTNESS.md) is that a file jamode cannot use is an
// InputError, the one exception read_packings documents. Anything else is a
// finding: a crash or sanitizer report, another exception (it escapes, and
// libFuzzer reports the abort), a hang past -timeout, memory past
// -rss_limit_mb, or an HDF5 object left open.
//
// The bytes go through a real file rather than an HDF5 file image so that
// the fuzzer runs the reader exactly as the commands do, from the path
// checks before H5Fopen onwards.
//
// HDF5 checksums its metadata (the 1.8 format jamode writes), so a mutated
// object header meets only the checksum check: that is how accidental
// damage looks, and how the test fuzzes. With JAMODE_FUZZ_CRAFTED=1 the
// custom mutator below also repairs the checksums of the superblock, the
// object headers and their continuation chunks after most mutations, as a
// crafted file would have them, so that damaged headers (attributes,
// datatypes, dataspaces, layouts, link and attribute indexes) reach HDF5's
// decoders. The fractal heaps and B-trees of dense storage keep their
// checksums stale. docs/ROBUSTNESS.md says what each way found.
#include <hdf5.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "jamode/analysis/measurements.hpp"
#include "jamode/core/error.hpp"
#include "jamode/io/packing_file.hpp"

namespace {

/// One file per process (libFuzzer's -jobs run processes side by side), in
/// $TMPDIR or /tmp. It is removed after each input; after a crash it is the
/// input that crashed, as libFuzzer's crash-* artifact is.
const std::string& input_path() {
  static const std::string path = [] {
    const char* dir = std::getenv("TMPDIR");
    return std::string(dir != nullptr && *dir != '\0' ? dir : "/tmp") + "/jamode-fuzz-" +
           std::to_string(static_cast<long>(getpid())) + ".h5";
  }();
  return path;
}

/// What the inputs came to, printed at exit, to see how deep the fuzzer
/// gets (a run in which every input is refused at the signature check
/// tests little).
struct Tally {
  unsigned long long inputs = 0, read = 0, packings = 0, refused = 0;
  ~Tally() {
    std::fprintf(stderr,
                 "fuzz_packing_reader: %llu inputs: %llu read as jamode files (%llu packings), "
                 "%llu refused with an InputError\n",
                 inputs, read, packings, refused);
  }
};
Tally tally;

// ------------------------------------------------- checksum repair (mutator)

// HDF5's metadata checksum (Jenkins' lookup3), exported by libhdf5 since
// 1.8.7 though not in its public headers; using it keeps the repaired
// checksums exactly HDF5's.
extern "C" std::uint32_t H5_checksum_metadata(const void* data, std::size_t len,
                                              std::uint32_t initval);

std::uint64_t little_endian(const std::uint8_t* p, std::size_t bytes) {
  std::uint64_t v = 0;
  for (std::size_t k = bytes; k-- > 0;) v = (v << 8) | p[k];
  return v;
}

void store_checksum(std::uint8_t* data, std::size_t begin, std::size_t end) {
  const std::uint32_t sum = H5_checksum_metadata(data + begin, end - begin, 0);
  for (std::size_t k = 0; k < 4; ++k) data[end + k] = static_cast<std::uint8_t>(sum >> (8 * k));
}

/// A continuation chunk of an object header, where a message points to it.
struct Chunk {
  std::uint64_t address, length;
  bool creation_order;  ///< its messages carry a creation order, as the header's do
};

/// A chunk of header messages [begin, end) of a version 2 object header:
/// collects the continuation messages (type 0x10: address and length of the
/// next chunk).
void find_continuations(const std::uint8_t* data, std::size_t begin, std::size_t end,
                        bool creation_order, std::size_t offset_bytes, std::size_t length_bytes,
                        std::vector<Chunk>& out) {
  const std::size_t header = creation_order ? 6 : 4;
  for (std::size_t q = begin; q + header <= end;) {
    const std::uint8_t type = data[q];
    const std::size_t size = static_cast<std::size_t>(little_endian(data + q + 1, 2));
    q += header;
    if (size > end - q) return;
    if (type == 0x10 && size >= offset_bytes + length_bytes)
      out.push_back({little_endian(data + q, offset_bytes),
                     little_endian(data + q + offset_bytes, length_bytes), creation_order});
    q += size;
  }
}

/// Recomputes the checksums of a version 2 or 3 superblock at offset 0, of
/// every version 2 object header ("OHDR") and of the continuation chunks
/// ("OCHK") their messages point to. Anything that does not parse is left
/// as it is.
void repair_checksums(std::uint8_t* data, std::size_t size) {
  static const std::uint8_t signature[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};
  std::size_t offset_bytes = 8, length_bytes = 8;
  if (size >= 12 && std::memcmp(data, signature, 8) == 0 && (data[8] == 2 || data[8] == 3)) {
    offset_bytes = data[9];
    length_bytes = data[10];
    const std::size_t end = 12 + 4 * offset_bytes;
    if (end + 4 <= size) store_checksum(data, 0, end);
  }
  if (offset_bytes == 0 || offset_bytes > 8 || length_bytes == 0 || length_bytes > 8) return;

  std::vector<Chunk> chunks;
  for (std::size_t pos = 0; pos + 7 <= size; ++pos) {
    if (std::memcmp(data + pos, "OHDR", 4) != 0 || data[pos + 4] != 2) continue;
    const std::uint8_t flags = data[pos + 5];
    std::size_t q = pos + 6;
    if (flags & 0x20) q += 16;  // access, modification, change and birth times
    if (flags & 0x10) q += 4;   // attribute storage phase change values
    const std::size_t width = std::size_t{1} << (flags & 3);
    if (q + width > size) continue;
    const std::uint64_t chunk = little_endian(data + q, width);
    q += width;
    if (chunk > size - q || size - q - chunk < 4) continue;
    const std::size_t end = q + static_cast<std::size_t>(chunk);
    find_continuations(data, q, end, (flags & 0x04) != 0, offset_bytes, length_bytes, chunks);
    store_checksum(data, pos, end);
  }
  // A chunk's messages may continue in further chunks (at most 64 are visited).
  for (std::size_t k = 0; k < chunks.size() && k < 64; ++k) {
    const Chunk c = chunks[k];
    if (c.address >= size || c.length < 8 || c.length > size - c.address) continue;
    const auto begin = static_cast<std::size_t>(c.address);
    const std::size_t end = begin + static_cast<std::size_t>(c.length) - 4;
    if (std::memcmp(data + begin, "OCHK", 4) != 0) continue;
    find_continuations(data, begin + 4, end, c.creation_order, offset_bytes, length_bytes, chunks);
    store_checksum(data, begin, end);
  }
}

}  // namespace

extern "C" size_t LLVMFuzzerMutate(std::uint8_t* data, size_t size, size_t max_size);

extern "C" size_t LLVMFuzzerCustomMutator(std::uint8_t* data, size_t size, size_t max_size,
                                          unsigned int seed) {
  static const bool crafted = [] {
    const char* v = std::getenv("JAMODE_FUZZ_CRAFTED");
    return v != nullptr && *v != '\0' && *v != '0';
  }();
  size = LLVMFuzzerMutate(data, size, max_size);
  // One mutation in four keeps its stale checksums: the checksum checks, and
  // what jamode says when they fail, are fuzzed too.
  if (crafted && seed % 4 != 0) repair_checksums(data, size);
  return size;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string& path = input_path();
  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (file == nullptr || std::fwrite(data, 1, size, file) != size || std::fclose(file) != 0) {
    std::perror(path.c_str());
    std::abort();  // not a finding, but nothing after this would test anything
  }
  ++tally.inputs;
  try {
    for (const jamode::PackingRecord& record : jamode::read_packings(path)) {
      (void)jamode::measure(record.packing);
      ++tally.packings;
    }
    ++tally.read;
  } catch (const jamode::InputError&) {
    ++tally.refused;  // the documented outcome for a file jamode cannot use
  }
  std::remove(path.c_str());
  // The reader's owners close every identifier they open, on every path.
  const ssize_t open = H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL);
  if (open != 0) {
    std::fprintf(stderr, "fuzz_packing_reader: %zd HDF5 objects left open\n", open);
    std::abort();
  }
  return 0;
}
