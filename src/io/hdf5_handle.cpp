#include "hdf5_handle.hpp"

#include <mutex>

namespace jamode::hdf5 {

void disable_error_printing() {
  static std::once_flag once;
  std::call_once(once, [] { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); });
}

namespace {

// H5Ewalk2 visits the stack from the innermost frame (where HDF5 detected
// the problem) outward when walking upward; that frame's description is the
// specific one ("truncated file ..."), the outer ones only say which API call
// failed.
herr_t keep_innermost(unsigned depth, const H5E_error2_t* entry, void* client) {
  if (depth == 0 && entry != nullptr && entry->desc != nullptr)
    *static_cast<std::string*>(client) = entry->desc;
  return 0;
}

}  // namespace

std::string error_stack_text() {
  std::string text;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, keep_innermost, &text);
  return text;
}

Datatype utf8_string_type(std::size_t size) {
  Datatype type(H5Tcopy(H5T_C_S1));
  if (!type) return type;
  const herr_t sized = H5Tset_size(type.get(), size == 0 ? H5T_VARIABLE : size);
  const herr_t encoded = H5Tset_cset(type.get(), H5T_CSET_UTF8);
  const herr_t padded = H5Tset_strpad(type.get(), H5T_STR_NULLTERM);
  if (sized < 0 || encoded < 0 || padded < 0) type.reset();
  return type;
}

PropertyList file_access_properties() {
  PropertyList fapl(H5Pcreate(H5P_FILE_ACCESS));
  if (!fapl) return fapl;
  if (H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_V18, H5F_LIBVER_LATEST) < 0 ||
      H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG) < 0)
    fapl.reset();
#if H5_VERSION_GE(1, 10, 7)
  // Keep HDF5's file locking, but do not fail on file systems without
  // flock() support (some network mounts), where it would refuse every open.
  if (fapl && H5Pset_file_locking(fapl.get(), true, true) < 0) fapl.reset();
#endif
  return fapl;
}

namespace {

thread_local std::string t_refused_external_link;

herr_t refuse_external_link(const char*, const char*, const char* file, const char* object,
                            unsigned*, hid_t, void*) {
  t_refused_external_link = std::string(file ? file : "") + ":" + (object ? object : "");
  return -1;
}

}  // namespace

PropertyList no_external_links(hid_t cls) {
  PropertyList access(H5Pcreate(cls));
  if (access && H5Pset_elink_cb(access.get(), refuse_external_link, nullptr) < 0) access.reset();
  return access;
}

std::string take_refused_external_link() {
  std::string link;
  link.swap(t_refused_external_link);
  return link;
}

std::optional<std::vector<hsize_t>> extent(hid_t space) {
  const int rank = H5Sget_simple_extent_ndims(space);
  if (rank < 0) return std::nullopt;
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  if (rank > 0 && H5Sget_simple_extent_dims(space, dims.data(), nullptr) < 0) return std::nullopt;
  return dims;
}

bool link_exists(hid_t location, const std::string& path) {
  static const PropertyList access = no_external_links(H5P_LINK_ACCESS);
  std::size_t end = 0;
  while (end != std::string::npos) {
    end = path.find('/', end + 1);
    const std::string prefix = path.substr(0, end);
    if (H5Lexists(location, prefix.c_str(), access.get()) <= 0) return false;
  }
  return true;
}

namespace {

herr_t collect_link(hid_t, const char* name, const H5L_info_t*, void* client) {
  static_cast<std::vector<std::string>*>(client)->emplace_back(name);
  return 0;
}

herr_t collect_attribute(hid_t, const char* name, const H5A_info_t*, void* client) {
  static_cast<std::vector<std::string>*>(client)->emplace_back(name);
  return 0;
}

}  // namespace

std::optional<std::vector<std::string>> link_names(hid_t group) {
  std::vector<std::string> names;
  hsize_t index = 0;
  if (H5Literate(group, H5_INDEX_NAME, H5_ITER_INC, &index, collect_link, &names) < 0)
    return std::nullopt;
  return names;
}

std::optional<std::vector<std::string>> attribute_names(hid_t object) {
  std::vector<std::string> names;
  hsize_t index = 0;
  if (H5Aiterate2(object, H5_INDEX_NAME, H5_ITER_INC, &index, collect_attribute, &names) < 0)
    return std::nullopt;
  return names;
}

std::string type_class_name(H5T_class_t type_class) {
  switch (type_class) {
    case H5T_INTEGER:
      return "integer";
    case H5T_FLOAT:
      return "float";
    case H5T_STRING:
      return "string";
    case H5T_COMPOUND:
      return "compound";
    case H5T_ENUM:
      return "enum";
    case H5T_ARRAY:
      return "array";
    case H5T_VLEN:
      return "variable-length sequence";
    case H5T_OPAQUE:
      return "opaque";
    case H5T_BITFIELD:
      return "bitfield";
    case H5T_REFERENCE:
      return "reference";
    case H5T_TIME:
      return "time";
    default:
      return "unknown";
  }
}

}  // namespace jamode::hdf5
