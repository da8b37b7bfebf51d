// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
//
// compare: handpose, PCL and Open3D side by side (issue #7), interleaved in one process on
// identical inputs, with the quality each reached next to its time.
//
//   compare [--data DIR] [--threads 1,2] [--reps N] [--trials N] [--only TASK,...]
//           [--json FILE]
//
// Tasks: icp_hand (3k -> 15k, 30 iterations), icp_3dmatch (the 3DMatch kitchen pair, 5 deg /
// 5 cm off the truth, 30 iterations), stochastic (the paper's 50 x 10 + 30 from each library's
// ICP calls, and handpose::stochastic_icp), plane (RANSAC on a VGA Kinect-like frame, adaptive
// and all 1000 iterations), dbscan and euclidean (20k points), kdtree (build and 1-NN at 15k
// and 260k points).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <handpose/core/version.hpp>
#include <handpose/registration.hpp>
#include <handpose/segmentation.hpp>
#include <support/clouds.hpp>
#include <support/registration_data.hpp>
#include <support/scenes.hpp>

#include "compare.hpp"
#include "io/gt_log.hpp"
#include "io/ply.hpp"

#ifndef HANDPOSE_REAL_DATA_DIR
#define HANDPOSE_REAL_DATA_DIR "../shared/data/real"
#endif

namespace {

using compare::Cloud;
using compare::IcpOut;
using compare::IcpSession;
using compare::Library;
using compare::PlaneOut;
namespace ht = handpose::test;

// --- handpose as a Library -----------------------------------------------------------------

int g_threads = 1;  // handpose's num_threads for what follows

class HandposeIcp final : public IcpSession {
 public:
  HandposeIcp(const Cloud& model, const Cloud& target, double max_distance)
      : model_(&model), tree_(target), max_distance_(max_distance) {}
  IcpOut run(const Eigen::Isometry3d& initial, int iterations, bool) override {
    handpose::IcpParams p;
    p.max_iterations = iterations;
    p.tolerance = 0.0;  // every iteration
    p.max_correspondence_distance = max_distance_;
    p.num_threads = g_threads;
    const auto r = handpose::icp(*model_, tree_, p, initial, scratch_);
    return {r.T_target_source, r.rmse, r.fitness};
  }

