#include "jamode/io/atomic_file.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "jamode/core/error.hpp"

namespace jamode {

namespace fs = std::filesystem;

void check_output_path(const std::string& path, bool overwrite) {
  if (path.empty()) throw OutputError("output path is empty");
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (fs::exists(status)) {
    if (fs::is_directory(status))
      throw OutputError("output path '" + path + "' is a directory");
    // Never replaced, even with --overwrite: the rename of an atomic write
    // would put a regular file in place of the device or pipe.
    if (!fs::is_regular_file(status))
      throw OutputError("output path '" + path +
                        "' is not a regular file (a pipe, socket or device)");
    if (!overwrite)
      throw OutputError("output file '" + path +
                        "' already exists (pass --overwrite to replace it)");
  }
  fs::path folder = fs::path(path).parent_path();
  if (folder.empty()) folder = ".";
  if (!fs::is_directory(folder, ec))
    throw OutputError("cannot write '" + path + "': folder '" + folder.string() +
                      (fs::exists(folder, ec) ? "' is not a directory" : "' does not exist"));
  if (::access(folder.c_str(), W_OK) != 0)
    throw OutputError("cannot write '" + path + "': folder '" + folder.string() +
                      "' is not writable");
}

void write_file_atomically(const std::string& path,
                           const std::function<void(std::ostream&)>& write) {
  const std::string temporary = path + ".partial-" + std::to_string(::getpid());
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) throw OutputError("cannot write '" + path + "': " + std::strerror(errno));
    try {
      write(out);
      out.flush();
    } catch (...) {
      out.close();
      std::remove(temporary.c_str());
      throw;
    }
    if (!out) {
      std::remove(temporary.c_str());
      throw OutputError("writing '" + path + "' failed");
    }
  }
  if (std::rename(temporary.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(temporary.c_str());
    throw OutputError("cannot move output into place at '" + path + "': " + why);
  }
}

}  // namespace jamode
