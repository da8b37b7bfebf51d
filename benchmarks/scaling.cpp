// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
//
// scaling: time and memory against input size (issue #7) for ICP (model 500..50k points onto
// 15k; 3k onto 5k..300k), RANSAC (10k..1.2M points: the Kinect-like frame rendered from 128 x 96
// to 1280 x 960), DBSCAN (5k..1M points at constant density) and a whole tracking frame (QVGA,
// VGA, SXGA). Each size's memory is measured in a child process of its own, so its peak is its
// own: the peak resident memory the algorithm added over its input (Linux: VmHWM, reset after
// the input is made). Times come from one child holding every size of a curve, in rounds that
// run each size once in turn, so neighbouring sizes are compared on the same moments of this
// noisy machine. Prints a table with the fitted growth exponent and each neighbouring pair's
// growth against n log n, writes JSON and one log-log SVG per algorithm.
//
//   scaling [--quick] [--reps ROUNDS] [--out DIR] [--json FILE]
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <handpose/matching.hpp>
#include <handpose/registration.hpp>
#include <handpose/segmentation.hpp>
#include <handpose/synth.hpp>
#include <support/clouds.hpp>
#include <support/registration_data.hpp>
#include <support/scenes.hpp>

#include "common/report.hpp"
#include "proc_stats.hpp"

