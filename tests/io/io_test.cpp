// SPDX-License-Identifier: BSD-3-Clause
// The examples' readers (examples/io/): PNG, depth images, PLY and PCD, on real files and on
// broken ones.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include <common/manifest.hpp>
#include <io/depth.hpp>
#include <io/pcd.hpp>
#include <io/ply.hpp>
#include <io/png.hpp>
#include <support/catch.hpp>
#include <support/data.hpp>

namespace io = handpose::io;
namespace ht = handpose::test;

namespace {

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("handpose_io_" + name)).string();
}

void write_bytes(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

// Sets a chunk's CRC again after its body was edited (the chunk starting at `pos`).
void fix_crc(std::vector<std::uint8_t>& png, std::size_t pos) {
  const std::uint32_t len = io::detail::be32(png.data() + pos);
  const std::uint32_t crc = io::detail::crc32(std::span(png).subspan(pos + 4, len + 4));
  for (int k = 0; k < 4; ++k)
    png[pos + 8 + len + static_cast<std::size_t>(k)] =
        static_cast<std::uint8_t>(crc >> (24 - 8 * k));
}

}  // namespace

TEST_CASE("PNG: the real depth frames decode to the values SOURCES.md gives", "[io][real]") {
  const io::Image nyu = io::read_png(ht::real_data("nyu_hand/depth_1_0000001.png"));
  REQUIRE(nyu.width == 640);
  REQUIRE(nyu.height == 480);
  REQUIRE(nyu.channels == 3);
  REQUIRE(nyu.bit_depth == 8);
  int plateau = 0, lo = 1 << 30, hi = 0;
  for (int v = 0; v < nyu.height; ++v) {
    for (int u = 0; u < nyu.width; ++u) {
      CHECK(nyu.at(u, v, 0) == 0);
      const int mm = nyu.at(u, v, 1) * 256 + nyu.at(u, v, 2);
      plateau += mm == 2001 ? 1 : 0;
      lo = std::min(lo, mm);
      hi = std::max(hi, mm);
    }
  }
  CHECK(plateau == 187127);
  CHECK(lo == 731);
  CHECK(hi == 2001);

  const io::Image tum = io::read_png(ht::real_data("open3d_testdata/TUM_depth.png"));
  REQUIRE(tum.channels == 1);
  REQUIRE(tum.bit_depth == 16);
  CHECK(std::count_if(tum.samples.begin(), tum.samples.end(), [](auto s) { return s != 0; }) ==
        248250);
  const io::Image person = io::read_png(ht::real_data("open3d_testdata/depth.png"));
  std::uint16_t plo = 65535, phi = 0;
  for (const auto s : person.samples) {
    if (s != 0) {
      plo = std::min(plo, s);
      phi = std::max(phi, s);
    }
  }
  CHECK(plo == 649);
  CHECK(phi == 2485);
}

TEST_CASE("PNG: what encode_png writes decodes to the same pixels", "[io]") {
  for (const int channels : {1, 3}) {
    const int w = 301, h = 230;  // more than one stored block
    std::vector<std::uint8_t> px(static_cast<std::size_t>(w * h * channels));
    for (std::size_t i = 0; i < px.size(); ++i)
      px[i] = static_cast<std::uint8_t>((i * 7919u) >> 3);
    const io::Image back = io::decode_png(io::encode_png(w, h, channels, px));
    REQUIRE(back.width == w);
    REQUIRE(back.height == h);
    REQUIRE(back.channels == channels);
    REQUIRE(back.samples.size() == px.size());
    CHECK(std::equal(px.begin(), px.end(), back.samples.begin()));
  }
  CHECK_THROWS_AS(io::encode_png(4, 4, 3, std::vector<std::uint8_t>(10)), std::invalid_argument);
}

