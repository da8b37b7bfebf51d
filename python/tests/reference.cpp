// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
//
// The C++ side of python/tests/test_against_cpp.py: one library call on points the test wrote,
// with the parameters it names, its result printed to 17 significant digits, so that the test
// compares the Python module's answer with C++'s on the same data.
//   python_reference FUNCTION A.bin [B.bin] [name=value ...]
// A.bin, B.bin: float32 x, y, z per point, little-endian. Output: one line per field,
// "name value value ...". And what needs no points:
//   python_reference template NAME OUT.bin          the built-in template's cloud
//   python_reference render SEQUENCE OUT seed=S frames=F i=I   frame I: OUT.points, OUT.labels
//   python_reference depth_to_cloud FRAME.png OUT.bin fx=.. fy=.. cx=.. cy=.. scale=.. max_depth=..
//                                   [nyu=1]        the examples' reader, the cloud
// OUT files: float32 (x, y, z per pixel or point) and uint8 labels, little-endian.
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <handpose/cloud/voxel.hpp>
#include <handpose/registration.hpp>
#include <handpose/search.hpp>
#include <handpose/segmentation.hpp>
#include <handpose/synth.hpp>

#include "io/depth.hpp"
#include "io/png.hpp"

namespace {

namespace hp = handpose;
using Cloud = std::vector<Eigen::Vector3f>;

Cloud read_points(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw std::runtime_error(path + ": cannot open");
  const std::string bytes{std::istreambuf_iterator<char>(in), {}};
  Cloud out(bytes.size() / 12);
  for (std::size_t i = 0; i < out.size(); ++i)
    std::memcpy(out[i].data(), bytes.data() + 12 * i, 12);
  return out;
}

/// The name=value arguments.
class Args {
 public:
  Args(int argc, char** argv, int first) {
    for (int i = first; i < argc; ++i) {
      const std::string a = argv[i];
      const auto eq = a.find('=');
      if (eq == std::string::npos)
        throw std::invalid_argument("not name=value: " + a);
      values_[a.substr(0, eq)] = a.substr(eq + 1);
    }
  }
  [[nodiscard]] double number(const std::string& name, double fallback) const {
    const auto it = values_.find(name);
    return it == values_.end() ? fallback : std::stod(it->second);
  }
  [[nodiscard]] int integer(const std::string& name, int fallback) const {
    return static_cast<int>(number(name, fallback));
  }
  [[nodiscard]] std::size_t size(const std::string& name, std::size_t fallback) const {
    const auto it = values_.find(name);
    return it == values_.end() ? fallback : std::stoull(it->second);
  }
  /// A pose given as 16 comma-separated numbers, row by row.
  [[nodiscard]] std::optional<Eigen::Isometry3d> pose(const std::string& name) const {
    const auto it = values_.find(name);
    if (it == values_.end())
      return std::nullopt;
    std::stringstream s(it->second);
    Eigen::Isometry3d T;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) {
        std::string v;
        std::getline(s, v, ',');
        T.matrix()(r, c) = std::stod(v);
      }
    return T;
  }

 private:
  std::map<std::string, std::string> values_;
};

void print(const char* name, std::initializer_list<double> values) {
  std::printf("%s", name);
  for (const double v : values)
    std::printf(" %.17g", v);
  std::printf("\n");
}
template <class Range>
void print_all(const char* name, const Range& values) {
  std::printf("%s", name);
  for (const auto v : values)
    std::printf(" %.17g", static_cast<double>(v));
  std::printf("\n");
}
void print_pose(const char* name, const Eigen::Isometry3d& T) {
  std::printf("%s", name);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      std::printf(" %.17g", T.matrix()(r, c));
  std::printf("\n");
}
void print_points(const char* name, const auto& points) {
  std::printf("%s", name);
  for (const auto& p : points)
    std::printf(" %.17g %.17g %.17g", static_cast<double>(p.x()), static_cast<double>(p.y()),
                static_cast<double>(p.z()));
  std::printf("\n");
}

