// RAII owners for HDF5 identifiers and the few schema-free HDF5 helpers that
// the packing file needs. Private to src/io: this is the only header that
// includes hdf5.h, and only .cpp files of the io module include it, so the
// rest of jamode never sees an hid_t.
//
// Ownership: every identifier returned by an HDF5 create/open/copy call is
// wrapped at once in the owner of its kind (File, Group, Dataset, ...), whose
// destructor calls the matching close function. The kind is part of the type
// (Owned<H5Dclose> is a Dataset), so a dataset can never be closed with
// H5Gclose by mistake. Predefined types (H5T_NATIVE_DOUBLE, ...) are never
// wrapped: they belong to the library.
//
// Error policy: these helpers return empty owners, false or std::nullopt on
// failure and never throw; the caller (packing_file.cpp) knows whether a
// failure is bad input (InputError) or failed output (OutputError) and which
// file, packing and field to name. error_stack_text() gives it HDF5's own
// explanation to append.
#pragma once

#include <hdf5.h>

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace jamode::hdf5 {

/// Unique owner of one HDF5 identifier, closed with `Close`.
template <herr_t (*Close)(hid_t)>
class Owned {
 public:
  Owned() noexcept = default;
  /// Takes ownership of `id`; a negative id (a failed HDF5 call) gives an empty owner.
  explicit Owned(hid_t id) noexcept : id_(id < 0 ? H5I_INVALID_HID : id) {}
  ~Owned() { reset(); }

  Owned(Owned&& other) noexcept : id_(other.release()) {}
  Owned& operator=(Owned&& other) noexcept {
    if (this != &other) {
      reset();
      id_ = other.release();
    }
    return *this;
  }
  Owned(const Owned&) = delete;
  Owned& operator=(const Owned&) = delete;

  hid_t get() const noexcept { return id_; }
  bool valid() const noexcept { return id_ >= 0; }
  explicit operator bool() const noexcept { return valid(); }

  /// Gives up ownership without closing.
  hid_t release() noexcept {
    const hid_t id = id_;
    id_ = H5I_INVALID_HID;
    return id;
  }

  /// Closes now, ignoring failure (destructors and error paths).
  void reset() noexcept {
    if (id_ >= 0) Close(id_);
    id_ = H5I_INVALID_HID;
  }

  /// Closes now and returns HDF5's status. Closing a file writes its final
  /// metadata, so a writer that wants to report a full disk must check this
  /// instead of relying on the destructor.
  herr_t close() noexcept {
    const herr_t status = id_ >= 0 ? Close(id_) : 0;
    id_ = H5I_INVALID_HID;
    return status;
  }

 private:
  hid_t id_ = H5I_INVALID_HID;
};

using File = Owned<H5Fclose>;
using Group = Owned<H5Gclose>;
using Dataset = Owned<H5Dclose>;
using Dataspace = Owned<H5Sclose>;
using Datatype = Owned<H5Tclose>;
using Attribute = Owned<H5Aclose>;
using PropertyList = Owned<H5Pclose>;

/// Turns off HDF5's automatic printing of its error stack to stderr, once per
/// process. jamode reports every failure through an exception that names the
/// file and field (with error_stack_text() appended), so the printed stack
/// would only repeat it as noise; doing it process-wide rather than per call
/// keeps it right when several writers and readers overlap.
void disable_error_printing();

/// HDF5's description of the innermost error on the current error stack
/// ("truncated file: eof = ...", "file signature not found"), or "" when the
/// stack is empty. Call it right after the failing call: every HDF5 API call
/// clears the stack.
std::string error_stack_text();

/// A UTF-8 string type with null termination: fixed-length of `size` bytes
/// (including the terminator), or variable-length when `size` is 0.
Datatype utf8_string_type(std::size_t size);

/// File access properties used for every jamode file: the 1.8 object format
/// or newer (dense attribute storage, so a packing may carry any number of
/// scalars and labels) and a strong close degree (closing the file closes
/// every object in it, so commit() really releases the file before renaming),
/// and file locking that is skipped where the file system cannot lock.
PropertyList file_access_properties();

/// Access properties for groups and datasets (and links, H5P_LINK_ACCESS)
/// that refuse to follow external links: opening a path that leads through
/// one, even behind a soft link, fails instead of opening the file the link
/// names (which could be anything, a pipe that never answers included).
/// `cls` is H5P_GROUP_ACCESS, H5P_DATASET_ACCESS or H5P_LINK_ACCESS.
PropertyList no_external_links(hid_t cls);

/// The external link the last failed open refused to follow on this thread,
/// as "file:object" ("" if none), and clears it.
std::string take_refused_external_link();

/// Current extent of a dataspace: {} for a scalar space, std::nullopt on failure.
std::optional<std::vector<hsize_t>> extent(hid_t space);

/// True if every component of the relative path `path` ("contacts/xi") exists
/// as a link below `location`. Unlike a bare H5Lexists, a missing
/// intermediate group gives false rather than an error. External links are
/// not followed (an intermediate one gives false).
bool link_exists(hid_t location, const std::string& path);

/// Names of the links in a group, in increasing name order.
std::optional<std::vector<std::string>> link_names(hid_t group);

/// Names of the attributes of an object, in increasing name order.
std::optional<std::vector<std::string>> attribute_names(hid_t object);

/// "integer", "float", "string", "compound", ... for messages.
std::string type_class_name(H5T_class_t type_class);

}  // namespace jamode::hdf5