TEST_CASE("PNG: broken files give one clear error naming the file", "[io][edge]") {
  const std::vector<std::uint8_t> good = io::encode_png(8, 4, 1, std::vector<std::uint8_t>(32, 9));
  const auto fails_with = [](const std::vector<std::uint8_t>& bytes, const std::string& what) {
    const std::string path = temp_path("broken.png");
    write_bytes(path, bytes);
    CHECK_THROWS_WITH(io::read_png(path), Contains(path) && Contains(what));
  };
  fails_with({'n', 'o', 't', ' ', 'p', 'n', 'g', '!', 0, 0}, "not a PNG");
  fails_with(std::vector<std::uint8_t>(good.begin(), good.begin() + 40), "truncated");
  std::vector<std::uint8_t> corrupt = good;
  corrupt[45] ^= 0xff;  // inside IDAT
  fails_with(corrupt, "CRC");
  std::vector<std::uint8_t> interlaced = good;
  interlaced[8 + 8 + 12] = 1;  // IHDR's interlace byte
  fix_crc(interlaced, 8);
  fails_with(interlaced, "interlaced");
  std::vector<std::uint8_t> four_bit = good;
  four_bit[8 + 8 + 8] = 4;  // bit depth
  fix_crc(four_bit, 8);
  fails_with(four_bit, "bit depth");
  CHECK_THROWS_WITH(io::read_png(temp_path("does_not_exist.png")), Contains("cannot open"));
}

TEST_CASE("depth images back-project as SOURCES.md says", "[io][real]") {
  io::DepthParams p;
  p.encoding = io::DepthEncoding::nyu;
  p.intrinsics = {588.036865, 587.075073, 320.0, 240.0};
  p.max_depth = 2.0;  // the 2001 mm plateau is no depth
  const auto cloud =
      io::depth_to_cloud(io::read_png(ht::real_data("nyu_hand/depth_1_0000001.png")), p);
  REQUIRE(cloud.points.size() == 640u * 480u);
  std::size_t finite = 0;
  float zlo = 10.0f, zhi = 0.0f;
  for (const auto& q : cloud.points) {
    if (!q.allFinite())
      continue;
    ++finite;
    zlo = std::min(zlo, q.z());
    zhi = std::max(zhi, q.z());
  }
  CHECK(finite == 120073);
  CHECK(zlo == Approx(0.731f));
  CHECK(zhi == Approx(1.996f));
  // Pixel (u, v) = (100, 50) of an all-1000 mm image: x = (100 - cx) z / fx, y down.
  io::Image flat{.width = 200,
                 .height = 100,
                 .channels = 1,
                 .bit_depth = 16,
                 .samples = std::vector<std::uint16_t>(20000, 1000)};
  const auto c = io::depth_to_cloud(flat, {.intrinsics = {500, 400, 100, 40}, .scale = 0.001});
  const Eigen::Vector3f q = c.points[50 * 200 + 100];
  CHECK(q.x() == Approx(0.0f).margin(1e-6));
  CHECK(q.y() == Approx(10.0f / 400.0f));
  CHECK(q.z() == Approx(1.0f));
  // The wrong encoding for the image says so.
  p.encoding = io::DepthEncoding::u16;
  CHECK_THROWS_WITH(
      io::depth_to_cloud(io::read_png(ht::real_data("nyu_hand/depth_1_0000001.png")), p),
      Contains("nyu"));
  // An 8-bit grey image is no 16-bit depth (128 would be a wall at 0.128 m).
  io::Image grey8 = flat;
  grey8.bit_depth = 8;
  grey8.samples.assign(20000, 128);
  CHECK_THROWS_WITH(io::depth_to_cloud(grey8, {}), Contains("u16 depth needs 16-bit samples"));
  // Intrinsics and scales that are not finite, and an empty depth range, are refused.
  const double inf = std::numeric_limits<double>::infinity();
  for (const io::DepthParams bad :
       {io::DepthParams{.intrinsics = {inf, 525, 319.5, 239.5}},
        io::DepthParams{.intrinsics = {525, 525, std::nan(""), 239.5}},
        io::DepthParams{.scale = inf}, io::DepthParams{.min_depth = 1.0, .max_depth = 1.0},
        io::DepthParams{.max_depth = -1.0}})
    CHECK_THROWS_AS(io::depth_to_cloud(flat, bad), std::invalid_argument);
}