 private:
  handpose::IcpScratch scratch_;  // kept from run to run, as a loop over frames keeps it
  const Cloud* model_;
  handpose::KdTree<Cloud> tree_;
  double max_distance_;
};

Library handpose_library() {
  Library lib;
  lib.name = "handpose";
  lib.version = std::to_string(HANDPOSE_VERSION_MAJOR) + "." +
                std::to_string(HANDPOSE_VERSION_MINOR) + "." +
                std::to_string(HANDPOSE_VERSION_PATCH);
  lib.threaded = true;
  lib.icp = [](const Cloud& model, const Cloud& target, double max_distance) {
    return std::function<std::unique_ptr<IcpSession>()>([&model, &target, max_distance] {
      return std::unique_ptr<IcpSession>(new HandposeIcp(model, target, max_distance));
    });
  };
  lib.plane = [](const Cloud& cloud, double threshold, int iterations, bool adaptive) {
    return std::function<PlaneOut()>([&cloud, threshold, iterations, adaptive] {
      handpose::PlaneRansacParams p;
      p.distance_threshold = threshold;
      p.max_iterations = iterations;
      if (!adaptive)
        p.confidence = 1.0;
      p.seed = 1;
      p.num_threads = g_threads;
      const auto fit = handpose::fit_plane_ransac(cloud, p);
      return PlaneOut{fit.plane, fit.inliers.size()};
    });
  };
  // A ClusterWorkspace is kept between calls, as a tracking loop keeps it.
  lib.dbscan = [](const Cloud& cloud, double eps, std::size_t min_points) {
    auto ws = std::make_shared<handpose::ClusterWorkspace>();
    return std::function<std::vector<int>()>([&cloud, eps, min_points, ws] {
      handpose::DbscanParams p;
      p.eps = eps;
      p.min_points = min_points;
      p.num_threads = g_threads;
      const auto c = handpose::cluster_dbscan(cloud, p, *ws);
      return std::vector<int>(c.labels.begin(), c.labels.end());
    });
  };
  lib.euclidean = [](const Cloud& cloud, double eps, std::size_t min_points) {
    auto ws = std::make_shared<handpose::ClusterWorkspace>();
    return std::function<std::vector<int>()>([&cloud, eps, min_points, ws] {
      handpose::EuclideanClusterParams p;
      p.tolerance = eps;
      p.min_cluster_size = min_points;
      p.num_threads = g_threads;
      const auto c = handpose::euclidean_clusters(cloud, p, *ws);
      return std::vector<int>(c.labels.begin(), c.labels.end());
    });
  };
  lib.kd_build = [](const Cloud& data) {
    return std::function<double()>([&data] {
      const handpose::KdTree tree(data);
      (void)tree.nearest(data.front());  // the index is built by the first query
      return 0.0;
    });
  };
  lib.kd_query = [](const Cloud& data, const Cloud& queries) {
    auto tree = std::make_shared<handpose::KdTree<Cloud>>(data);
    (void)tree->nearest(data.front());
    return std::function<double()>([tree, &queries] {
      double sum = 0.0;
      for (const auto& q : queries) {
        if (const auto hit = tree->nearest(q))
          sum += hit->squared_distance;
      }
      return sum;
    });
  };
  lib.set_threads = [](int n) { g_threads = n; };
  return lib;
}

// --- measurement ---------------------------------------------------------------------------

double now_ms() {
  return std::chrono::duration<double, std::milli>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

double median(std::vector<double> v) {
  if (v.empty())
    return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 == 1 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

struct Row {
  std::string task, library;
  int threads = 1;
  double median_ms = 0.0;
  double ratio = 1.0;  // this library's time / handpose's on the same task and threads
  std::map<std::string, double> quality;
};

std::vector<Row> g_rows;

/// Runs each entry `reps` times, interleaved (entry 0, 1, ..., then again), and records the
/// median time of each; `quality` reads what the entry's last run produced.
template <class Result>
struct Entry {
  std::string library;
  std::function<Result()> run;
  std::function<std::map<std::string, double>(const Result&)> quality;
};

template <class Result>
void measure(const std::string& task, int threads, int reps, std::vector<Entry<Result>> entries) {
  std::vector<std::vector<double>> times(entries.size());
  std::vector<Result> last(entries.size());
  for (int r = 0; r < reps; ++r) {
    for (std::size_t e = 0; e < entries.size(); ++e) {
      const double t0 = now_ms();
      last[e] = entries[e].run();
      times[e].push_back(now_ms() - t0);
    }
  }
  const double base = median(times[0]);  // entry 0 is handpose
  for (std::size_t e = 0; e < entries.size(); ++e) {
    Row row;
    row.task = task;
    row.library = entries[e].library;
    row.threads = threads;
    row.median_ms = median(times[e]);
    row.ratio = row.median_ms / base;
    row.quality = entries[e].quality(last[e]);
    std::printf("  %-14s %-28s %d  %10.2f ms  %7.2fx", task.c_str(), row.library.c_str(), threads,
                row.median_ms, row.ratio);
    for (const auto& [k, v] : row.quality)
      std::printf("  %s %.4g", k.c_str(), v);
    std::printf("\n");
    std::fflush(stdout);
    g_rows.push_back(row);
  }
}

// --- quality -------------------------------------------------------------------------------

std::map<std::string, double> pose_quality(const Eigen::Isometry3d& T,
                                           const Eigen::Isometry3d& truth,
                                           const Eigen::Vector3d& at, const Cloud& model,
                                           const handpose::KdTree<Cloud>& target) {
  const auto e = ht::pose_error_at(T, truth, at);
  return {{"rot_err_deg", e.rotation_deg},
          {"trans_err_mm", e.translation_m * 1e3},
          {"rmse_mm", handpose::rmse(model, T, target) * 1e3}};
}

/// Adjusted Rand index of two labelings (each -1 a cluster of its own, as noise is no group).
double adjusted_rand(const std::vector<int>& a, const std::vector<int>& b) {
  const std::size_t n = a.size();
  std::map<std::pair<long, long>, double> joint;
  std::map<long, double> ra, rb;
  for (std::size_t i = 0; i < n; ++i) {
    const long la = a[i] >= 0 ? a[i] : -1 - static_cast<long>(i);
    const long lb = b[i] >= 0 ? b[i] : -1 - static_cast<long>(i);
    joint[{la, lb}] += 1;
    ra[la] += 1;
    rb[lb] += 1;
  }
  const auto c2 = [](double x) { return x * (x - 1) / 2; };
  double sj = 0, sa = 0, sb = 0;
  for (const auto& [k, v] : joint)
    sj += c2(v);
  for (const auto& [k, v] : ra)
    sa += c2(v);
  for (const auto& [k, v] : rb)
    sb += c2(v);
  const double expected = sa * sb / c2(static_cast<double>(n));
  const double top = 0.5 * (sa + sb) - expected;
  return top == 0 ? 1.0 : (sj - expected) / top;
}

std::size_t cluster_count(const std::vector<int>& labels) {
  int most = -1;
  for (const int l : labels)
    most = std::max(most, l);
  return static_cast<std::size_t>(most + 1);
}

// --- tasks ---------------------------------------------------------------------------------

struct Options {
  std::string data = HANDPOSE_REAL_DATA_DIR;
  std::vector<int> threads{1, 2};
  int reps = 5;
  int trials = 10;
  std::vector<std::string> only;
  std::string json;
  [[nodiscard]] bool wants(const std::string& task) const {
    return only.empty() || std::find(only.begin(), only.end(), task) != only.end();
  }
};

// ICP, 30 fixed iterations, the session (target search structure) built inside the timing.
void icp_task(const std::string& task, const std::vector<Library>& libs, const Cloud& model,
              const Cloud& target, const Eigen::Isometry3d& initial, const Eigen::Isometry3d& truth,
              double max_distance, int threads, int reps) {
  const handpose::KdTree<Cloud> check(target);
  const Eigen::Vector3d at = ht::centroid(model);  // errors at the model centroid
  std::vector<Entry<Eigen::Isometry3d>> entries;
  for (const auto& lib : libs) {
    if (!lib.icp || (threads > 1 && !lib.threaded))
      continue;
    auto make = lib.icp(model, target, max_distance);
    entries.push_back(
        {lib.name, [make, initial] { return make()->run(initial, 30, false).T; },
         [&](const Eigen::Isometry3d& T) { return pose_quality(T, truth, at, model, check); }});
  }
  measure(task, threads, reps, std::move(entries));
}

// The paper's stochastic ICP from each library's ICP calls: restarts x 10 iterations from
// random rotations (uniform) about the target's centroid plus N(0, 0.1^2) offsets, the best by
// RMSE refined by 30; and handpose::stochastic_icp itself. Trials: the model turned by up to
// 90 deg and moved 5 cm; a success is within 2 deg / 5 mm.
void stochastic_task(const std::vector<Library>& libs, int threads, int trials) {
  std::vector<ht::SurfacePair> data;
  for (int t = 0; t < trials; ++t) {
    const double angle = (90.0 * (t + 1) / trials) * std::numbers::pi / 180.0;
    data.push_back(ht::rotated_pair(100 + static_cast<std::uint64_t>(t), angle));
  }
  std::vector<std::string> names;
  std::vector<std::function<Eigen::Isometry3d(const ht::SurfacePair&)>> runs;
  for (const auto& lib : libs) {
    if (!lib.icp || (threads > 1 && !lib.threaded))
      continue;
    names.push_back(lib.name + " (50 x 10 + 30)");
    runs.push_back([&lib](const ht::SurfacePair& d) {
      const auto session = lib.icp(d.model, d.data, std::numeric_limits<double>::infinity())();
      const Eigen::Vector3d c_model = ht::centroid(d.model);
      const Eigen::Vector3d c_data = ht::centroid(d.data);
      handpose::Rng rng(1);
      IcpOut best;
      best.rmse = std::numeric_limits<double>::infinity();
      for (int r = 0; r < 50; ++r) {
        Eigen::Isometry3d T0 = Eigen::Isometry3d::Identity();
        T0.linear() = rng.rotation_within(std::numbers::pi);
        const double sx = rng.normal(), sy = rng.normal(), sz = rng.normal();
        T0.translation() = c_data + 0.1 * Eigen::Vector3d(sx, sy, sz) - T0.linear() * c_model;
        const IcpOut o = session->run(T0, 10, true);
        if (o.rmse < best.rmse)
          best = o;
      }
      return session->run(best.T, 30, false).T;
    });
  }
  names.insert(names.begin(), "handpose::stochastic_icp");
  runs.insert(runs.begin(), [](const ht::SurfacePair& d) {
    const handpose::KdTree tree(d.data);
    handpose::StochasticIcpParams p;
    p.seed = 1;
    p.num_threads = g_threads;
    return handpose::stochastic_icp(d.model, tree, p).T_target_source;
  });
  std::vector<std::vector<double>> times(runs.size());
  std::vector<int> ok(runs.size(), 0);
  for (const auto& d : data) {
    for (std::size_t e = 0; e < runs.size(); ++e) {
      const double t0 = now_ms();
      const Eigen::Isometry3d T = runs[e](d);
      times[e].push_back(now_ms() - t0);
      const auto err = ht::pose_error_at(T, d.truth, ht::centroid(d.model));
      ok[e] += err.rotation_deg <= 2.0 && err.translation_m <= 0.005 ? 1 : 0;
    }
  }
  const double base = median(times[0]);
  for (std::size_t e = 0; e < runs.size(); ++e) {
    Row row;
    row.task = "stochastic";
    row.library = names[e];
    row.threads = threads;
    row.median_ms = median(times[e]);
    row.ratio = row.median_ms / base;
    row.quality = {{"recovered", ok[e]}, {"trials", trials}};
    std::printf("  %-14s %-28s %d  %10.2f ms  %7.2fx  recovered %d of %d\n", "stochastic",
                names[e].c_str(), threads, row.median_ms, row.ratio, ok[e], trials);
    std::fflush(stdout);
    g_rows.push_back(row);
  }
}

void plane_task(const std::vector<Library>& libs, const Cloud& frame, int threads, int reps) {
  const double a = 10.0 * std::numbers::pi / 180.0;
  const Eigen::Vector3d wall_n(std::sin(a), 0.0, -std::cos(a));
  const double wall_d = -wall_n.dot(Eigen::Vector3d(0.0, 0.0, 2.0));
  std::size_t true_inliers = 0;  // points within the threshold of the true wall
  for (const auto& p : frame)
    true_inliers += std::abs(wall_n.dot(p.cast<double>()) + wall_d) <= 0.01 ? 1 : 0;
  for (const bool adaptive : {true, false}) {
    std::vector<Entry<PlaneOut>> entries;
    for (const auto& lib : libs) {
      if (!lib.plane || (threads > 1 && !lib.threaded))
        continue;
      entries.push_back(
          {lib.name, lib.plane(frame, 0.01, 1000, adaptive), [&](const PlaneOut& o) {
             const double c = std::abs(o.plane.head<3>().normalized().dot(wall_n));
             return std::map<std::string, double>{
                 {"normal_err_deg", std::acos(std::min(c, 1.0)) * 180.0 / std::numbers::pi},
                 {"inliers", static_cast<double>(o.inliers)},
                 {"true_inliers", static_cast<double>(true_inliers)}};
           }});
    }
    measure(adaptive ? "plane" : "plane_1000", threads, reps, std::move(entries));
  }
}

void cluster_task(const std::vector<Library>& libs, const Cloud& cloud, bool dbscan, int threads,
                  int reps) {
  std::vector<Entry<std::vector<int>>> entries;
  for (const auto& lib : libs) {
    const auto& make = dbscan ? lib.dbscan : lib.euclidean;
    if (!make || (threads > 1 && !lib.threaded))
      continue;
    entries.push_back({lib.name, make(cloud, 0.01, 10), nullptr});
  }
  // Agreement with handpose's labels (entry 0), computed once its labels are known.
  auto reference = std::make_shared<std::vector<int>>(entries.front().run());
  for (auto& e : entries) {
    e.quality = [reference](const std::vector<int>& labels) {
      return std::map<std::string, double>{{"clusters", static_cast<double>(cluster_count(labels))},
                                           {"ari_vs_handpose", adjusted_rand(labels, *reference)}};
    };
  }
  measure(dbscan ? "dbscan" : "euclidean", threads, reps, std::move(entries));
}

void kdtree_task(const std::vector<Library>& libs, const std::string& size, const Cloud& data,
                 const Cloud& queries, int reps) {
  std::vector<Entry<double>> build, query;
  for (const auto& lib : libs) {
    if (!lib.kd_build)
      continue;
    build.push_back({lib.name, lib.kd_build(data),
                     [](const double&) { return std::map<std::string, double>{}; }});
    query.push_back({lib.name, lib.kd_query(data, queries), nullptr});
  }
  auto reference = std::make_shared<double>(query.front().run());
  for (auto& e : query) {
    e.quality = [reference, n = queries.size()](const double& sum) {
      return std::map<std::string, double>{{"queries", static_cast<double>(n)},
                                           {"sum_d2_rel_diff", (sum - *reference) / *reference}};
    };
  }
  measure("kd_build_" + size, 1, reps, std::move(build));
  measure("kd_1nn_" + size, 1, reps, std::move(query));
}

void write_json(const std::string& path, const std::vector<Library>& libs) {
  std::ofstream out(path);
  out << "{\n  \"machine\": {\"hardware_threads\": " << std::thread::hardware_concurrency()
      << "},\n  \"libraries\": {";
  for (std::size_t i = 0; i < libs.size(); ++i)
    out << (i ? ", " : "") << '"' << libs[i].name << "\": \"" << libs[i].version << '"';
  out << "},\n  \"rows\": [\n";
  for (std::size_t i = 0; i < g_rows.size(); ++i) {
    const Row& r = g_rows[i];
    out << "    {\"task\": \"" << r.task << "\", \"library\": \"" << r.library
        << "\", \"threads\": " << r.threads << ", \"median_ms\": " << r.median_ms
        << ", \"ratio_to_handpose\": " << r.ratio << ", \"quality\": {";
    std::size_t k = 0;
    for (const auto& [name, v] : r.quality)
      out << (k++ ? ", " : "") << '"' << name << "\": " << v;
    out << "}}" << (i + 1 < g_rows.size() ? "," : "") << "\n";
  }
  out << "  ]\n}\n";
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    out.push_back(item);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    const auto next = [&]() -> std::string {
      if (k + 1 >= argc) {
        std::fprintf(stderr, "compare: missing value after %s\n", a.c_str());
        std::exit(2);
      }
      return argv[++k];
    };
    if (a == "--data") {
      opt.data = next();
    } else if (a == "--threads") {
      opt.threads.clear();
      for (const auto& t : split(next()))
        opt.threads.push_back(std::max(1, std::atoi(t.c_str())));
    } else if (a == "--reps") {
      opt.reps = std::max(1, std::atoi(next().c_str()));
    } else if (a == "--trials") {
      opt.trials = std::max(1, std::atoi(next().c_str()));
    } else if (a == "--only") {
      opt.only = split(next());
    } else if (a == "--json") {
      opt.json = next();
    } else {
      std::fprintf(stderr,
                   "usage: compare [--data DIR] [--threads 1,2] [--reps N] [--trials N] "
                   "[--only TASK,...] [--json FILE]\n");
      return 2;
    }
  }
  std::vector<Library> libs{handpose_library()};
#if defined(HANDPOSE_COMPARE_PCL)
  libs.push_back(compare::pcl_library());
#endif
#if defined(HANDPOSE_COMPARE_OPEN3D)
  libs.push_back(compare::open3d_library());
#endif
  std::printf("compare:");
  for (const auto& l : libs)
    std::printf(" %s %s;", l.name.c_str(), l.version.c_str());
  std::printf(" %u hardware threads\n", std::thread::hardware_concurrency());
  try {
    // Inputs, made or read once.
    const ht::SurfacePair hand = ht::hand_pair(1, 10.0 * std::numbers::pi / 180, 0.02);
    const std::string kitchen = opt.data + "/3dmatch_redkitchen/";
    Cloud k_source, k_target, k_large;
    Eigen::Isometry3d k_truth = Eigen::Isometry3d::Identity(), k_initial = k_truth;
    if (opt.wants("icp_3dmatch") || opt.wants("kdtree")) {
      k_source = handpose::io::read_ply(kitchen + "cloud_bin_1.ply");
      k_target = handpose::io::read_ply(kitchen + "cloud_bin_0.ply");
      k_large = handpose::io::read_ply(kitchen + "cloud_bin_4.ply");
      k_truth = handpose::io::read_gt_log_pair(kitchen + "gt.log", 0, 1);
      // 5 deg about the source's centroid (where the truth puts it) and 5 cm off.
      const Eigen::Vector3d c = k_truth * ht::centroid(k_source);
      const Eigen::Matrix3d R =
          Eigen::AngleAxisd(5.0 * std::numbers::pi / 180, Eigen::Vector3d(1, 2, 3).normalized())
              .toRotationMatrix();
      Eigen::Isometry3d delta = Eigen::Isometry3d::Identity();
      delta.linear() = R;
      delta.translation() = c - R * c + Eigen::Vector3d(3, -2, 1).normalized() * 0.05;
      k_initial = delta * k_truth;
      const auto e = ht::pose_error_at(k_initial, k_truth, ht::centroid(k_source));
      std::printf(
          "3DMatch kitchen pair (cloud_bin_1 -> cloud_bin_0, %zu -> %zu points): start "
          "%.2f deg / %.1f mm off the truth at the source centroid\n",
          k_source.size(), k_target.size(), e.rotation_deg, e.translation_m * 1e3);
    }
    Cloud frame;  // the VGA frame's finite points (PCL and Open3D take no holes)
    if (opt.wants("plane")) {
      for (const auto& p : ht::render(ht::vga_scene_parts(), 1).points) {
        if (p.allFinite())
          frame.push_back(p);
      }
    }
    const Cloud blobs = ht::blobs(3, 6000, 3, 0.02, 2000, 0.3);

    std::printf("  %-14s %-28s %s  %13s  %8s  quality\n", "task", "library", "t", "median",
                "ratio");
    for (const int threads : opt.threads) {
      for (auto& l : libs)
        l.set_threads(threads);
      if (opt.wants("icp_hand")) {
        icp_task("icp_hand", libs, hand.model, hand.data, Eigen::Isometry3d::Identity(), hand.truth,
                 std::numeric_limits<double>::infinity(), threads, opt.reps);
      }
      if (opt.wants("icp_3dmatch")) {
        icp_task("icp_3dmatch", libs, k_source, k_target, k_initial, k_truth, 0.05, threads,
                 std::max(1, opt.reps / 2));
      }
      if (opt.wants("stochastic"))
        stochastic_task(libs, threads, opt.trials);
      if (opt.wants("plane"))
        plane_task(libs, frame, threads, opt.reps);
      if (opt.wants("dbscan"))
        cluster_task(libs, blobs, true, threads, opt.reps);
      if (opt.wants("euclidean"))
        cluster_task(libs, blobs, false, threads, opt.reps);
      if (threads == 1 && opt.wants("kdtree")) {
        kdtree_task(libs, "15k", hand.data, hand.model, opt.reps);
        kdtree_task(libs, "300k", k_large, k_source, std::max(1, opt.reps / 2));
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "compare: %s\n", e.what());
    return 1;
  }
  if (!opt.json.empty())
    write_json(opt.json, libs);
  return 0;
}
