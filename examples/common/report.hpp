// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// The pictures of a run (track_kinect --report): line plots as SVG and an index.html.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace handpose::examples {

struct Series {
  std::string name;
  std::vector<double> y;       ///< one value per frame (or per x); NaN = no value (a gap)
  std::vector<double> x = {};  ///< empty: the index (frames)
};

inline std::string svg_escape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    switch (c) {
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

/// A line plot of series over frame numbers, with axes, ticks and a legend.
/// A line plot of series over x (series[k].x, or the index when it is empty) as SVG; with
/// `log_axes` both axes are logarithmic (values <= 0 are left out) with ticks at the decades,
/// as a plot of time against input size wants.
inline void write_svg_xy(const std::string& path, const std::string& title,
                         const std::string& x_label, const std::string& y_label,
                         const std::vector<Series>& series, bool log_axes) {
  constexpr double W = 760, H = 360, L = 64, R = 150, T = 36, B = 44;
  const auto fx = [&](double v) { return log_axes ? (v > 0 ? std::log10(v) : NAN) : v; };
  const auto x_of = [](const Series& s, std::size_t i) {
    return s.x.empty() ? static_cast<double>(i) : s.x[i];
  };
  double xlo = std::numeric_limits<double>::infinity(), xhi = -xlo;
  double lo = xlo, hi = -xlo;
  for (const auto& s : series) {
    for (std::size_t i = 0; i < s.y.size(); ++i) {
      const double x = fx(x_of(s, i)), v = fx(s.y[i]);
      if (std::isfinite(x) && std::isfinite(v)) {
        xlo = std::min(xlo, x);
        xhi = std::max(xhi, x);
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
    }
  }
  if (!std::isfinite(lo)) {
    lo = xlo = 0.0;
    hi = xhi = 1.0;
  }
  if (log_axes) {
    lo = std::floor(lo);
    hi = std::ceil(hi);
    xlo = std::floor(xlo);
    xhi = std::ceil(xhi);
  } else {
    lo = std::min(lo, 0.0);
    hi *= 1.05;
  }
  if (hi <= lo)
    hi = lo + 1.0;
  if (xhi <= xlo)
    xhi = xlo + 1.0;
  const auto X = [&](double x) { return L + (W - L - R) * (x - xlo) / (xhi - xlo); };
  const auto Y = [&](double v) { return T + (H - T - B) * (1.0 - (v - lo) / (hi - lo)); };
  const auto label = [&](double v) { return log_axes ? std::pow(10.0, v) : v; };
  std::ofstream out(path);
  if (!out)
    throw std::runtime_error(path + ": cannot write");
  char buf[256];
  out << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W << "\" height=\"" << H
      << "\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" "
         "fill=\"white\"/>\n<text x=\""
      << L << "\" y=\"22\" font-size=\"15\">" << svg_escape(title) << "</text>\n";
  const int yticks = log_axes ? static_cast<int>(hi - lo) : 4;
  for (int k = 0; k <= yticks; ++k) {  // horizontal grid and y ticks
    const double v = lo + (hi - lo) * k / yticks;
    std::snprintf(buf, sizeof buf,
                  "<line x1=\"%g\" y1=\"%.1f\" x2=\"%g\" y2=\"%.1f\" stroke=\"#ddd\"/>"
                  "<text x=\"%g\" y=\"%.1f\" text-anchor=\"end\">%.3g</text>\n",
                  L, Y(v), W - R, Y(v), L - 6, Y(v) + 4, label(v));
    out << buf;
  }
  const int xticks = log_axes ? static_cast<int>(xhi - xlo) : 5;
  for (int k = 0; k <= xticks; ++k) {  // x ticks
    double x = xlo + (xhi - xlo) * k / xticks;
    if (!log_axes && series.size() > 0 && series[0].x.empty())
      x = std::round(x);
    std::snprintf(buf, sizeof buf, "<text x=\"%.1f\" y=\"%g\" text-anchor=\"middle\">%.3g</text>\n",
                  X(x), H - B + 16, label(x));
    out << buf;
  }
  out << "<text x=\"" << (L + W - R) / 2 << "\" y=\"" << H - 8 << "\" text-anchor=\"middle\">"
      << svg_escape(x_label) << "</text>\n<text x=\"14\" y=\"" << (T + H - B) / 2
      << "\" transform=\"rotate(-90 14 " << (T + H - B) / 2 << ")\" text-anchor=\"middle\">"
      << svg_escape(y_label) << "</text>\n<rect x=\"" << L << "\" y=\"" << T << "\" width=\""
      << W - L - R << "\" height=\"" << H - T - B << "\" fill=\"none\" stroke=\"#444\"/>\n";
  static const char* colours[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
                                  "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};
  for (std::size_t s = 0; s < series.size(); ++s) {
    const char* c = colours[s % 10];
    std::string d, dots;
    const std::size_t n = series[s].y.size();
    const auto drawn = [&](std::size_t i) {
      return i < n && std::isfinite(fx(x_of(series[s], i))) && std::isfinite(fx(series[s].y[i]));
    };
    for (std::size_t i = 0; i < n; ++i) {
      if (!drawn(i))
        continue;
      const double x = X(fx(x_of(series[s], i))), y = Y(fx(series[s].y[i]));
      const bool pen = i > 0 && drawn(i - 1);
      std::snprintf(buf, sizeof buf, "%c%.1f %.1f ", pen ? 'L' : 'M', x, y);
      d += buf;
      if (!pen && !drawn(i + 1)) {  // a point with no line to either side: a dot, seen
        std::snprintf(buf, sizeof buf, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"2.5\" fill=\"%s\"/>\n",
                      x, y, c);
        dots += buf;
      }
    }
    out << "<path d=\"" << d << "\" fill=\"none\" stroke=\"" << c << "\" stroke-width=\"1.6\"/>\n"
        << dots;
    std::snprintf(buf, sizeof buf,
                  "<rect x=\"%g\" y=\"%g\" width=\"14\" height=\"4\" fill=\"%s\"/>"
                  "<text x=\"%g\" y=\"%g\">",
                  W - R + 12, T + 8 + 16.0 * static_cast<double>(s), c, W - R + 30,
                  T + 13 + 16.0 * static_cast<double>(s));
    out << buf << svg_escape(series[s].name) << "</text>\n";
  }
  out << "</svg>\n";
  out.flush();
  if (!out)
    throw std::runtime_error(path + ": cannot write");
}

/// `v` to 3 significant figures for reading ("44.4", "96.7", "1.31", "163"), whole from 1000.
[[nodiscard]] inline std::string sig3(double v) {
  if (!std::isfinite(v))
    return "-";
  char buf[32];
  if (std::abs(v) >= 1000.0)
    std::snprintf(buf, sizeof buf, "%.0f", v);
  else
    std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

/// A colour per name, stable across a report: distinct hues for the first two dozen.
[[nodiscard]] inline std::string name_colour(std::size_t k) {
  static constexpr const char* hues[] = {
      "#4e79a7", "#f28e2b", "#59a14f", "#e15759", "#76b7b2", "#edc948", "#b07aa1", "#ff9da7",
      "#9c755f", "#bab0ac", "#86bcb6", "#d37295", "#8cd17d", "#b6992d", "#499894", "#1f3b73",
      "#a0522d", "#2e8b57", "#7b1fa2", "#c0c000", "#00838f", "#5d4037", "#ef6c00", "#303030"};
  return hues[k % (sizeof hues / sizeof hues[0])];
}

/// One row of a timeline: a name per frame (empty: nothing that frame).
struct TimelineRow {
  std::string label;
  std::vector<std::string> names;
};

/// Timeline strips as SVG: per row one coloured cell per frame, the same name the same colour in
/// every row, a legend under them; hovering a cell names its frame and its name.
inline void write_svg_timeline(const std::string& path, const std::string& title,
                               const std::vector<TimelineRow>& rows) {
  std::vector<std::string> names;  // in order of appearance
  std::size_t frames = 0;
  for (const auto& r : rows) {
    frames = std::max(frames, r.names.size());
    for (const auto& n : r.names)
      if (!n.empty() && std::find(names.begin(), names.end(), n) == names.end())
        names.push_back(n);
  }
  const auto colour = [&](const std::string& n) {
    return name_colour(
        static_cast<std::size_t>(std::find(names.begin(), names.end(), n) - names.begin()));
  };
  const double left = 90, width = 1100, row_h = 22, top = 28;
  const double cell = frames > 0 ? width / static_cast<double>(frames) : width;
  const std::size_t legend_rows = (names.size() + 5) / 6;
  const double height =
      top + row_h * static_cast<double>(rows.size()) + 26 + 18 * static_cast<double>(legend_rows);
  std::ofstream out(path);
  out << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << left + width + 10 << "\" height=\""
      << height << "\" font-family=\"sans-serif\" font-size=\"12\">\n"
      << "<text x=\"" << left << "\" y=\"18\" font-size=\"14\">" << svg_escape(title) << " ("
      << frames << " frames)</text>\n";
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const double y = top + row_h * static_cast<double>(k);
    out << "<text x=\"" << left - 6 << "\" y=\"" << y + 15 << "\" text-anchor=\"end\">"
        << svg_escape(rows[k].label) << "</text>\n";
    for (std::size_t f = 0; f < rows[k].names.size(); ++f) {
      const std::string& n = rows[k].names[f];
      if (n.empty())
        continue;
      out << "<rect x=\"" << left + cell * static_cast<double>(f) << "\" y=\"" << y << "\" width=\""
          << std::max(cell, 0.5) << "\" height=\"" << row_h - 4 << "\" fill=\"" << colour(n)
          << "\"><title>frame " << f << ": " << svg_escape(n) << "</title></rect>\n";
    }
  }
  const double ly = top + row_h * static_cast<double>(rows.size()) + 16;
  for (std::size_t k = 0; k < names.size(); ++k) {
    const double x = left + 180.0 * static_cast<double>(k % 6);
    const double y = ly + 18.0 * static_cast<double>(k / 6);
    out << "<rect x=\"" << x << "\" y=\"" << y - 10 << "\" width=\"12\" height=\"12\" fill=\""
        << colour(names[k]) << "\"/><text x=\"" << x + 16 << "\" y=\"" << y << "\">"
        << svg_escape(names[k]) << "</text>\n";
  }
  out << "</svg>\n";
  out.flush();
  if (!out)
    throw std::runtime_error(path + ": cannot write");
}

/// A heat map of per-frame values in [0, 1] (rows: series, columns: frames; darker is higher,
/// NaN left blank), frames binned to at most 600 columns, and `winner` (a row index per frame,
/// -1 none) marked by a dot in its cell; hovering a cell gives its row, frame and value.
inline void write_svg_heatmap(const std::string& path, const std::string& title,
                              const std::vector<Series>& rows, const std::vector<int>& winner) {
  std::size_t frames = winner.size();
  for (const auto& r : rows)
    frames = std::max(frames, r.y.size());
  const std::size_t bin = std::max<std::size_t>(1, (frames + 599) / 600);
  const std::size_t columns = (frames + bin - 1) / bin;
  const double left = 110, width = 1080, row_h = 16, top = 28;
  const double cell = columns > 0 ? width / static_cast<double>(columns) : width;
  const double height = top + row_h * static_cast<double>(rows.size()) + 24;
  std::ofstream out(path);
  out << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << left + width + 10 << "\" height=\""
      << height << "\" font-family=\"sans-serif\" font-size=\"11\">\n"
      << "<text x=\"" << left << "\" y=\"18\" font-size=\"14\">" << svg_escape(title)
      << " (darker: more probable; dot: the chosen template"
      << (bin > 1 ? ", " + std::to_string(bin) + " frames a column" : std::string())
      << ")</text>\n";
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const double y = top + row_h * static_cast<double>(k);
    out << "<text x=\"" << left - 6 << "\" y=\"" << y + 12 << "\" text-anchor=\"end\">"
        << svg_escape(rows[k].name) << "</text>\n";
    for (std::size_t c = 0; c < columns; ++c) {
      double sum = 0;
      int n = 0, won = 0;
      for (std::size_t f = c * bin; f < std::min(frames, (c + 1) * bin); ++f) {
        if (f < rows[k].y.size() && std::isfinite(rows[k].y[f])) {
          sum += rows[k].y[f];
          ++n;
        }
        won += f < winner.size() && winner[f] == static_cast<int>(k) ? 1 : 0;
      }
      const double x = left + cell * static_cast<double>(c);
      if (n > 0) {
        const double p = std::clamp(sum / n, 0.0, 1.0);
        const int shade = static_cast<int>(std::lround(245 - 200 * p));
        out << "<rect x=\"" << x << "\" y=\"" << y << "\" width=\"" << std::max(cell, 0.5)
            << "\" height=\"" << row_h - 1 << "\" fill=\"rgb(" << shade << "," << shade
            << ",255)\">"
            << "<title>" << svg_escape(rows[k].name) << ", frame " << c * bin << ": p "
            << sig3(sum / n) << "</title></rect>\n";
      }
      if (won > 0)
        out << "<circle cx=\"" << x + cell / 2 << "\" cy=\"" << y + row_h / 2 - 0.5 << "\" r=\""
            << std::clamp(cell / 3, 1.0, 4.0) << "\" fill=\"#e15759\"/>\n";
    }
  }
  out << "</svg>\n";
  out.flush();
  if (!out)
    throw std::runtime_error(path + ": cannot write");
}

/// Per-frame series (x = the frame index) on linear axes.
inline void write_svg_plot(const std::string& path, const std::string& title,
                           const std::string& y_label, const std::vector<Series>& series) {
  write_svg_xy(path, title, "frame", y_label, series, false);
}

}  // namespace handpose::examples
