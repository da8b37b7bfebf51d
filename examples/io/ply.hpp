// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// PLY (Stanford polygon format) for the examples and tests (the library has no I/O): reads
// ASCII, binary little- and big-endian; takes `vertex` x y z (float or double) among any other
// vertex properties and skips every other element (faces, lists, ...). Writes x y z clouds.
// Malformed input throws std::runtime_error naming the file and what is wrong.

#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <span>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "png.hpp"  // detail::read_file

namespace handpose::io {

namespace detail {

struct PlyProperty {
  std::string name;
  int size = 0;  // bytes of the value (or of the list's items)
  bool is_float = false;
  bool is_signed = false;
  int count_size = 0;  // > 0: a list, its count stored in this many bytes
};

struct PlyElement {
  std::string name;
  std::size_t count = 0;
  std::vector<PlyProperty> properties;
};

inline bool ply_type(const std::string& t, int& size, bool& is_float, bool& is_signed) {
  static const struct {
    const char* a;
    const char* b;
    int size;
    bool f, s;
  } types[] = {{"char", "int8", 1, false, true},    {"uchar", "uint8", 1, false, false},
               {"short", "int16", 2, false, true},  {"ushort", "uint16", 2, false, false},
               {"int", "int32", 4, false, true},    {"uint", "uint32", 4, false, false},
               {"float", "float32", 4, true, true}, {"double", "float64", 8, true, true}};
  for (const auto& ty : types) {
    if (t == ty.a || t == ty.b) {
      size = ty.size;
      is_float = ty.f;
      is_signed = ty.s;
      return true;
    }
  }
  return false;
}

/// The ASCII body of a PLY: whitespace-separated numbers, read in place (no copy), each
/// parsed whole (std::from_chars: `nan` and `inf`, which write_ply writes for holes, too).
class PlyText {
 public:
  PlyText(std::span<const std::uint8_t> file, std::size_t pos, std::string path)
      : file_(file), pos_(pos), path_(std::move(path)) {
    for (std::size_t k = 0; k < std::min(pos, file.size()); ++k)
      line_ += file[k] == '\n' ? 1 : 0;
    ++line_;  // lines count from 1
  }
  [[nodiscard]] std::size_t offset() const { return pos_; }

  /// The next number of element `element`.
  double number(const std::string& element) {
    std::string_view t = token(element);
    if (t.size() > 1 && t[0] == '+')
      t.remove_prefix(1);  // from_chars reads no plus sign; printf's %+g writes one
    double v = 0.0;
    const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec != std::errc() || end != t.data() + t.size())
      throw error("expected a number in element " + element + ", not '" + std::string(t) + "'");
    return v;
  }
  /// The next list count of element `element`: a whole number no larger than the items the
  /// rest of the file could hold.
  std::size_t count(const std::string& element) {
    const std::string_view t = token(element);
    std::size_t n = 0;
    const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), n);
    if (ec != std::errc() || end != t.data() + t.size())
      throw error("expected a list count in element " + element + ", not '" + std::string(t) + "'");
    if (n > (file_.size() - pos_) / 2)
      throw error("list count " + std::string(t) + " in element " + element +
                  " is more than the file holds");
    return n;
  }

 private:
  std::string_view token(const std::string& element) {
    while (pos_ < file_.size() && std::isspace(file_[pos_]) != 0)
      line_ += file_[pos_++] == '\n' ? 1 : 0;
    const std::size_t start = pos_;
    while (pos_ < file_.size() && std::isspace(file_[pos_]) == 0)
      ++pos_;
    if (pos_ == start)
      throw error("data ends early (element " + element + ")");
    return {reinterpret_cast<const char*>(file_.data()) + start, pos_ - start};
  }
  [[nodiscard]] std::runtime_error error(const std::string& what) const {
    return std::runtime_error(path_ + ": line " + std::to_string(line_) + ": " + what);
  }
  std::span<const std::uint8_t> file_;
  std::size_t pos_;
  std::string path_;
  std::size_t line_ = 0;
};

}  // namespace detail

