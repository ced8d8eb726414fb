// Writing a text file so that readers see either nothing or the whole file.
//
// The content goes to a temporary file beside the target, which is renamed
// onto the target only after every byte was written and flushed. A failure
// (or a kill) midway leaves no partial output file behind.
#pragma once

#include <functional>
#include <ostream>
#include <string>

namespace jamode {

/// Throws OutputError naming the path if it cannot be written.
void write_file_atomically(const std::string& path,
                           const std::function<void(std::ostream&)>& write);

/// Throws OutputError if `path` exists and `overwrite` is false, or if its
/// folder does not exist or is not writable.
void check_output_path(const std::string& path, bool overwrite);

}  // namespace jamode
