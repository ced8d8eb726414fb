// jamode's error hierarchy.
//
// Library code throws; only main() turns errors into exit codes:
//   ConfigError / InputError -> exit 2 (bad usage or bad input)
//   everything else          -> exit 1 (runtime failure)
// Messages name the offending field or file and the value seen, so a user can
// act on them without reading the source.
#pragma once

#include <stdexcept>
#include <string>

namespace jamode {

/// Base of every error jamode throws on purpose.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// An option or parameter outside its valid range ("N must be even (got 7)").
class ConfigError : public Error {
 public:
  using Error::Error;
};

/// An input file that is missing, unreadable, truncated or of the wrong schema.
class InputError : public Error {
 public:
  using Error::Error;
};

/// Failure writing output (unwritable path, disk full).
class OutputError : public Error {
 public:
  using Error::Error;
};

/// A numerical integration that could not proceed (solver flag, divergence).
class IntegrationError : public Error {
 public:
  using Error::Error;
};

}  // namespace jamode