TEST_CASE("PLY: ASCII, little- and big-endian round trips", "[io]") {
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 500; ++i)
    pts.emplace_back(0.001f * static_cast<float>(i), -0.37f * static_cast<float>(i % 7),
                     1.5f + 1e-4f * static_cast<float>(i));
  for (const auto f : {io::PlyFormat::ascii, io::PlyFormat::binary_little_endian,
                       io::PlyFormat::binary_big_endian}) {
    const std::string path = temp_path("round.ply");
    io::write_ply(path, pts, f);
    const auto back = io::read_ply(path);
    REQUIRE(back.size() == pts.size());
    for (std::size_t i = 0; i < pts.size(); ++i)
      REQUIRE(back[i] == pts[i]);
  }
  // Holes (NaN) and infinities come back as written, in every format, and the coloured
  // writer's file reads back too.
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  std::vector<Eigen::Vector3f> holes = {{nan, nan, nan}, {0.5f, -inf, inf}, {1e-30f, -0.0f, 3e38f}};
  const auto same = [](const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
    for (int k = 0; k < 3; ++k) {
      if (!(a[k] == b[k] || (std::isnan(a[k]) && std::isnan(b[k]))))
        return false;
    }
    return true;
  };
  for (const auto f : {io::PlyFormat::ascii, io::PlyFormat::binary_little_endian,
                       io::PlyFormat::binary_big_endian}) {
    const std::string path = temp_path("holes.ply");
    io::write_ply(path, holes, f);
    const auto back = io::read_ply(path);
    REQUIRE(back.size() == holes.size());
    for (std::size_t i = 0; i < holes.size(); ++i)
      CHECK(same(back[i], holes[i]));
  }
  // A full disk is an error, not a file that ends early.
  CHECK_THROWS_WITH(io::write_ply("/dev/full", holes), Contains("/dev/full: write failed"));
  CHECK_THROWS_WITH(io::write_ply_colored("/dev/full", holes, {{1, 2, 3}, {4, 5, 6}, {7, 8, 9}}),
                    Contains("/dev/full: write failed"));
  CHECK_THROWS_WITH(io::write_png("/dev/full", 2, 2, 1, std::vector<std::uint8_t>(4, 0)),
                    Contains("/dev/full: cannot write"));
  const std::string coloured = temp_path("coloured.ply");
  io::write_ply_colored(coloured, holes, {{1, 2, 3}, {4, 5, 6}, {7, 8, 9}});
  const auto back = io::read_ply(coloured);
  REQUIRE(back.size() == holes.size());
  for (std::size_t i = 0; i < holes.size(); ++i)
    CHECK(same(back[i], holes[i]));
}

TEST_CASE("PLY: x y z found among other properties and elements", "[io]") {
  const std::string path = temp_path("mixed.ply");
  write_text(path,
             "ply\r\nformat ascii 1.0\r\ncomment made by hand\r\nelement vertex 2\r\n"
             "property uchar red\r\nproperty double z\r\nproperty double x\r\nproperty float y\r\n"
             "element face 1\r\nproperty list uchar int vertex_indices\r\nend_header\r\n"
             "255 3.5 1.25 -2\r\n0 4.5 2.25 -3\r\n3 0 1 1\r\n");
  const auto pts = io::read_ply(path);
  REQUIRE(pts.size() == 2);
  CHECK(pts[0] == Eigen::Vector3f(1.25f, -2.0f, 3.5f));
  CHECK(pts[1] == Eigen::Vector3f(2.25f, -3.0f, 4.5f));
  // The same in binary big-endian with a list before the vertices.
  std::string bin =
      "ply\nformat binary_big_endian 1.0\nelement tag 1\nproperty list uchar short ids\n"
      "element vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
      "property ushort extra\nend_header\n";
  bin += std::string("\x02\x00\x01\x00\x02", 5);
  const auto be = [](float v) {
    std::uint32_t u;
    std::memcpy(&u, &v, 4);
    return std::string{static_cast<char>(u >> 24), static_cast<char>(u >> 16),
                       static_cast<char>(u >> 8), static_cast<char>(u)};
  };
  bin += be(0.5f) + be(-1.5f) + be(2.0f) + std::string("\x00\x07", 2);
  write_text(path, bin);
  const auto one = io::read_ply(path);
  REQUIRE(one.size() == 1);
  CHECK(one[0] == Eigen::Vector3f(0.5f, -1.5f, 2.0f));
}

TEST_CASE("PLY: the 3DMatch scan reads whole", "[io][real]") {
  const auto pts = io::read_ply(ht::real_data("3dmatch_redkitchen/cloud_bin_0.ply"));
  CHECK(pts.size() == 258342);
  CHECK(std::all_of(pts.begin(), pts.end(), [](const auto& p) { return p.allFinite(); }));
}