void print_icp(const hp::IcpResult& r) {
  print_pose("T_target_source", r.T_target_source);
  print("rmse", {r.rmse});
  print("fitness", {r.fitness});
  print("iterations", {static_cast<double>(r.iterations)});
  print("converged", {r.converged ? 1.0 : 0.0});
  print("correspondences", {static_cast<double>(r.correspondences)});
  print("best_restart", {static_cast<double>(r.best_restart)});
  std::printf("status %s\n", std::string(hp::to_string(r.status)).c_str());
}

void print_clustering(const hp::Clustering& c) {
  print_all("labels", c.labels);
  print("cluster_count", {static_cast<double>(c.cluster_count)});
  print_all("sizes", c.sizes);
  print_points("centroids", c.centroids);
  print("iterations", {static_cast<double>(c.iterations)});
  std::printf("status %s\n", std::string(hp::to_string(c.status)).c_str());
}

void print_plane(const std::string& prefix, const hp::PlaneFit& f) {
  print_all((prefix + "plane").c_str(), std::vector<double>(f.plane.data(), f.plane.data() + 4));
  print_all((prefix + "inliers").c_str(), f.inliers);
  print((prefix + "iterations").c_str(), {static_cast<double>(f.iterations)});
  print((prefix + "rms_distance").c_str(), {f.rms_distance});
}

hp::PlaneRansacParams ransac_params(const Args& a) {
  hp::PlaneRansacParams p;
  p.distance_threshold = a.number("distance_threshold", p.distance_threshold);
  p.max_iterations = a.integer("max_iterations", p.max_iterations);
  p.confidence = a.number("confidence", p.confidence);
  p.seed = a.size("seed", p.seed);
  p.num_threads = a.integer("num_threads", p.num_threads);
  return p;
}

void write_bytes(const std::string& path, const void* data, std::size_t size) {
  std::ofstream out(path, std::ios::binary);
  out.write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
  if (!out)
    throw std::runtime_error(path + ": cannot write");
}

/// The functions that make their data: templates, rendered frames, depth images read.
bool run_made(const std::string& f, int argc, char** argv) {
  if (argc < 4 || (f != "template" && f != "render" && f != "depth_to_cloud"))
    return false;
  const Args args(argc, argv, 4);
  const std::string out = argv[3];
  if (f == "template") {
    const hp::TemplateSet set = hp::synth::make_templates();
    const hp::Template& t = set.at(argv[2]);
    write_bytes(out, t.cloud.data(), 12 * t.cloud.size());
  } else if (f == "render") {
    hp::synth::SequenceParams p;
    p.seed = args.size("seed", 0);
    p.frames = args.integer("frames", 0);
    const hp::synth::DepthFrame frame =
        hp::synth::make_sequence(argv[2], p).render(args.size("i", 0));
    write_bytes(out + ".points", frame.points.data(), 12 * frame.points.size());
    write_bytes(out + ".labels", frame.labels.data(), frame.labels.size());
  } else {
    hp::io::DepthParams p;
    p.intrinsics = {args.number("fx", 0), args.number("fy", 0), args.number("cx", 0),
                    args.number("cy", 0)};
    p.scale = args.number("scale", p.scale);
    p.max_depth = args.number("max_depth", p.max_depth);
    if (args.integer("nyu", 0))
      p.encoding = hp::io::DepthEncoding::nyu;
    const auto cloud = hp::io::depth_to_cloud(hp::io::read_png(argv[2]), p);
    write_bytes(out, cloud.points.data(), 12 * cloud.points.size());
  }
  return true;
}

