// SPDX-License-Identifier: BSD-3-Clause
// The OpenNI2 recordings the examples write and check (issue 24): the records of a recording
// written by io::OniWriter read back by hand, a recording whole after every frame, and what
// io::scan_oni says of a broken one. That OpenNI2's own player plays it is checked end to end
// by the track_kinect_oni test.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

#include <io/oni.hpp>
#include <support/catch.hpp>
#include <support/errors.hpp>

namespace io = handpose::io;
namespace fs = std::filesystem;
using handpose::test::message_of;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / "handpose_oni_test";
  fs::create_directories(d);
  const fs::path f = d / name;
  fs::remove(f);
  return f;
}

std::string bytes_of(const fs::path& f) {
  std::ifstream in(f, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

void write_bytes(const fs::path& f, const std::string& b) {
  std::ofstream(f, std::ios::binary | std::ios::trunc).write(b.data(), static_cast<long>(b.size()));
}

template <class T>
T at(const std::string& b, std::size_t off) {
  T v{};
  REQUIRE(off + sizeof(T) <= b.size());
  std::memcpy(&v, b.data() + off, sizeof(T));
  return v;
}

/// A frame of w x h depths [mm] that differ from pixel to pixel and frame to frame.
std::vector<std::uint16_t> frame_of(int w, int h, int k) {
  std::vector<std::uint16_t> d(static_cast<std::size_t>(w * h));
  for (std::size_t i = 0; i < d.size(); ++i)
    d[i] = static_cast<std::uint16_t>(i % 7 == 0 ? 0 : 500 + (i * 13 + k * 101) % 3000);
  return d;
}

/// One record's place: type, node, the offset of its fields and of its payload, its sizes.
struct Rec {
  std::uint32_t type, node, fields, payload;
  std::size_t at;
};

std::vector<Rec> records_of(const std::string& b) {
  std::vector<Rec> out;
  for (std::size_t off = 24; off + 28 <= b.size();) {
    REQUIRE(b.compare(off, 4, std::string("NIR\0", 4)) == 0);
    const Rec r{at<std::uint32_t>(b, off + 4), at<std::uint32_t>(b, off + 8),
                at<std::uint32_t>(b, off + 12), at<std::uint32_t>(b, off + 16), off};
    out.push_back(r);
    off += r.fields + r.payload;
    if (r.type == io::oni::end)
      break;
  }
  return out;
}

}  // namespace

TEST_CASE("OniWriter: the records, read back by hand", "[io]") {
  const fs::path f = scratch("records.oni");
  const int w = 8, h = 6;
  {
    io::OniWriter oni(f, w, h, 7.0, 5.0);
    for (int k = 0; k < 3; ++k)
      oni.write_depth(frame_of(w, h, k), k / 30.0);
    CHECK(oni.frames() == 3);
  }
  const std::string b = bytes_of(f);
  CHECK(b.compare(0, 4, "NI10") == 0);
  CHECK(at<std::uint64_t>(b, 12) == 66667);  // the largest time stamp [us]
  const std::vector<Rec> recs = records_of(b);
  REQUIRE(recs.size() >= 5);
  CHECK(recs.front().type == io::oni::node_added);
  CHECK(recs.back().type == io::oni::end);
  CHECK(recs.back().at + recs.back().fields == b.size());  // nothing after the end
  // The node: "Depth", a depth generator, uncompressed, 3 frames from 0 to 66667 us.
  const std::size_t n = recs.front().at + 28;
  CHECK(at<std::uint32_t>(b, n) == 6);
  CHECK(b.compare(n + 4, 6, std::string("Depth\0", 6)) == 0);
  CHECK(at<std::uint32_t>(b, n + 10) == io::oni::depth_node_type);
  CHECK(at<std::uint32_t>(b, n + 14) == io::oni::codec_none);
  CHECK(at<std::uint32_t>(b, n + 18) == 3);
  CHECK(at<std::uint64_t>(b, n + 22) == 0);
  CHECK(at<std::uint64_t>(b, n + 30) == 66667);
  // The field of view of the focal lengths [rad].
  bool fov = false;
  for (const Rec& r : recs) {
    if (r.type != io::oni::general_property ||
        b.compare(r.at + 32, 6, std::string("xnFOV\0", 6)) != 0)
      continue;
    fov = true;
    CHECK(at<std::uint32_t>(b, r.at + 38) == 16);
    CHECK(at<double>(b, r.at + 42) == Approx(2.0 * std::atan(4.0 / 7.0)));
    CHECK(at<double>(b, r.at + 50) == Approx(2.0 * std::atan(3.0 / 5.0)));
  }
  CHECK(fov);
  // Each frame: its time stamp, its number from 1, its depths as written, little-endian.
  int k = 0;
  for (const Rec& r : recs) {
    if (r.type != io::oni::new_data)
      continue;
    CHECK(r.node == 1);
    CHECK(at<std::uint64_t>(b, r.at + 28) ==
          static_cast<std::uint64_t>(std::llround(k / 30.0 * 1e6)));
    CHECK(at<std::uint32_t>(b, r.at + 36) == static_cast<std::uint32_t>(k + 1));
    REQUIRE(r.payload == static_cast<std::uint32_t>(2 * w * h));
    const auto want = frame_of(w, h, k);
    std::vector<std::uint16_t> got(want.size());
    std::memcpy(got.data(), b.data() + r.at + r.fields, r.payload);
    CHECK(got == want);
    ++k;
  }
  CHECK(k == 3);
  const io::OniContents c = io::scan_oni(f);
  CHECK(c.width == w);
  CHECK(c.height == h);
  CHECK(c.frames == 3);
  CHECK(c.playable == 3);
  CHECK(c.declared == 3);
  CHECK(c.problem.empty());
}

TEST_CASE("OniWriter: the recording is whole after every frame", "[io]") {
  const fs::path f = scratch("whole.oni");
  io::OniWriter oni(f, 4, 3, 3.0, 3.0);
  for (int k = 1; k <= 4; ++k) {
    oni.write_depth(frame_of(4, 3, k), k);
    const io::OniContents c = io::scan_oni(f);  // the writer still open, as after a kill
    CHECK(c.frames == k);
    CHECK(c.declared == k);
    CHECK(c.problem.empty());
  }
  // A frame of another size is refused and the recording stays as it was.
  CHECK(message_of([&] { oni.write_depth(frame_of(4, 4, 0), 9.0); }) ==
        f.string() + ": a frame of 16 depths in a 4 x 3 recording");
  CHECK(io::scan_oni(f).frames == 4);
  CHECK(io::scan_oni(f).problem.empty());
}

TEST_CASE("OniWriter: bad sizes and paths are refused with the file's name", "[io]") {
  const fs::path f = scratch("bad.oni");
  CHECK(message_of([&] { io::OniWriter(f, 0, 3, 1.0, 1.0); }) ==
        f.string() + ": cannot record a 0 x 3 depth stream");
  CHECK(message_of([&] { io::OniWriter(f, 4000, 4000, 1.0, 1.0); }) ==
        f.string() + ": cannot record a 4000 x 4000 depth stream");
  CHECK(message_of([&] { io::OniWriter(f, 4, 3, std::nan(""), 1.0); }) ==
        f.string() + ": cannot record a 4 x 3 depth stream");
  CHECK(!fs::exists(f));
  const fs::path nowhere = fs::temp_directory_path() / "handpose_no_such_dir" / "x.oni";
  CHECK(message_of([&] { io::OniWriter(nowhere, 4, 3, 1.0, 1.0); }) ==
        nowhere.string() + ": cannot write");
}

TEST_CASE("scan_oni: what a broken recording is told as", "[io]") {
  const fs::path good = scratch("good.oni");
  {
    io::OniWriter oni(good, 4, 3, 3.0, 3.0);
    for (int k = 0; k < 5; ++k)
      oni.write_depth(frame_of(4, 3, k), k / 30.0);
  }
  const std::string b = bytes_of(good);
  const std::vector<Rec> recs = records_of(b);
  std::vector<Rec> frames;
  for (const Rec& r : recs)
    if (r.type == io::oni::new_data)
      frames.push_back(r);
  REQUIRE(frames.size() == 5);
  const fs::path f = scratch("broken.oni");
  const auto scan = [&](const std::string& bytes) {
    write_bytes(f, bytes);
    return io::scan_oni(f);
  };

  SECTION("cut inside the fourth frame: three whole frames, and where it ends") {
    const io::OniContents c = scan(b.substr(0, frames[3].at + 40));
    CHECK(c.frames == 3);
    CHECK(c.playable == 3);
    CHECK(c.problem == "a depth frame is cut short at byte " + std::to_string(frames[3].at) +
                           " after 3 whole frame(s) (truncated?)");
  }
  SECTION("cut inside a record's header") {
    const io::OniContents c = scan(b.substr(0, frames[2].at + 10));
    CHECK(c.frames == 2);
    CHECK(c.problem == "a record's header is cut short at byte " + std::to_string(frames[2].at) +
                           " after 2 whole frame(s) (truncated?)");
  }
  SECTION("cut after a whole frame: no end record") {
    const io::OniContents c =
        scan(b.substr(0, frames[1].at + frames[1].fields + frames[1].payload));
    CHECK(c.frames == 2);
    CHECK(c.problem == "no end record after 2 whole frame(s) (the recording was not closed?)");
  }
  SECTION("bytes that are not a record") {
    std::string x = b;
    x[frames[2].at] = 'X';
    const io::OniContents c = scan(x);
    CHECK(c.frames == 2);
    CHECK(c.problem == "no record at byte " + std::to_string(frames[2].at) +
                           " after 2 whole frame(s) (truncated?)");
  }
  SECTION("no cropping property (a recording of OpenNI2's DummyDevice): nothing plays") {
    std::string x = b;
    const std::size_t p = x.find("xnCropping");
    REQUIRE(p != std::string::npos);
    x[p + 9] = 'X';
    const io::OniContents c = scan(x);
    CHECK(c.frames == 5);
    CHECK(c.playable == 0);
    CHECK(c.problem.find("no xnCropping property") == 0);
  }
  SECTION("a node that says more frames than it holds") {
    std::string x = b;
    const std::uint32_t six = 6;
    std::memcpy(x.data() + recs.front().at + 28 + 18, &six, 4);
    const io::OniContents c = scan(x);
    CHECK(c.frames == 5);
    CHECK(c.declared == 6);
    CHECK(c.problem == "says it holds 6 depth frames and holds 5");
  }
  SECTION("not a recording, or too short for its header") {
    CHECK(message_of([&] { scan("hello, world, this is not a recording"); }) ==
          f.string() + ": not an OpenNI2 recording (no \"NI10\" header)");
    CHECK(message_of([&] { scan(b.substr(0, 10)); }) ==
          f.string() + ": not an OpenNI2 recording (10 bytes, less than its header)");
    CHECK(message_of([&] { (void)io::scan_oni(f.string() + ".missing"); }) ==
          f.string() + ".missing: cannot read");
  }
}