TEST_CASE("PLY: broken files give one clear error naming the file", "[io][edge]") {
  const std::string path = temp_path("broken.ply");
  const auto fails_with = [&](const std::string& text, const std::string& what) {
    write_text(path, text);
    CHECK_THROWS_WITH(io::read_ply(path), Contains(path) && Contains(what));
  };
  const std::string head =
      "ply\nformat binary_little_endian 1.0\nelement vertex 2\n"
      "property float x\nproperty float y\nproperty float z\nend_header\n";
  fails_with("PLY?\n", "not a PLY");
  fails_with("ply\nformat ascii 1.0\nelement vertex 1\n", "end_header");
  fails_with(head + std::string(12, '\0'), "more than the file holds");
  fails_with(
      "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\n"
      "property float y\nproperty float z\nelement face 1\nproperty list uchar int idx\n"
      "end_header\n" +
          std::string(12, '\0') + std::string("\x03\x00\x00\x00\x00", 5),
      "ends early");  // the face's list is cut
  fails_with(
      "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\n"
      "property float y\nproperty float z\nend_header\n" +
          std::string(24, '\0'),
      "more than the file holds");  // no 48 GB allocation
  fails_with(
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
      "end_header\n1 2\n",
      "x y z");
  fails_with(
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty int x\nproperty int y\n"
      "property int z\nend_header\n1 2 3\n",
      "float or double");
  fails_with("ply\nformat ebcdic 1.0\nelement vertex 0\nend_header\n", "unknown format");
  fails_with("ply\nformat ascii 1.0\nelement face 0\nend_header\n", "no vertex");
  fails_with(
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n1 2\n",
      "more than the file holds");
  fails_with(
      "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n1 2 3 4\n          \n",
      "ends early");
  // ASCII numbers are read whole: a word is no number, and the error names its line.
  const std::string ascii_head =
      "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n";
  fails_with(ascii_head + "1 2 3\n4 abc 6\n",
             "line 9: expected a number in element vertex, not 'abc'");
  fails_with(ascii_head + "1 2 3\n4 5 6x\n", "not '6x'");
  // A list count is a whole number the rest of the file could hold (1e30 is not cast).
  const std::string list_head =
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int idx\nend_header\n1 2 3\n";
  fails_with(list_head + "1e30 0 1 2\n", "expected a list count in element face, not '1e30'");
  fails_with(list_head + "-3 0 1 2\n", "expected a list count");
  fails_with(list_head + "99999999999 0 1 2\n", "is more than the file holds");
  // Counts past what the file holds are refused for every element, not only the vertices.
  fails_with(
      "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\n"
      "property float y\nproperty float z\nelement face 18446744073709551615\n"
      "property list uchar int idx\nend_header\n" +
          std::string(16, '\0'),
      "element face: count 18446744073709551615 is more than the file holds");
}

TEST_CASE("PLY: an element without properties is skipped whatever its count", "[io][edge]") {
  // 2^64 - 1 items of no bytes: nothing to read, not 2^64 turns of a loop.
  const std::string path = temp_path("empty_element.ply");
  write_text(path,
             "ply\nformat binary_little_endian 1.0\nelement nothing 18446744073709551615\n"
             "element vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
             "end_header\n" +
                 std::string(12, '\0'));
  const auto pts = io::read_ply(path);
  REQUIRE(pts.size() == 1);
  CHECK(pts[0] == Eigen::Vector3f::Zero());
}

