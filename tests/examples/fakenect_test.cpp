// SPDX-License-Identifier: BSD-3-Clause
// The fakenect dump format the examples write and check (issue 24): the Kinect v1's raw
// readings to depth and back, the dump's files and INDEX.txt, and a dump that is broken.
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <io/fakenect.hpp>
#include <support/catch.hpp>
#include <support/errors.hpp>

namespace io = handpose::io;
namespace fs = std::filesystem;
using handpose::test::message_of;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("handpose_fakenect_test_" + name);
  fs::remove_all(d);
  return d;
}

}  // namespace

TEST_CASE("KinectDisparity: raw readings to depth and back, no depth where there is none", "[io]") {
  const io::KinectDisparity k;
  int readings = 0;
  for (int r = 0; r < io::kinect_no_depth; ++r) {
    const double z = k.metres(static_cast<std::uint16_t>(r));
    if (!std::isfinite(z))
      continue;  // past the far end: 1 / z would be <= 0
    ++readings;
    REQUIRE(z > 0.0);
    REQUIRE(k.raw(z) == r);
  }
  CHECK(readings > 1000);
  CHECK(std::isnan(k.metres(io::kinect_no_depth)));
  CHECK(k.metres(0) == Approx(1.0 / 3.3309495161));  // the nearest reading, 0.30 m
  // The depth steps of a Kinect v1: about 9 mm apart at 1.8 m, 3 mm at 1 m.
  const std::uint16_t at18 = k.raw(1.8), at1 = k.raw(1.0);
  CHECK(k.metres(at18 + 1) - k.metres(at18) == Approx(0.0099).margin(0.001));
  CHECK(k.metres(at1 + 1) - k.metres(at1) == Approx(0.0031).margin(0.0005));
  for (const double bad : {0.0, -1.0, 0.1, 1e9, std::nan(""), HUGE_VAL})
    CHECK(k.raw(bad) == io::kinect_no_depth);
}

TEST_CASE("FakenectWriter and FakenectIndex: a dump written is read back as fakenect reads it",
          "[io]") {
  const fs::path dir = scratch("roundtrip");
  std::vector<std::uint16_t> raw(static_cast<std::size_t>(io::kinect_width) * io::kinect_height);
  for (std::size_t i = 0; i < raw.size(); ++i)
    raw[i] = static_cast<std::uint16_t>(i % 2048);
  {
    io::FakenectWriter w(dir);
    for (int f = 0; f < 3; ++f)
      w.write_depth(raw, f / 30.0);
    CHECK(w.frames() == 3);
    CHECK_THROWS_AS(w.write_depth(std::vector<std::uint16_t>(10), 0.0), std::invalid_argument);
  }
  io::FakenectIndex index(dir);
  for (int f = 0; f < 3; ++f) {
    const auto e = index.next();
    REQUIRE(e);
    CHECK(e->kind == 'd');
    CHECK(e->host_s == Approx(f / 30.0).margin(1e-6));
    CHECK(e->ticks == static_cast<std::uint32_t>(2'000'000 * f));  // the 60 MHz clock
    // The file: the one-line header, then the readings little-endian.
    std::ifstream in(dir / e->file, std::ios::binary);
    std::string header;
    std::getline(in, header);
    CHECK(header == "P5 640 480 65535");
    std::vector<unsigned char> bytes(2 * raw.size());
    in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    REQUIRE(in.gcount() == static_cast<std::streamsize>(bytes.size()));
    CHECK(bytes[2 * 2047] == 0xff);
    CHECK(bytes[2 * 2047 + 1] == 0x07);
  }
  CHECK_FALSE(index.next());
  fs::remove_all(dir);
}

TEST_CASE("FakenectIndex: a missing, short or misnamed file is named before fakenect reads it",
          "[io]") {
  const fs::path dir = scratch("broken");
  std::vector<std::string> names;
  {
    io::FakenectWriter w(dir);
    const std::vector<std::uint16_t> raw(static_cast<std::size_t>(io::kinect_width) *
                                         io::kinect_height);
    for (int f = 0; f < 3; ++f)
      names.push_back(w.write_depth(raw, f / 30.0));
  }
  fs::remove(dir / names[1]);
  std::ofstream(dir / names[2], std::ios::trunc) << "P5 640 480 65535\n";
  io::FakenectIndex index(dir);
  CHECK(index.next());
  CHECK(message_of([&] { (void)index.next(); }).find(names[1] + ": missing from the dump") !=
        std::string::npos);
  CHECK(message_of([&] {
          (void)index.next();
        }).find(names[2] + ": 17 bytes, a depth frame has 614417 (truncated?)") !=
        std::string::npos);

  std::ofstream(dir / "INDEX.txt", std::ios::trunc) << "not a file name\n";
  io::FakenectIndex bad(dir);
  CHECK(message_of([&] { (void)bad.next(); }).find("INDEX.txt line 1: 'not a file name'") !=
        std::string::npos);
  CHECK(message_of([&] {
          io::FakenectIndex none(dir / "nothing");
        }).find("no fakenect dump here") != std::string::npos);
  fs::remove_all(dir);
}