/// Parses the vertices of a PLY file held in memory; `path` names it in errors.
inline std::vector<Eigen::Vector3f> parse_ply(std::span<const std::uint8_t> file,
                                              const std::string& path = "ply") {
  const auto fail = [&](const std::string& what) { return std::runtime_error(path + ": " + what); };
  // Header: lines up to "end_header".
  std::size_t pos = 0;
  const auto next_line = [&]() -> std::string {
    const std::size_t start = pos;
    while (pos < file.size() && file[pos] != '\n')
      ++pos;
    if (pos >= file.size())
      throw fail("header ends early (no end_header)");
    std::string line(file.begin() + static_cast<std::ptrdiff_t>(start),
                     file.begin() + static_cast<std::ptrdiff_t>(pos));
    ++pos;
    if (!line.empty() && line.back() == '\r')
      line.pop_back();
    return line;
  };
  if (file.size() < 4 || next_line() != "ply")
    throw fail("not a PLY file (no 'ply' magic)");
  std::string format;
  std::vector<detail::PlyElement> elements;
  for (;;) {
    const std::string line = next_line();
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key == "end_header")
      break;
    if (key == "format") {
      ls >> format;
    } else if (key == "element") {
      detail::PlyElement e;
      if (!(ls >> e.name >> e.count))
        throw fail("bad element line '" + line + "'");
      elements.push_back(e);
    } else if (key == "property") {
      if (elements.empty())
        throw fail("property before any element");
      detail::PlyProperty p;
      std::string type;
      ls >> type;
      if (type == "list") {
        std::string count_type, item_type;
        ls >> count_type >> item_type >> p.name;
        bool f = false, s = false;
        if (!detail::ply_type(count_type, p.count_size, f, s) || f ||
            !detail::ply_type(item_type, p.size, p.is_float, p.is_signed))
          throw fail("bad list property '" + line + "'");
      } else {
        ls >> p.name;
        if (!detail::ply_type(type, p.size, p.is_float, p.is_signed))
          throw fail("unknown property type '" + type + "'");
      }
      elements.back().properties.push_back(p);
    }  // comment, obj_info: ignored
  }
  const bool ascii = format == "ascii";
  const bool big = format == "binary_big_endian";
  if (!ascii && !big && format != "binary_little_endian")
    throw fail("unknown format '" + format + "'");
  const bool swap = big != (std::endian::native == std::endian::big);
  // A binary value of `size` bytes at `p`, as double.
  const auto value = [&](const std::uint8_t* p, const detail::PlyProperty& prop, int size) {
    std::uint8_t b[8];
    for (int k = 0; k < size; ++k)
      b[k] = p[swap ? size - 1 - k : k];
    if (prop.is_float && size == 4 && prop.count_size == 0) {
      float v;
      std::memcpy(&v, b, 4);
      return static_cast<double>(v);
    }
    if (prop.is_float && size == 8 && prop.count_size == 0) {
      double v;
      std::memcpy(&v, b, 8);
      return v;
    }
    std::uint64_t u = 0;
    for (int k = size - 1; k >= 0; --k)
      u = (u << 8) | b[k];  // little-endian after the swap
    return static_cast<double>(u);
  };
  std::vector<Eigen::Vector3f> points;
  bool have_vertex = false;
  detail::PlyText text(file, pos, path);
  for (const auto& e : elements) {
    const bool vertex = e.name == "vertex";
    int xyz[3] = {-1, -1, -1};
    if (vertex) {
      have_vertex = true;
      for (std::size_t k = 0; k < e.properties.size(); ++k) {
        for (int a = 0; a < 3; ++a) {
          if (e.properties[k].name == std::string(1, static_cast<char>('x' + a)))
            xyz[a] = static_cast<int>(k);
        }
      }
      if (xyz[0] < 0 || xyz[1] < 0 || xyz[2] < 0)
        throw fail("vertex has no x y z properties");
      for (const int k : xyz) {
        const auto& p = e.properties[static_cast<std::size_t>(k)];
        if (!p.is_float || p.count_size != 0)
          throw fail("vertex x y z must be float or double");
      }
    }
    if (e.properties.empty())
      continue;  // items of no bytes: nothing to read, whatever the count says
    // Every item takes at least this many bytes: no allocation or loop beyond what the file
    // holds.
    std::size_t least = 0;
    for (const auto& p : e.properties)
      least += ascii ? 2 : static_cast<std::size_t>(p.count_size > 0 ? p.count_size : p.size);
    const std::size_t left = file.size() - std::min(ascii ? text.offset() : pos, file.size());
    if (e.count > left / least)
      throw fail("element " + e.name + ": count " + std::to_string(e.count) +
                 " is more than the file holds");
    if (vertex)
      points.resize(e.count);
    for (std::size_t i = 0; i < e.count; ++i) {
      for (std::size_t k = 0; k < e.properties.size(); ++k) {
        const auto& p = e.properties[k];
        int axis = -1;
        for (int a = 0; a < 3; ++a)
          axis = vertex && xyz[a] == static_cast<int>(k) ? a : axis;
        if (ascii) {
          const std::size_t items = p.count_size > 0 ? text.count(e.name) : 1;
          double v = 0.0;
          for (std::size_t n = 0; n < items; ++n)
            v = text.number(e.name);
          if (axis >= 0)
            points[i][axis] = static_cast<float>(v);
          continue;
        }
        std::size_t items = 1;
        if (p.count_size > 0) {
          if (pos + static_cast<std::size_t>(p.count_size) > file.size())
            throw fail("data ends early (element " + e.name + ")");
          detail::PlyProperty count_prop;
          items = static_cast<std::size_t>(value(file.data() + pos, count_prop, p.count_size));
          pos += static_cast<std::size_t>(p.count_size);
        }
        const std::size_t bytes = items * static_cast<std::size_t>(p.size);
        if (bytes > file.size() - pos)
          throw fail("data ends early (element " + e.name + ")");
        if (axis >= 0)
          points[i][axis] = static_cast<float>(value(file.data() + pos, p, p.size));
        pos += bytes;
      }
    }
  }
  if (!have_vertex)
    throw fail("no vertex element");
  return points;
}

