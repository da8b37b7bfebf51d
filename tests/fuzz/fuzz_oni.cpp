// SPDX-License-Identifier: BSD-3-Clause
// libFuzzer target: the OpenNI2 recording walk on arbitrary bytes must either say what the
// recording holds or throw std::exception naming the file: no crash, hang or undefined
// behaviour (.ci/run runs it).
#include <cstddef>
#include <cstdint>
#include <exception>
#include <sstream>
#include <string>

#include <io/oni.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  try {
    const handpose::io::OniContents c = handpose::io::scan_oni(in, size, "fuzz.oni");
    if (c.playable > c.frames || c.frames < 0)
      __builtin_trap();  // the walk counted what it did not see
  } catch (const std::exception&) {
    // a clear error is the right answer to a broken file
  }
  return 0;
}