TEST_CASE("PCD: broken files give one clear error naming the file", "[io][edge]") {
  const std::string path = temp_path("broken.pcd");
  const auto fails_with = [&](const std::string& text, const std::string& what) {
    write_text(path, text);
    CHECK_THROWS_WITH(io::read_pcd(path), Contains(path) && Contains(what));
  };
  fails_with("# just a comment\n", "no DATA");
  fails_with("FIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n",
             "disagree");
  fails_with(
      "FIELDS a b c\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n",
      "no x y z");
  fails_with("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA binary\n1234",
             "truncated");
  fails_with("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA zip\n",
             "unknown DATA");
  CHECK_THROWS_WITH(io::read_pcd(temp_path("none.pcd")), Contains("cannot open"));
  fails_with(
      "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nHEIGHT 1\nPOINTS 3000000000\n"
      "DATA binary\n123456789012",
      "more than the file holds");
  fails_with("FIELDS x y z\nSIZE 4 4 3\nTYPE F F F\nPOINTS 1\nDATA binary\n123456789012",
             "bad SIZE");
  fails_with(std::string("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 100\n"
                         "DATA binary_compressed\n") +
                 std::string("\x04\x00\x00\x00\xb0\x04\x00\x00\x00\x00\x00\x00", 12),
             "compressed sizes");
  // A compressed header claiming 2^28 - 1 points is refused before anything is allocated
  // for them (its sizes cannot fit the few bytes that follow).
  fails_with(std::string("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 268435455\n"
                         "DATA binary_compressed\n") +
                 std::string("\x04\x00\x00\x00\xf4\xff\xff\xbf\x00\x00\x00\x00", 12),
             "compressed sizes do not fit the header");
  // Corrupt LZF data names the file.
  fails_with(std::string("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 1\n"
                         "DATA binary_compressed\n") +
                 std::string("\x02\x00\x00\x00\x0c\x00\x00\x00\x20\x05", 10),
             "lzf: reference before the start of the output");
  // ASCII numbers are read whole; the error names the line and the field.
  fails_with("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 2\nDATA ascii\n1 2 3\n4 abc 6\n",
             "line 7: expected a number in field y, not 'abc'");
  fails_with("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 1e3\nDATA ascii\n1 2 3\n",
             "line 4: POINTS needs whole numbers, not '1e3'");
  fails_with("FIELDS x y z\nSIZE 4 4 four\nTYPE F F F\nPOINTS 1\nDATA ascii\n1 2 3\n",
             "line 2: SIZE needs whole numbers, not 'four'");
  // An organised cloud keeps its layout and its holes.
  write_text(path,
             "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 2\nPOINTS 4\nDATA ascii\n"
             "1 2 3\nnan nan nan\n4 5 6\n7 8 9\n");
  const auto pcd = io::read_pcd(path);
  CHECK(pcd.width == 2);
  CHECK(pcd.height == 2);
  REQUIRE(pcd.points.size() == 4);
  CHECK_FALSE(pcd.points[1].allFinite());
  CHECK(pcd.points[3] == Eigen::Vector3f(7, 8, 9));
}

TEST_CASE("PCD: PCL's Kinect frame keeps its 640 x 480 layout", "[io][real]") {
  const auto pcd = io::read_pcd(ht::real_data("pcl_test/milk_cartoon_all_small_clorox.pcd"));
  CHECK(pcd.width == 640);
  CHECK(pcd.height == 480);
  REQUIRE(pcd.points.size() == 307200);
  const auto finite = static_cast<std::size_t>(std::count_if(
      pcd.points.begin(), pcd.points.end(), [](const auto& p) { return p.allFinite(); }));
  CHECK(finite > 200000);  // a Kinect frame with holes
  CHECK(finite < pcd.points.size());
  const auto milk = io::read_pcd(ht::real_data("pcl_test/milk.pcd"));
  CHECK(milk.height == 1);
  CHECK(milk.width == milk.points.size());
}

TEST_CASE("organised_intrinsics: a depth image's pinhole back from its cloud", "[io]") {
  // A synthetic image through depth_to_cloud, with holes: the intrinsics come back.
  io::Image img;
  img.width = 64;
  img.height = 48;
  img.channels = 1;
  img.bit_depth = 16;
  img.samples.assign(64 * 48, 0);
  for (int v = 0; v < 48; ++v) {
    for (int u = 0; u < 64; ++u)
      img.samples[static_cast<std::size_t>(v * 64 + u)] =
          (u + v) % 7 == 0 ? 0 : static_cast<std::uint16_t>(800 + 3 * u + 2 * v);
  }
  io::DepthParams dp;
  dp.intrinsics = {61.5, 58.25, 31.0, 24.5};
  const auto cloud = io::depth_to_cloud(img, dp);
  const auto k = io::organised_intrinsics(cloud.points, 64, 48);
  REQUIRE(k.has_value());
  CHECK(k->fx == Approx(61.5).epsilon(1e-4));
  CHECK(k->fy == Approx(58.25).epsilon(1e-4));
  CHECK(k->cx == Approx(31.0).margin(1e-3));
  CHECK(k->cy == Approx(24.5).margin(1e-3));
  // Not an image: the wrong size, too few points, or points no pinhole put there.
  CHECK_FALSE(io::organised_intrinsics(cloud.points, 64, 47).has_value());
  std::vector<Eigen::Vector3f> few(64 * 48, Eigen::Vector3f::Constant(std::nanf("")));
  for (int i = 0; i < 50; ++i)
    few[static_cast<std::size_t>(i)] = cloud.points[static_cast<std::size_t>(i + 64)];
  CHECK_FALSE(io::organised_intrinsics(few, 64, 48).has_value());
  auto shuffled = cloud.points;
  std::reverse(shuffled.begin(), shuffled.begin() + 64 * 24);
  CHECK_FALSE(io::organised_intrinsics(shuffled, 64, 48).has_value());
}

