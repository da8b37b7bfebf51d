// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// OpenNI2 recordings (.oni) without OpenNI2 (examples and tests; the library has no I/O): a
// writer of the smallest recording OpenNI2's OniFile player plays (one uncompressed depth
// stream), and a walk over any recording's records that finds what the player does not say.
//
// The file (format 1.0.1.0, as OpenNI2's Source/Drivers/OniFile reads it; little-endian,
// packed): a 24-byte header ("NI10", version, the largest time stamp, the largest node id),
// then records, each a 28-byte header (magic "NIR\0", type, node id, size of header and fields,
// size of the payload, position of the record to undo) over its fields and payload. A string is
// its length with the NUL, then its bytes and the NUL. Files before 1.0.1.0 have a 24-byte
// record header with a 32-bit undo position.
//
// Debian's player drops every frame of a recording without the "xnCropping" property and then
// spins (OpenNI2's Recorder leaves it out for the DummyDevice): scan_oni names that case.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <span>
#include <stdexcept>
#include <istream>
#include <string>
#include <system_error>
#include <vector>

namespace handpose::io {

namespace oni {
inline constexpr std::array<char, 4> file_magic{'N', 'I', '1', '0'};
inline constexpr std::array<char, 4> record_magic{'N', 'I', 'R', '\0'};
inline constexpr std::size_t file_header_size = 24, record_header_size = 28;
inline constexpr std::size_t old_record_header_size = 24;  ///< files before 1.0.1.0
inline constexpr std::uint32_t depth_node_type = 2;
inline constexpr std::uint32_t codec_none = 0x454e4f4e;  ///< "NONE": 16-bit samples as they are
inline constexpr std::uint32_t pixel_format_depth_1_mm = 100;
enum Record : std::uint32_t {
  node_added_1_0_0_4 = 0x02,
  int_property = 0x03,
  real_property = 0x04,
  string_property = 0x05,
  general_property = 0x06,
  node_removed = 0x07,
  node_data_begin = 0x08,
  node_state_ready = 0x09,
  new_data = 0x0a,
  end = 0x0b,
  node_added_1_0_0_5 = 0x0c,
  node_added = 0x0d,
  seek_table = 0x0e,
};
/// A field can be no larger; a payload no larger than 1600 x 1200 x 3 bytes (the player's).
inline constexpr std::uint64_t max_fields = 1 << 20, max_payload = 1600 * 1200 * 3;
}  // namespace oni

/// Writes an OpenNI2 recording of one depth stream, depth in millimetres (0: none), as OpenNI2's
/// player reads it: the stream's size and field of view, cropping off, a frame per record. The
/// file is whole after every frame (the end records written, the counts patched, flushed), so
/// a run that is killed leaves a recording of the frames before.
class OniWriter {
 public:
  /// @param fx,fy [px] the focal lengths, recorded as the field of view OpenNI2 keeps
  /// @throws std::runtime_error naming the file if it cannot be written, or for a size that is
  /// not an image's
  OniWriter(std::filesystem::path path, int width, int height, double fx, double fy, int fps = 30)
      : path_(std::move(path)), width_(width), height_(height) {
    const auto bytes = static_cast<std::uint64_t>(width) * static_cast<std::uint64_t>(height) * 2;
    if (width <= 0 || height <= 0 || bytes > oni::max_payload || !(fx > 0.0) || !(fy > 0.0) ||
        fps <= 0)
      throw std::runtime_error(path_.string() + ": cannot record a " + std::to_string(width) +
                               " x " + std::to_string(height) + " depth stream");
    out_.open(path_, std::ios::binary | std::ios::in | std::ios::out | std::ios::trunc);
    if (!out_)
      throw std::runtime_error(path_.string() + ": cannot write");
    write_file_header();
    write_node_added();
    property(oni::int_property, "oniRequiredFrameSize", u64(bytes));
    property(oni::int_property, "xnIsGenerating", u64(1));
    property(oni::int_property, "xnDeviceMaxDepth", u64(10000));
    property(oni::general_property, "xnMapOutputMode",
             u32(static_cast<std::uint32_t>(width)) + u32(static_cast<std::uint32_t>(height)) +
                 u32(static_cast<std::uint32_t>(fps)));
    property(oni::general_property, "xnCropping", u32(0) + u16(0) + u16(0) + u16(0) + u16(0));
    property(oni::general_property, "xnFOV",
             f64(2.0 * std::atan(0.5 * width / fx)) + f64(2.0 * std::atan(0.5 * height / fy)));
    property(oni::int_property, "oniPixelFormat", u64(oni::pixel_format_depth_1_mm));
    record(oni::node_state_ready, {}, {});
    record(oni::node_data_begin, u32(0xffffffffU) + u64(~std::uint64_t{0}), {});
    end_at_ = out_.tellp();
    write_end();
  }
  OniWriter(const OniWriter&) = delete;
  OniWriter& operator=(const OniWriter&) = delete;

