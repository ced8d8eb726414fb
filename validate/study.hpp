// The parts every validation study program shares: its context (scale,
// output folder, the checks it has made), a checked claim, printf-style
// formatting and the CSV files it writes (validate/cross_check.cpp and
// validate/failure_atlas.cpp).
#pragma once

#include <chrono>
#include <cstdarg>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace jamode::study {

using Clock = std::chrono::steady_clock;
inline double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

struct Context {
  std::string study;  ///< the program's name: its CSV files are <study>_<name>.csv
  bool quick = false;
  std::string out_dir;  ///< empty: no files
  int failed_checks = 0;
  int checks = 0;
};

/// A claim the study makes, checked where it is measured.
inline void check(Context& ctx, bool ok, const std::string& claim) {
  ++ctx.checks;
  if (!ok) ++ctx.failed_checks;
  std::printf("  check %-6s %s\n", ok ? "ok" : "FAILED", claim.c_str());
  std::fflush(stdout);
}

inline std::string format(const char* f, ...) __attribute__((format(printf, 1, 2)));
inline std::string format(const char* f, ...) {
  va_list args, again;
  va_start(args, f);
  va_copy(again, args);
  const int n = std::vsnprintf(nullptr, 0, f, args);
  va_end(args);
  std::string out(n > 0 ? static_cast<std::size_t>(n) : 0, '\0');
  if (n > 0) std::vsnprintf(out.data(), out.size() + 1, f, again);
  va_end(again);
  return out;
}

struct FileError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// One CSV file of the study, OUT_DIR/<study>_<name>.csv (nothing is
/// written without --out). Every row is flushed, so a stopped run keeps
/// the rows it has.
class Csv {
 public:
  Csv(const Context& ctx, const std::string& name, const std::string& header) {
    if (ctx.out_dir.empty()) return;
    path_ = ctx.out_dir + "/" + ctx.study + "_" + name + ".csv";
    file_ = std::fopen(path_.c_str(), "w");
    if (!file_) throw FileError("cannot write " + path_);
    std::fprintf(file_, "%s\n", header.c_str());
  }
  Csv(const Csv&) = delete;
  Csv& operator=(const Csv&) = delete;
  ~Csv() {
    if (file_) std::fclose(file_);
  }
  void row(const std::string& line) {
    if (!file_) return;
    std::fprintf(file_, "%s\n", line.c_str());
    std::fflush(file_);
  }

 private:
  std::string path_;
  FILE* file_ = nullptr;
};

}  // namespace jamode::study