namespace {

namespace ht = handpose::test;
namespace hs = handpose::synth;
using Cloud = std::vector<Eigen::Vector3f>;

using bench::now_ms;
using bench::status_kb;

// Megabytes of n float points.
double mb(std::size_t n) {
  return static_cast<double>(n) * 12.0 / (1 << 20);
}

struct Point {
  double n = 0;         // input size (points)
  double ms = 0;        // median time over the rounds
  double extra_mb = 0;  // peak resident memory added by the algorithm
  double input_mb = 0;  // the input's own size
};

/// Makes one size's input (untimed): sets n and input_mb and returns the run to time.
using Setup = std::function<std::function<void()>(double& n, double& input_mb)>;

/// Runs fn in a child process and returns the doubles it produced (through a pipe).
std::vector<double> in_child(const std::function<std::vector<double>()>& fn) {
  int fd[2];
  if (pipe(fd) != 0)
    throw std::runtime_error("pipe failed");
  const pid_t pid = fork();
  if (pid < 0)
    throw std::runtime_error("fork failed");
  if (pid == 0) {
    close(fd[0]);
    int rc = 0;
    try {
      const std::vector<double> v = fn();
      const std::size_t count = v.size();
      const auto put = [&](const void* p, std::size_t bytes) {
        if (write(fd[1], p, bytes) != static_cast<ssize_t>(bytes))
          rc = 1;
      };
      put(&count, sizeof count);
      put(v.data(), count * sizeof(double));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "scaling (child): %s\n", e.what());
      rc = 1;
    }
    _exit(rc);
  }
  close(fd[1]);
  const auto get = [&](void* p, std::size_t bytes) {
    auto* at = static_cast<char*>(p);
    while (bytes > 0) {
      const ssize_t got = read(fd[0], at, bytes);
      if (got <= 0)
        return false;
      at += got;
      bytes -= static_cast<std::size_t>(got);
    }
    return true;
  };
  std::size_t count = 0;
  std::vector<double> v;
  bool ok = get(&count, sizeof count);
  if (ok) {
    v.resize(count);
    ok = get(v.data(), count * sizeof(double));
  }
  close(fd[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  if (!ok || !WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw std::runtime_error("a measurement's child process failed");
  return v;
}

struct Pair {
  double ratio = 0;  // median over the rounds of t(larger) / t(smaller), measured together
  double nlogn = 0;  // what n log n allows: (n2 ln n2) / (n1 ln n1)
};

struct Curve {
  std::string name, what;
  std::vector<Point> points;
  std::vector<Pair> pairs;  // between neighbouring sizes
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 == 1 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

/// Measures a curve. Memory: one child process per size (its input made, VmHWM reset, one cold
/// and one warm run), so each peak is that size's own. Time: one child process holding every
/// size's input, one cold run each, then `rounds` rounds running every size once in turn: the
/// sizes share the machine's moments (this VM's speed swings by a third over seconds), each
/// size's time is its median over the rounds and each neighbouring pair's growth the median
/// of its per-round ratios.
Curve measure(std::string name, std::string what, int rounds, const std::vector<Setup>& setups) {
  Curve c{std::move(name), std::move(what), {}, {}};
  for (const auto& setup : setups) {
    const auto v = in_child([&] {
      Point p;
      const auto run = setup(p.n, p.input_mb);
      bench::reset_peak();
      const long rss0 = status_kb("VmRSS");
      run();  // cold: the first call allocates its workspaces
      run();
      p.extra_mb = static_cast<double>(status_kb("VmHWM") - rss0) / 1024.0;
      return std::vector<double>{p.n, p.input_mb, p.extra_mb};
    });
    c.points.push_back({v[0], 0.0, v[2], v[1]});
  }
  const std::size_t sizes = setups.size();
  const auto t = in_child([&] {
    std::vector<std::function<void()>> runs;
    for (const auto& setup : setups) {
      double n = 0, input_mb = 0;
      runs.push_back(setup(n, input_mb));
      runs.back()();  // cold
    }
    std::vector<double> ms(sizes * static_cast<std::size_t>(rounds));
    for (std::size_t r = 0; r < static_cast<std::size_t>(rounds); ++r) {
      for (std::size_t i = 0; i < sizes; ++i) {
        const double t0 = now_ms();
        runs[i]();
        ms[r * sizes + i] = now_ms() - t0;
      }
    }
    return ms;
  });
  const auto at = [&](std::size_t r, std::size_t i) { return t[r * sizes + i]; };
  for (std::size_t i = 0; i < sizes; ++i) {
    std::vector<double> v;
    for (std::size_t r = 0; r < static_cast<std::size_t>(rounds); ++r)
      v.push_back(at(r, i));
    c.points[i].ms = median(v);
  }
  for (std::size_t i = 0; i + 1 < sizes; ++i) {
    std::vector<double> v;
    for (std::size_t r = 0; r < static_cast<std::size_t>(rounds); ++r)
      v.push_back(at(r, i + 1) / at(r, i));
    const double n1 = c.points[i].n, n2 = c.points[i + 1].n;
    c.pairs.push_back({median(v), n2 * std::log(n2) / (n1 * std::log(n1))});
  }
  return c;
}

/// Least-squares slope of log(ms) against log(n): t ~ n^slope.
double growth(const std::vector<Point>& pts) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  const double m = static_cast<double>(pts.size());
  for (const auto& p : pts) {
    const double x = std::log(p.n), y = std::log(p.ms);
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
  }
  return (m * sxy - sx * sy) / (m * sxx - sx * sx);
}

// The Kinect-like frame (wall, table, hand and arm) at w x h; its finite points.
Cloud frame_points(int w, int h) {
  ht::Camera cam;
  cam.width = w;
  cam.height = h;
  cam.fx = cam.fy = 575.8 * w / 640.0;
  cam.cx = (w - 1) / 2.0;
  cam.cy = (h - 1) / 2.0;
  Cloud out;
  for (const auto& p : ht::render(ht::vga_scene_parts(), 1, {}, cam).points) {
    if (p.allFinite())
      out.push_back(p);
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  int reps = 9;  // rounds of the timing pass
  std::string out_dir = ".", json;
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    if (a == "--quick") {
      quick = true;
    } else if (a == "--reps" && k + 1 < argc) {
      reps = std::max(1, std::atoi(argv[++k]));
    } else if (a == "--out" && k + 1 < argc) {
      out_dir = argv[++k];
    } else if (a == "--json" && k + 1 < argc) {
      json = argv[++k];
    } else {
      std::fprintf(stderr, "usage: scaling [--quick] [--reps ROUNDS] [--out DIR] [--json FILE]\n");
      return 2;
    }
  }
  std::vector<Curve> curves;
  try {
    // ICP, 30 iterations, target tree included: the model grows onto a 15k target, then a 3k
    // model onto a growing target (the benchmark's hand-sized surface, 10 deg / 2 cm).
    const std::vector<std::size_t> models =
        quick ? std::vector<std::size_t>{500, 5000}
              : std::vector<std::size_t>{500, 1000, 2000, 5000, 10000, 20000, 50000};
    const std::vector<std::size_t> targets =
        quick ? std::vector<std::size_t>{5000, 50000}
              : std::vector<std::size_t>{5000, 15000, 50000, 100000, 300000};
    const auto icp_run = [](std::size_t nm, std::size_t nt, bool model_axis) {
      return [nm, nt, model_axis](double& n, double& input_mb) {
        auto d = std::make_shared<ht::SurfacePair>(ht::hand_pair(1, 0.1745, 0.02, nm, nt));
        n = static_cast<double>(model_axis ? nm : nt);
        input_mb = static_cast<double>(nm + nt) * 12.0 / (1 << 20);
        auto scratch = std::make_shared<handpose::IcpScratch>();  // kept from run to run
        return std::function<void()>([d, scratch] {
          const handpose::KdTree tree(d->data);
          handpose::IcpParams p;
          p.tolerance = 0.0;
          (void)handpose::icp(d->model, tree, p, Eigen::Isometry3d::Identity(), *scratch);
        });
      };
    };
    std::vector<Setup> icp_m, icp_t;
    for (const auto nm : models)
      icp_m.push_back(icp_run(nm, 15000, true));
    curves.push_back(measure("icp_model", "ICP, model points onto 15k", reps, icp_m));
    for (const auto nt : targets)
      icp_t.push_back(icp_run(3000, nt, false));
    curves.push_back(measure("icp_target", "ICP, 3k onto target points", reps, icp_t));

    // RANSAC plane (adaptive, threshold 10 mm) on the frame from 128 x 96 to 1280 x 960.
    const std::vector<std::pair<int, int>> sizes =
        quick ? std::vector<std::pair<int, int>>{{128, 96}, {320, 240}}
              : std::vector<std::pair<int, int>>{{128, 96},  {160, 120}, {320, 240},
                                                 {640, 480}, {960, 720}, {1280, 960}};
    // The frames at every size, each timed on `run` (made once per size, in the child).
    const auto on_frames = [&](void (*run)(const Cloud&)) {
      std::vector<Setup> out;
      for (const auto& [w, h] : sizes) {
        out.push_back([w = w, h = h, run](double& n, double& input_mb) {
          auto pts = std::make_shared<Cloud>(frame_points(w, h));
          n = static_cast<double>(pts->size());
          input_mb = mb(pts->size());
          return std::function<void()>([pts, run] { run(*pts); });
        });
      }
      return out;
    };
    curves.push_back(
        measure("ransac", "fit_plane_ransac, frame points", reps, on_frames([](const Cloud& pts) {
                  (void)handpose::fit_plane_ransac(pts, {.distance_threshold = 0.01, .seed = 1});
                })));

    // KdTree construction (nanoflann's index, built at the first query) over the same frames,
    // in the sensor's row order: ICP builds it once per target, so icp_target includes it
    // whenever a query leaves the ICP grid's reach.
    curves.push_back(
        measure("kdtree", "KdTree build, frame points", reps, on_frames([](const Cloud& pts) {
                  const handpose::KdTree tree(pts);
                  (void)tree.nearest(pts.front());
                })));

    // DBSCAN (eps 10 mm, minPts 10) on blobs and noise at the density of the 20k benchmark:
    // the blobs' sigma and the noise cube grow with the cube root of n.
    const std::vector<std::size_t> dbscan_sizes =
        quick ? std::vector<std::size_t>{5000, 20000}
              : std::vector<std::size_t>{5000, 20000, 100000, 300000, 1000000};
    std::vector<Setup> dbscan;
    for (const auto total : dbscan_sizes) {
      dbscan.push_back([total](double& n, double& input_mb) {
        const double s = std::cbrt(static_cast<double>(total) / 20000.0);
        auto pts =
            std::make_shared<Cloud>(ht::blobs(3, total * 3 / 10, 3, 0.02 * s, total / 10, 0.3 * s));
        n = static_cast<double>(pts->size());
        input_mb = static_cast<double>(pts->size()) * 12.0 / (1 << 20);
        auto ws = std::make_shared<handpose::ClusterWorkspace>();
        return std::function<void()>([pts, ws] {
          (void)handpose::cluster_dbscan(*pts, {.eps = 0.01, .min_points = 10}, *ws);
        });
      });
    }
    curves.push_back(measure("dbscan", "cluster_dbscan, points", reps, dbscan));

    // A whole tracking frame of `static` (palm, gun, fist) at QVGA, VGA and SXGA: each run is
    // the next frame after the estimator has found the hand.
    const std::vector<std::pair<int, int>> cams =
        quick ? std::vector<std::pair<int, int>>{{320, 240}}
              : std::vector<std::pair<int, int>>{{320, 240}, {640, 480}, {1280, 1024}};
    std::vector<Setup> frame;
    for (const auto& [w, h] : cams) {
      frame.push_back([w = w, h = h](double& n, double& input_mb) {
        hs::SequenceParams sp;
        sp.seed = 1;
        sp.camera.width = w;
        sp.camera.height = h;
        sp.camera.fx = sp.camera.fy = 575.8 * w / 640.0;
        sp.camera.cx = (w - 1) / 2.0;
        sp.camera.cy = (h - 1) / 2.0;
        const auto seq = hs::make_sequence("static", sp);
        auto frames = std::make_shared<std::vector<Cloud>>();
        for (std::size_t i = 0; i < 12; ++i)
          frames->push_back(seq.render(i).points);
        n = static_cast<double>(w) * h;
        input_mb = mb(frames->front().size() * frames->size());
        handpose::TemplateSet templates;
        const auto all = hs::make_templates();
        for (const char* t : {"palm", "gun", "fist"})
          templates.add(all.at(t));
        handpose::EstimatorParams p;
        p.matcher.mode = handpose::MatchMode::gestures;
        p.matcher.seed = 1;
        auto est = std::make_shared<handpose::HandPoseEstimator>(templates, p);
        (void)est->process(frames->front());
        auto next = std::make_shared<std::size_t>(1);
        return std::function<void()>([frames, est, next] {
          (void)est->process((*frames)[*next]);
          *next = *next + 1 < frames->size() ? *next + 1 : 1;
        });
      });
    }
    curves.push_back(
        measure("frame", "HandPoseEstimator::process, tracking frame pixels", reps, frame));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "scaling: %s\n", e.what());
    return 1;
  }

  std::printf("%-11s %10s %11s %12s %11s\n", "curve", "n", "median ms", "extra MB", "input MB");
  for (const auto& c : curves) {
    for (const auto& p : c.points) {
      std::printf("%-11s %10.0f %11.3f %12.1f %11.1f\n", c.name.c_str(), p.n, p.ms, p.extra_mb,
                  p.input_mb);
    }
    std::printf("%-11s growth: time ~ n^%.2f\n", c.name.c_str(), growth(c.points));
  }
  std::printf("\nneighbouring sizes (median of the per-round ratios) against n log n:\n");
  bool all_within = true;
  for (const auto& c : curves) {
    for (std::size_t i = 0; i < c.pairs.size(); ++i) {
      const Pair& q = c.pairs[i];
      const bool within = q.ratio <= q.nlogn;
      all_within = all_within && within;
      std::printf("%-11s %10.0f -> %-10.0f %6.2fx  (n log n %5.2fx)  %s\n", c.name.c_str(),
                  c.points[i].n, c.points[i + 1].n, q.ratio, q.nlogn,
                  within ? "within" : "grows faster");
    }
  }
  std::printf("every neighbouring pair within n log n: %s\n", all_within ? "yes" : "no");
  for (const auto& c : curves) {
    namespace ex = handpose::examples;
    ex::Series t{"time [ms]", {}, {}}, m{"extra memory [MB]", {}, {}};
    for (const auto& p : c.points) {
      t.x.push_back(p.n);
      t.y.push_back(p.ms);
      m.x.push_back(p.n);
      m.y.push_back(std::max(p.extra_mb, 0.01));
    }
    // n and n log n through the first point, for the eye.
    ex::Series lin{"~ n", {}, {}}, nlogn{"~ n log n", {}, {}};
    const Point& p0 = c.points.front();
    for (const auto& p : c.points) {
      lin.x.push_back(p.n);
      lin.y.push_back(p0.ms * p.n / p0.n);
      nlogn.x.push_back(p.n);
      nlogn.y.push_back(p0.ms * (p.n * std::log(p.n)) / (p0.n * std::log(p0.n)));
    }
    ex::write_svg_xy(out_dir + "/scaling_" + c.name + ".svg", c.what, "n", "ms / MB",
                     {t, m, lin, nlogn}, true);
  }
  if (!json.empty()) {
    std::ofstream out(json);
    out << "{\n";
    for (std::size_t k = 0; k < curves.size(); ++k) {
      const auto& c = curves[k];
      out << "  \"" << c.name << "\": {\"growth_exponent\": " << growth(c.points)
          << ", \"points\": [";
      for (std::size_t i = 0; i < c.points.size(); ++i) {
        const auto& p = c.points[i];
        out << (i ? ", " : "") << "{\"n\": " << p.n << ", \"median_ms\": " << p.ms
            << ", \"extra_mb\": " << p.extra_mb << ", \"input_mb\": " << p.input_mb << "}";
      }
      out << "], \"pairs\": [";
      for (std::size_t i = 0; i < c.pairs.size(); ++i) {
        out << (i ? ", " : "") << "{\"from\": " << c.points[i].n
            << ", \"to\": " << c.points[i + 1].n << ", \"ratio\": " << c.pairs[i].ratio
            << ", \"nlogn\": " << c.pairs[i].nlogn << "}";
      }
      out << "]}" << (k + 1 < curves.size() ? "," : "") << "\n";
    }
    out << "}\n";
  }
  return 0;
}