int run(const std::string& f, int argc, char** argv) {
  if (run_made(f, argc, argv))
    return 0;
  const Cloud a = read_points(argv[2]);
  const bool pair = f == "estimate_rigid" || f == "icp" || f == "stochastic_icp" || f == "knn";
  const Cloud b = pair ? read_points(argv[3]) : Cloud{};
  const Args args(argc, argv, pair ? 4 : 3);
  if (f == "estimate_rigid") {
    const hp::RigidParams p{.scaling = args.integer("scaling", 0) ? hp::Scaling::uniform
                                                                  : hp::Scaling::none};
    const hp::RigidFit r = hp::estimate_rigid(a, b, p);
    print_pose("T_target_source", r.T_target_source);
    print("scale", {r.scale});
    print("rmse", {r.rmse});
    print("used_pairs", {static_cast<double>(r.used_pairs)});
  } else if (f == "icp") {
    hp::IcpParams p;
    p.max_iterations = args.integer("max_iterations", p.max_iterations);
    p.tolerance = args.number("tolerance", p.tolerance);
    p.max_correspondence_distance =
        args.number("max_correspondence_distance", p.max_correspondence_distance);
    p.trim_fraction = args.number("trim_fraction", p.trim_fraction);
    p.acceleration = args.integer("acceleration", p.acceleration) != 0;
    p.num_threads = args.integer("num_threads", p.num_threads);
    const hp::KdTree tree(b);
    print_icp(hp::icp(a, tree, p, args.pose("initial").value_or(Eigen::Isometry3d::Identity())));
  } else if (f == "stochastic_icp") {
    hp::StochasticIcpParams p;
    p.restarts = args.integer("restarts", p.restarts);
    p.seed = args.size("seed", p.seed);
    p.num_threads = args.integer("num_threads", p.num_threads);
    p.max_rotation = args.number("max_rotation", p.max_rotation);
    p.translation_sigma = args.number("translation_sigma", p.translation_sigma);
    const hp::KdTree tree(b);
    const auto prior = args.pose("prior");
    print_icp(prior ? hp::stochastic_icp(a, tree, p, *prior) : hp::stochastic_icp(a, tree, p));
  } else if (f == "knn") {
    const hp::KdTree tree(a);
    const std::size_t k = args.size("k", 1);
    std::vector<hp::Neighbor> found(k);
    std::vector<double> index, d2;
    for (const auto& q : b) {
      const std::size_t got = tree.knn(q.cast<double>(), found);
      for (std::size_t j = 0; j < got; ++j) {
        index.push_back(static_cast<double>(found[j].index));
        d2.push_back(found[j].squared_distance);
      }
    }
    print_all("indices", index);
    print_all("squared_distances", d2);
  } else if (f == "fit_plane_ransac") {
    const hp::PlaneFit r = hp::fit_plane_ransac(a, ransac_params(args));
    print_plane("", r);
  } else if (f == "remove_planes") {
    hp::RemovePlanesParams p;
    p.ransac = ransac_params(args);
    p.max_planes = args.integer("max_planes", p.max_planes);
    p.min_inliers = args.size("min_inliers", p.min_inliers);
    p.min_share = args.number("min_share", p.min_share);
    p.min_extent = args.number("min_extent", p.min_extent);
    const hp::PlaneRemoval r = hp::remove_planes(a, p);
    print_all("remaining", r.remaining);
    print("planes", {static_cast<double>(r.planes.size())});
    for (std::size_t k = 0; k < r.planes.size(); ++k)
      print_plane("plane" + std::to_string(k) + "_", r.planes[k]);
  } else if (f == "cluster_dbscan") {
    const hp::DbscanParams p{.eps = args.number("eps", 0.02),
                             .min_points = args.size("min_points", 10),
                             .num_threads = args.integer("num_threads", 1)};
    print_clustering(hp::cluster_dbscan(a, p));
  } else if (f == "euclidean_clusters") {
    hp::EuclideanClusterParams p;
    p.tolerance = args.number("tolerance", p.tolerance);
    p.min_cluster_size = args.size("min_cluster_size", p.min_cluster_size);
    p.max_cluster_size = args.size("max_cluster_size", p.max_cluster_size);
    print_clustering(hp::euclidean_clusters(a, p));
  } else if (f == "kmeans") {
    hp::KMeansParams p;
    p.k = args.integer("k", p.k);
    p.seed = args.size("seed", p.seed);
    p.num_threads = args.integer("num_threads", p.num_threads);
    print_clustering(hp::kmeans(a, p));
  } else if (f == "voxel_downsample") {
    print_points("points", hp::voxel_downsample(a, args.number("leaf", 0.01)));
  } else {
    std::fprintf(stderr, "python_reference: no function %s\n", f.c_str());
    return 2;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: python_reference FUNCTION A.bin [B.bin] [name=value ...]\n");
    return 2;
  }
  try {
    return run(argv[1], argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "python_reference: %s\n", e.what());
    return 1;
  }
}