  /// Appends a frame of width x height depths [mm] at `time_s` [s] from the first frame.
  /// @throws std::runtime_error naming the file for a frame of another size or a failed write
  void write_depth(std::span<const std::uint16_t> mm, double time_s) {
    if (mm.size() != static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_))
      throw std::runtime_error(path_.string() + ": a frame of " + std::to_string(mm.size()) +
                               " depths in a " + std::to_string(width_) + " x " +
                               std::to_string(height_) + " recording");
    const auto stamp_us = static_cast<std::uint64_t>(std::llround(std::max(time_s, 0.0) * 1e6));
    ++frames_;
    if (frames_ == 1)
      min_stamp_ = stamp_us;
    max_stamp_ = std::max(max_stamp_, stamp_us);
    out_.seekp(end_at_);
    payload_.resize(mm.size() * 2);
    for (std::size_t i = 0; i < mm.size(); ++i) {
      payload_[2 * i] = static_cast<char>(mm[i] & 0xff);
      payload_[2 * i + 1] = static_cast<char>(mm[i] >> 8);
    }
    record(oni::new_data, u64(stamp_us) + u32(static_cast<std::uint32_t>(frames_)), payload_);
    end_at_ = out_.tellp();
    write_end();
  }
  [[nodiscard]] long frames() const noexcept { return frames_; }
  [[nodiscard]] const std::filesystem::path& path() const noexcept { return path_; }

 private:
  static std::string u16(std::uint16_t v) { return bytes_of(v); }
  static std::string u32(std::uint32_t v) { return bytes_of(v); }
  static std::string u64(std::uint64_t v) { return bytes_of(v); }
  static std::string f64(double v) { return bytes_of(v); }
  template <class T>
  static std::string bytes_of(T v) {
    std::string s(sizeof(T), '\0');
    std::memcpy(s.data(), &v, sizeof(T));  // the file is little-endian, as the hosts we build on
    return s;
  }
  static std::string text(const std::string& s) {
    return u32(static_cast<std::uint32_t>(s.size() + 1)) + s + '\0';
  }

  void record(std::uint32_t type, const std::string& fields, const std::string& payload) {
    const std::uint32_t node = type == oni::end ? 0 : 1;
    const std::string head =
        std::string(oni::record_magic.data(), 4) + u32(type) + u32(node) +
        u32(static_cast<std::uint32_t>(oni::record_header_size + fields.size())) +
        u32(static_cast<std::uint32_t>(payload.size())) + u64(0);
    put(head + fields);
    put(payload);
  }
  void property(std::uint32_t type, const std::string& name, const std::string& value) {
    record(type, text(name) + u32(static_cast<std::uint32_t>(value.size())) + value, {});
  }
  void write_file_header() {
    out_.seekp(0);
    put(std::string(oni::file_magic.data(), 4) + std::string{1, 0} + u16(1) + u32(0) +
        u64(max_stamp_) + u32(1));
  }
  std::string node_added_fields() const {
    return text("Depth") + u32(oni::depth_node_type) + u32(oni::codec_none) +
           u32(static_cast<std::uint32_t>(frames_)) + u64(min_stamp_) + u64(max_stamp_) + u64(0);
  }
  void write_node_added() { record(oni::node_added, node_added_fields(), {}); }
  // The records that close the file, and the counts the player reads first, after each frame.
  void write_end() {
    record(oni::node_removed, {}, {});
    record(oni::end, {}, {});
    write_file_header();
    write_node_added();
    out_.flush();
    if (!out_)
      throw std::runtime_error(path_.string() + ": cannot write");
  }
  void put(const std::string& bytes) {
    out_.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out_)
      throw std::runtime_error(path_.string() + ": cannot write");
  }

  std::filesystem::path path_;
  std::fstream out_;
  int width_ = 0, height_ = 0;
  long frames_ = 0;
  std::uint64_t min_stamp_ = 0, max_stamp_ = 0;  ///< [us]
  std::streampos end_at_{};
  std::string payload_;  ///< the frame's depths, little-endian (kept: no allocation per frame)
};

/// What a recording holds, by its records.
struct OniContents {
  int width = 0, height = 0;  ///< [px] the depth stream's (0: no xnMapOutputMode)
  long frames = 0;            ///< depth frames whose records are whole
  long playable = 0;          ///< of those, the frames OpenNI2's player delivers
  long declared = -1;         ///< the depth frames its node says it has (-1: it does not say)
  std::string problem;        ///< why OpenNI2's player would not play it to its end (empty: none)
};