/// Reads the vertices of a PLY file as points [file units, metres for depth data].
inline std::vector<Eigen::Vector3f> read_ply(const std::string& path) {
  const std::vector<std::uint8_t> file = detail::read_file(path);
  return parse_ply(file, path);
}

enum class PlyFormat { ascii, binary_little_endian, binary_big_endian };

/// Writes points as a PLY of float x y z vertices.
inline void write_ply(const std::string& path, const std::vector<Eigen::Vector3f>& points,
                      PlyFormat format = PlyFormat::binary_little_endian) {
  std::ofstream out(path, std::ios::binary);
  if (!out)
    throw std::runtime_error(path + ": cannot write");
  const char* names[] = {"ascii", "binary_little_endian", "binary_big_endian"};
  out << "ply\nformat " << names[static_cast<int>(format)] << " 1.0\ncomment handpose\n"
      << "element vertex " << points.size()
      << "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  out.precision(9);  // float round trip
  const bool swap =
      (format == PlyFormat::binary_big_endian) != (std::endian::native == std::endian::big);
  for (const auto& p : points) {
    if (format == PlyFormat::ascii) {
      out << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
      continue;
    }
    for (int a = 0; a < 3; ++a) {
      char b[4];
      const float v = p[a];
      std::memcpy(b, &v, 4);
      if (swap) {
        std::swap(b[0], b[3]);
        std::swap(b[1], b[2]);
      }
      out.write(b, 4);
    }
  }
  out.flush();  // a full disk shows here, not in the destructor
  if (!out)
    throw std::runtime_error(path + ": write failed");
}

/// Writes points with per-point 8-bit RGB colours as an ASCII PLY (for looking at).
inline void write_ply_colored(const std::string& path, const std::vector<Eigen::Vector3f>& points,
                              const std::vector<std::array<std::uint8_t, 3>>& colours) {
  if (colours.size() != points.size())
    throw std::invalid_argument("write_ply_colored: one colour per point");
  std::ofstream out(path);
  if (!out)
    throw std::runtime_error(path + ": cannot write");
  out.precision(9);
  out << "ply\nformat ascii 1.0\nelement vertex " << points.size()
      << "\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\n"
         "property uchar green\nproperty uchar blue\nend_header\n";
  for (std::size_t i = 0; i < points.size(); ++i) {
    out << points[i].x() << ' ' << points[i].y() << ' ' << points[i].z() << ' '
        << int{colours[i][0]} << ' ' << int{colours[i][1]} << ' ' << int{colours[i][2]} << '\n';
  }
  out.flush();  // a full disk shows here, not in the destructor
  if (!out)
    throw std::runtime_error(path + ": write failed");
}

}  // namespace handpose::io
