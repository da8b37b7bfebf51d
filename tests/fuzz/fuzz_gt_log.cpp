// SPDX-License-Identifier: BSD-3-Clause
// libFuzzer target: the gt.log reader on arbitrary bytes must either return a pose or throw
// std::exception naming the line: no crash, hang or undefined behaviour (.ci/run runs it).
#include <cstddef>
#include <cstdint>
#include <exception>
#include <sstream>
#include <string>

#include <io/gt_log.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  try {
    (void)handpose::io::parse_gt_log_pair(in, "fuzz", 0, 1);
  } catch (const std::exception&) {
    // a clear error is the right answer to a broken file
  }
  return 0;
}