/// Walks the records of a recording of `size` bytes in `in`, named `path` in messages.
/// @throws std::runtime_error naming the file if it is not a recording
[[nodiscard]] inline OniContents scan_oni(std::istream& in, std::uintmax_t size,
                                          const std::filesystem::path& path) {
  std::array<char, oni::file_header_size> header{};
  in.read(header.data(), header.size());
  if (size < 4 || std::memcmp(header.data(), oni::file_magic.data(), 4) != 0)
    throw std::runtime_error(path.string() + ": not an OpenNI2 recording (no \"NI10\" header)");
  if (size < header.size())
    throw std::runtime_error(path.string() + ": not an OpenNI2 recording (" + std::to_string(size) +
                             " bytes, less than its header)");
  const auto version =
      static_cast<std::uint8_t>(header[4]) * 1000000ULL +
      static_cast<std::uint8_t>(header[5]) * 10000ULL +
      (static_cast<std::uint8_t>(header[6]) | static_cast<std::uint8_t>(header[7]) << 8);
  const std::size_t head_size =
      version >= 1000001ULL ? oni::record_header_size : oni::old_record_header_size;

  OniContents c;
  const auto cut = [&](std::uintmax_t at, const std::string& what) {
    c.problem = what + " at byte " + std::to_string(at) + " after " + std::to_string(c.frames) +
                " whole frame(s) (truncated?)";
  };
  std::uint32_t depth_node = 0xffffffffU;
  bool cropping = false, ended = false;
  std::vector<char> fields;
  for (std::uintmax_t at = oni::file_header_size; at < size && !ended;) {
    std::array<char, oni::record_header_size> h{};
    if (size - at < head_size || !in.read(h.data(), static_cast<std::streamsize>(head_size))) {
      cut(at, "a record's header is cut short");
      break;
    }
    std::uint32_t type = 0, node = 0, fields_size = 0, payload_size = 0;
    std::memcpy(&type, h.data() + 4, 4);
    std::memcpy(&node, h.data() + 8, 4);
    std::memcpy(&fields_size, h.data() + 12, 4);
    std::memcpy(&payload_size, h.data() + 16, 4);
    if (std::memcmp(h.data(), oni::record_magic.data(), 4) != 0 || fields_size < head_size ||
        fields_size > oni::max_fields || payload_size > oni::max_payload) {
      cut(at, "no record");
      break;
    }
    if (size - at < std::uintmax_t{fields_size} + payload_size) {
      cut(at, type == oni::new_data ? "a depth frame is cut short" : "a record is cut short");
      break;
    }
    fields.resize(fields_size - head_size);
    in.read(fields.data(), static_cast<std::streamsize>(fields.size()));
    // A string field: its length, then the bytes; "" for one that does not fit.
    const auto name = [&](std::size_t& off) {
      std::uint32_t n = 0;
      if (off + 4 > fields.size())
        return std::string();
      std::memcpy(&n, fields.data() + off, 4);
      off += 4;
      if (n == 0 || off + n > fields.size())
        return std::string();
      std::string s(fields.data() + off, n - 1);
      off += n;
      return s;
    };
    std::size_t off = 0;
    if (type == oni::node_added || type == oni::node_added_1_0_0_5 ||
        type == oni::node_added_1_0_0_4) {
      name(off);
      std::uint32_t node_type = 0, frames = 0;
      if (off + 8 <= fields.size())
        std::memcpy(&node_type, fields.data() + off, 4);
      if (node_type == oni::depth_node_type && depth_node == 0xffffffffU) {
        depth_node = node;
        if (type != oni::node_added_1_0_0_4 && off + 12 <= fields.size()) {
          std::memcpy(&frames, fields.data() + off + 8, 4);
          c.declared = frames;
        }
      }
    } else if (type == oni::general_property && node == depth_node) {
      const std::string prop = name(off);
      std::array<std::uint32_t, 2> wh{};
      if (prop == "xnMapOutputMode" && off + 4 + 8 <= fields.size()) {
        std::memcpy(wh.data(), fields.data() + off + 4, 8);
        c.width = static_cast<int>(wh[0]);
        c.height = static_cast<int>(wh[1]);
      }
      cropping = cropping || prop == "xnCropping";
    } else if (type == oni::new_data && node == depth_node) {
      ++c.frames;
    } else if (type == oni::end) {
      ended = true;
    }
    at += std::uintmax_t{fields_size} + payload_size;
    in.seekg(static_cast<std::streamoff>(at));
  }
  c.playable = c.frames;
  if (depth_node == 0xffffffffU) {
    c.problem = "no depth stream";
  } else if (!cropping && c.frames > 0) {
    c.playable = 0;
    c.problem =
        "no xnCropping property, and OpenNI2's player drops every frame without it (a "
        "recording of OpenNI2's DummyDevice by OpenNI2's Recorder)";
  } else if (c.problem.empty() && !ended) {
    c.problem = "no end record after " + std::to_string(c.frames) +
                " whole frame(s) (the recording was not closed?)";
  } else if (c.problem.empty() && c.declared >= 0 && c.declared != c.frames) {
    c.problem = "says it holds " + std::to_string(c.declared) + " depth frames and holds " +
                std::to_string(c.frames);
  }
  return c;
}

/// Walks the records of the recording at `path`.
/// @throws std::runtime_error naming the file if it cannot be read or is not a recording
[[nodiscard]] inline OniContents scan_oni(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (!in || ec)
    throw std::runtime_error(path.string() + ": cannot read");
  return scan_oni(in, size, path);
}

}  // namespace handpose::io
