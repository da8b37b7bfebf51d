// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
// track_kinect's one error path: a failure carries its line and its exit code up to main, which
// finishes the outputs of the frames processed so far before it prints the line.
#pragma once

#include <exception>
#include <new>
#include <stdexcept>
#include <string>

namespace track_kinect {

/// The exit codes (documented in --help).
enum ExitCode : int {
  exit_ok = 0,             ///< every frame processed, or stopped by SIGINT / SIGTERM
  exit_io = 1,             ///< an input could not be read or an output written
  exit_usage = 2,          ///< the command line is wrong: an option, a value, a setting
  exit_out_of_memory = 3,  ///< memory ran out
  exit_internal = 4,       ///< the library failed unexpectedly (a bug: please report it)
};

/// A failure that ends the run: `what()` is the line to print (naming the input and the reason).
class Failure : public std::runtime_error {
 public:
  Failure(const std::string& line, int code) : std::runtime_error(line), code_(code) {}
  [[nodiscard]] int code() const { return code_; }

 private:
  int code_;
};

/// Ends the run with `msg` and `code` (thrown, so that main writes what it has first).
[[noreturn]] inline void die(const std::string& msg, int code = exit_usage) {
  throw Failure(msg, code);
}

/// The exception in flight as a Failure; `context` (the frame, the file) prefixes what the
/// library or the allocator said.
inline Failure as_failure(const std::exception_ptr& e, const std::string& context) {
  const std::string prefix = context.empty() ? "" : context + ": ";
  try {
    std::rethrow_exception(e);
  } catch (const Failure& f) {
    return f;
  } catch (const std::bad_alloc&) {
    return Failure(prefix + "out of memory", exit_out_of_memory);
  } catch (const std::exception& x) {
    return Failure(prefix + x.what(), exit_internal);
  } catch (...) {
    return Failure(prefix + "unknown error", exit_internal);
  }
}

}  // namespace track_kinect
