// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// libfreenect's fakenect dumps (examples and tests; the library has no I/O): a folder with an
// INDEX.txt naming one file per line, each depth frame a one-line PGM header ("P5 640 480
// 65535") over the Kinect v1's raw 11-bit readings, 640 x 480 little-endian 16-bit words, in a
// file named "d-SECONDS-TICKS.pgm" (the host's time and the sensor's 60 MHz clock). Debian's
// libfreenect 0.5.3 replays only this mode (README.fakenect; fakenect/record.c).

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace handpose::io {

/// The one depth mode fakenect replays: 640 x 480 raw 11-bit readings.
inline constexpr int kinect_width = 640, kinect_height = 480;
inline constexpr std::uint16_t kinect_no_depth = 2047;  ///< the raw reading without a return
inline constexpr double kinect_clock_hz = 60e6;         ///< the sensor's frame time stamps
inline constexpr const char* fakenect_depth_header = "P5 640 480 65535\n";

/// The standard conversion of a Kinect v1's raw 11-bit reading to depth (Burrus 2011, as ROS's
/// openni_camera and OpenKinect's wiki have it): 1 / z = a raw + b.
struct KinectDisparity {
  double a = -0.0030711016;  ///< [1/m per unit]
  double b = 3.3309495161;   ///< [1/m]
  /// [m] the depth of a raw reading, or NaN where it has none (2047, or past the far end).
  [[nodiscard]] double metres(std::uint16_t raw) const {
    const double inverse = a * raw + b;
    if (raw >= kinect_no_depth || !(inverse > 0.0))
      return std::numeric_limits<double>::quiet_NaN();
    return 1.0 / inverse;
  }
  /// The raw reading nearest to depth `z` [m]; kinect_no_depth where `z` is not a depth the
  /// readings can hold.
  [[nodiscard]] std::uint16_t raw(double z) const {
    if (!(z > 0.0) || !std::isfinite(z))
      return kinect_no_depth;
    const double r = std::round((1.0 / z - b) / a);
    if (!(r >= 0.0 && r < kinect_no_depth) || !(a * r + b > 0.0))  // a reading that has a depth
      return kinect_no_depth;
    return static_cast<std::uint16_t>(r);
  }
};

/// One line of INDEX.txt: the file's kind ('d' depth, 'r' colour, 'a' accelerometer), the
/// host's time [s] and the sensor's time stamp, as the file name carries them.
struct FakenectEntry {
  std::string file;
  char kind = '?';
  double host_s = 0.0;
  std::uint32_t ticks = 0;
};

/// Parses an INDEX.txt line as fakenect does ("%c-%lf-%u-..."); nullopt for one it could not.
[[nodiscard]] inline std::optional<FakenectEntry> parse_fakenect_entry(const std::string& line) {
  FakenectEntry e;
  e.file = line;
  unsigned int ticks = 0;
  if (std::sscanf(line.c_str(), "%c-%lf-%u", &e.kind, &e.host_s, &ticks) != 3)
    return std::nullopt;
  e.ticks = ticks;
  return e;
}

/// The bytes a depth frame's file must hold: fakenect copies exactly this many after the header.
[[nodiscard]] inline std::uintmax_t fakenect_depth_file_size() {
  return std::char_traits<char>::length(fakenect_depth_header) +
         std::uintmax_t{2} * kinect_width * kinect_height;
}

/// Writes a fakenect dump: each frame's file, then its line in INDEX.txt (flushed, so a
/// recording cut short is a dump of the frames before).
class FakenectWriter {
 public:
  /// Creates `dir` (and its parents) and an empty INDEX.txt in it.
  /// @throws std::runtime_error naming the path when it cannot
  explicit FakenectWriter(std::filesystem::path dir) : dir_(std::move(dir)) {
    std::error_code ec;
    std::filesystem::create_directories(dir_, ec);
    index_.open(dir_ / "INDEX.txt", std::ios::trunc);
    if (ec || !index_)
      throw std::runtime_error((dir_ / "INDEX.txt").string() + ": cannot write a fakenect dump");
  }

  /// Writes one depth frame of raw readings (kinect_width x kinect_height, row-major) taken at
  /// `time_s` [s]; returns its file name. @throws std::runtime_error naming the file
  std::string write_depth(std::span<const std::uint16_t> raw, double time_s) {
    if (raw.size() != static_cast<std::size_t>(kinect_width) * kinect_height)
      throw std::invalid_argument("fakenect: a depth frame is 640 x 480 readings");
    char name[64];
    const auto ticks = static_cast<std::uint32_t>(
        static_cast<std::uint64_t>(std::llround(time_s * kinect_clock_hz)));
    std::snprintf(name, sizeof name, "d-%f-%u.pgm", time_s, static_cast<unsigned>(ticks));
    bytes_.resize(2 * raw.size());
    for (std::size_t i = 0; i < raw.size(); ++i) {  // little-endian, as the sensor sends them
      bytes_[2 * i] = static_cast<char>(raw[i] & 0xff);
      bytes_[2 * i + 1] = static_cast<char>(raw[i] >> 8);
    }
    const std::filesystem::path path = dir_ / name;
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << fakenect_depth_header;
    out.write(bytes_.data(), static_cast<std::streamsize>(bytes_.size()));
    out.flush();
    if (!out)
      throw std::runtime_error(path.string() + ": cannot write");
    index_ << name << '\n';
    index_.flush();
    if (!index_)
      throw std::runtime_error((dir_ / "INDEX.txt").string() + ": cannot write");
    ++frames_;
    return name;
  }

  [[nodiscard]] const std::filesystem::path& dir() const noexcept { return dir_; }
  [[nodiscard]] long frames() const noexcept { return frames_; }

 private:
  std::filesystem::path dir_;
  std::ofstream index_;
  std::vector<char> bytes_;
  long frames_ = 0;
};

/// Reads a fakenect dump's INDEX.txt a line at a time, as fakenect does, and checks each
/// line's file before fakenect reads it: fakenect ends the process on a missing file and reads
/// past the end of a short one.
class FakenectIndex {
 public:
  /// @throws std::runtime_error naming INDEX.txt when it cannot be read
  explicit FakenectIndex(std::filesystem::path dir) : dir_(std::move(dir)) {
    in_.open(dir_ / "INDEX.txt");
    if (!in_)
      throw std::runtime_error((dir_ / "INDEX.txt").string() +
                               ": no fakenect dump here (FAKENECT_PATH)");
  }

  /// The next entry, checked; nullopt at the end (an empty line ends it, as in fakenect).
  /// @throws std::runtime_error naming the file that is missing, unreadable or short
  std::optional<FakenectEntry> next() {
    std::string line;
    if (!std::getline(in_, line) || line.empty())
      return std::nullopt;
    ++line_;
    const auto e = parse_fakenect_entry(line);
    const std::string where =
        (dir_ / "INDEX.txt").string() + " line " + std::to_string(line_) + ": ";
    if (!e)
      throw std::runtime_error(where + "'" + line + "' is not TYPE-SECONDS-TICKS...");
    const std::filesystem::path path = dir_ / e->file;
    std::error_code ec;
    const std::uintmax_t size = std::filesystem::file_size(path, ec);
    if (ec)
      throw std::runtime_error(path.string() + ": missing from the dump (" + where + ec.message() +
                               ")");
    if (e->kind == 'd' && size != fakenect_depth_file_size())
      throw std::runtime_error(path.string() + ": " + std::to_string(size) +
                               " bytes, a depth frame has " +
                               std::to_string(fakenect_depth_file_size()) + " (truncated?)");
    return e;
  }

 private:
  std::filesystem::path dir_;
  std::ifstream in_;
  long line_ = 0;
};

}  // namespace handpose::io