TEST_CASE("organised_intrinsics: PCL's grabber frames are fx = fy = 525, cx = 320, cy = 240",
          "[io][real]") {
  // SOURCES.md: the frames' own xml gives these intrinsics.
  const auto pcd = io::read_pcd(
      ht::real_data("pcl_test/grabber_sequences/pcd/frame_20121214T142255.814212.pcd"));
  const auto k = io::organised_intrinsics(pcd.points, pcd.width, pcd.height);
  REQUIRE(k.has_value());
  CHECK(k->fx == Approx(525.0).epsilon(0.01));
  CHECK(k->fy == Approx(525.0).epsilon(0.01));
  CHECK(k->cx == Approx(320.0).margin(2.0));
  CHECK(k->cy == Approx(240.0).margin(2.0));
}

TEST_CASE("manifest: the ASL development set's frames, labels and depth settings", "[io][real]") {
  const auto frames =
      handpose::examples::read_manifest(ht::real_data("asl_kinect_dev/manifest.tsv"));
  REQUIRE(frames.size() == 116);
  std::map<std::string, int> labels;
  for (const auto& f : frames) {
    ++labels[f.label];
    CHECK(std::filesystem::exists(f.path));
    CHECK(f.depth.scale == 0.001);
    CHECK(f.depth.intrinsics.fx == 575.8157);
    CHECK(f.depth.max_depth > 0.5);
  }
  CHECK(labels == std::map<std::string, int>{
                      {"fist", 32}, {"gun", 16}, {"other", 36}, {"palm", 16}, {"pointing", 16}});
  CHECK(frames[0].name == "a_depth_0_0030.png");
  CHECK(frames[0].depth.intrinsics.cx == 49.0);
  CHECK(frames[0].depth.max_depth == 0.972);
}

TEST_CASE("manifest: bad lines give one clear error naming the file and line", "[io][edge]") {
  const std::string path = temp_path("manifest.tsv");
  const auto throws_with = [&](const std::string& body, const std::string& what) {
    write_text(path, "# header\n" + body);
    CHECK_THROWS_WITH(handpose::examples::read_manifest(path),
                      Contains(path + ":2") && Contains(what));
  };
  throws_with("a.png\tpng16\t0.001\n", "needs path, format");
  throws_with("a.png\tjpeg\t0.001\t1,1,1,1\t1.0\tpalm\n", "format 'jpeg'");
  throws_with("a.png\tpng16\tx\t1,1,1,1\t1.0\tpalm\n", "depth scale");
  throws_with("a.png\tpng16\t-1\t1,1,1,1\t1.0\tpalm\n", "depth scale");
  throws_with("a.png\tpng16\t0.001\t1,1,1\t1.0\tpalm\n", "fx,fy,cx,cy");
  throws_with("a.png\tpng16\t0.001\t1,0,1,1\t1.0\tpalm\n", "fy");
  throws_with("a.png\tpng16\t0.001\t1,1,nan,1\t1.0\tpalm\n", "cx");
  throws_with("a.png\tpng16\t0.001\t1,1,1,1\tinf\tpalm\n", "max depth");
  CHECK_THROWS_WITH(handpose::examples::read_manifest(temp_path("no_such_manifest.tsv")),
                    Contains("no_such_manifest.tsv") && Contains("cannot read"));
  // Comments and blank lines are skipped; cx and cy may be 0; notes are optional.
  write_text(path, "# c\n\na.png\tpng16\t0.001\t500,500,0,0\t1.5\tfist\n");
  const auto ok = handpose::examples::read_manifest(path);
  REQUIRE(ok.size() == 1);
  CHECK(ok[0].label == "fist");
  CHECK(ok[0].notes.empty());
  CHECK(ok[0].path == (std::filesystem::path(path).parent_path() / "a.png").string());
}
