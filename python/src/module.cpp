// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
// The Python module `handpose` (issue 25): NumPy arrays in and out, read in place through the
// point-cloud concept (StridedPoints) where their layout allows, the GIL released around the
// work, the C++ parameters as keyword arguments with their defaults and their messages.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <chrono>
#include <vector>
#include <stdexcept>
#include <string>
#include <variant>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <handpose/cloud/strided_points.hpp>
#include <handpose/core/status.hpp>
#include <handpose/core/version.hpp>
#include <handpose/registration/icp.hpp>
#include <handpose/registration/rigid.hpp>
#include <handpose/search/kdtree.hpp>
#include <handpose/matching.hpp>
#include <handpose/cloud/voxel.hpp>
#include <handpose/segmentation/dbscan.hpp>
#include <handpose/segmentation/plane_ransac.hpp>
#include <handpose/synth/templates.hpp>

namespace py = pybind11;
namespace hp = handpose;

namespace {

/// An (N, 3) float32 or float64 array seen as points, without a copy when each point's three
/// coordinates are adjacent (C order, or rows taken with a step); else a C-ordered copy, kept.
struct Points {
  py::array array;  ///< what the view reads (the caller's array, or the copy)
  std::variant<hp::StridedPoints<float>, hp::StridedPoints<double>> view;
};

template <class S>
hp::StridedPoints<S> strided(const py::array& a) {
  const auto item = static_cast<py::ssize_t>(sizeof(S));
  return {static_cast<const S*>(a.data()), static_cast<std::size_t>(a.shape(0)),
          static_cast<std::size_t>(a.strides(0) / item)};
}

Points points_of(const py::handle& obj, const char* name) {
  if (!py::isinstance<py::array>(obj))
    throw py::type_error(std::string(name) + ": expected a NumPy array of shape (N, 3)");
  py::array a = py::reinterpret_borrow<py::array>(obj);
  const bool f32 = a.dtype().is(py::dtype::of<float>());
  const bool f64 = a.dtype().is(py::dtype::of<double>());
  if (!f32 && !f64)
    throw py::type_error(std::string(name) + ": dtype must be float32 or float64, not " +
                         std::string(py::str(a.dtype())));
  if (a.ndim() == 3 && a.shape(2) == 3)  // an organised cloud: its pixels in order
    a = a.attr("reshape")(-1, 3).cast<py::array>();
  if (a.ndim() != 2 || a.shape(1) != 3)
    throw py::value_error(std::string(name) + ": expected shape (N, 3) or (H, W, 3), got " +
                          std::string(py::str(a.attr("shape"))));
  const py::ssize_t item = a.itemsize();
  const bool in_place =
      a.strides(1) == item && a.strides(0) >= 3 * item && a.strides(0) % item == 0;
  if (!in_place || a.shape(0) == 0)
    a = py::array::ensure(a, py::array::c_style | py::array::forcecast);
  if (f32)
    return {a, strided<float>(a)};
  return {a, strided<double>(a)};
}

py::array_t<double> matrix_of(const Eigen::Isometry3d& T) {
  py::array_t<double> out({4, 4});
  auto m = out.mutable_unchecked<2>();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      m(r, c) = T.matrix()(r, c);
  return out;
}

Eigen::Isometry3d pose_of(const py::object& obj, const char* name) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  if (obj.is_none())
    return T;
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a || a.ndim() != 2 || a.shape(0) != 4 || a.shape(1) != 4)
    throw py::value_error(std::string(name) + ": expected a (4, 4) pose");
  auto m = a.unchecked<2>();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      T.matrix()(r, c) = m(r, c);
  if (!T.matrix().allFinite())
    throw py::value_error(std::string(name) + ": the pose has a value that is not finite");
  return T;
}

using View = std::variant<hp::StridedPoints<float>, hp::StridedPoints<double>>;
using Tree =
    std::variant<hp::KdTree<hp::StridedPoints<float>>, hp::KdTree<hp::StridedPoints<double>>>;

/// A kd-tree over the caller's array, which it keeps alive and reads in place.
class PyKdTree {
 public:
  PyKdTree(const py::handle& points, std::size_t max_leaf_size)
      : points_(points_of(points, "points")),
        view_(std::make_unique<View>(points_.view)),
        tree_(make_tree(*view_, hp::KdTreeParams{.max_leaf_size = max_leaf_size})) {}
  PyKdTree(const PyKdTree&) = delete;
  PyKdTree& operator=(const PyKdTree&) = delete;

  /// Per query: the nearest point's index (-1: none) and its squared distance [m^2].
  py::tuple nearest(const py::handle& queries, double max_distance) const {
    const Points q = points_of(queries, "queries");
    const auto n =
        static_cast<py::ssize_t>(std::visit([](const auto& v) { return v.count; }, q.view));
    py::array_t<std::int64_t> index(n);
    py::array_t<double> d2(n);
    auto* out_i = index.mutable_data();
    auto* out_d = d2.mutable_data();
    {
      py::gil_scoped_release free;
      std::visit(
          [&](const auto& tree, const auto& qv) {
            using Q = std::decay_t<decltype(qv)>;
            for (std::size_t i = 0; i < qv.count; ++i) {
              const auto p = hp::CloudTraits<Q>::point(qv, i);
              const auto nb =
                  std::isfinite(max_distance) ? tree.nearest(p, max_distance) : tree.nearest(p);
              out_i[i] = nb ? static_cast<std::int64_t>(nb->index) : -1;
              out_d[i] = nb ? nb->squared_distance : std::numeric_limits<double>::infinity();
            }
          },
          tree_, q.view);
    }
    return py::make_tuple(index, d2);
  }

  /// Per query row the k nearest points, nearest first: (M, k) indices (-1: fewer points)
  /// and squared distances [m^2] (inf there).
  py::tuple knn(const py::handle& queries, std::size_t k) const {
    if (k == 0)
      throw py::value_error("k: must be >= 1");
    const Points q = points_of(queries, "queries");
    const auto n =
        static_cast<py::ssize_t>(std::visit([](const auto& v) { return v.count; }, q.view));
    py::array_t<std::int64_t> index({n, static_cast<py::ssize_t>(k)});
    py::array_t<double> d2({n, static_cast<py::ssize_t>(k)});
    auto* out_i = index.mutable_data();
    auto* out_d = d2.mutable_data();
    {
      py::gil_scoped_release free;
      std::vector<hp::Neighbor> found(k);
      std::visit(
          [&](const auto& tree, const auto& qv) {
            using Q = std::decay_t<decltype(qv)>;
            for (std::size_t i = 0; i < qv.count; ++i) {
              const std::size_t got = tree.knn(hp::CloudTraits<Q>::point(qv, i), found);
              for (std::size_t j = 0; j < k; ++j) {
                out_i[i * k + j] = j < got ? static_cast<std::int64_t>(found[j].index) : -1;
                out_d[i * k + j] =
                    j < got ? found[j].squared_distance : std::numeric_limits<double>::infinity();
              }
            }
          },
          tree_, q.view);
    }
    return py::make_tuple(index, d2);
  }

  /// Every point within `radius` [m] of one query point (3,), nearest first: indices and
  /// squared distances [m^2].
  py::tuple radius(const py::handle& query, double radius) const {
    const auto q = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(query);
    if (!q || q.ndim() != 1 || q.shape(0) != 3)
      throw py::value_error("query: expected shape (3,)");
    const Eigen::Vector3d p(q.at(0), q.at(1), q.at(2));
    std::vector<hp::Neighbor> found;
    {
      py::gil_scoped_release free;
      std::visit([&](const auto& tree) { tree.radius(p, radius, found); }, tree_);
    }
    py::array_t<std::int64_t> index(static_cast<py::ssize_t>(found.size()));
    py::array_t<double> d2(static_cast<py::ssize_t>(found.size()));
    for (std::size_t j = 0; j < found.size(); ++j) {
      index.mutable_at(static_cast<py::ssize_t>(j)) = found[j].index;
      d2.mutable_at(static_cast<py::ssize_t>(j)) = found[j].squared_distance;
    }
    return py::make_tuple(index, d2);
  }

  [[nodiscard]] std::size_t indexed_count() const {
    return std::visit([](const auto& t) { return t.indexed_count(); }, tree_);
  }
  [[nodiscard]] const Tree& tree() const noexcept { return tree_; }

 private:
  static Tree make_tree(const View& v, const hp::KdTreeParams& params) {
    return std::visit(
        [&](const auto& cloud) -> Tree {
          return Tree(std::in_place_type<hp::KdTree<std::decay_t<decltype(cloud)>>>, cloud, params);
        },
        v);
  }

  Points points_;
  std::unique_ptr<View> view_;  ///< where the tree's cloud lives (the tree keeps its address)
  Tree tree_;
};

/// The whole pipeline, with the library's templates rendered once (the right hand's and the
/// mirrored left hand's).
class PyEstimator {
 public:
  PyEstimator(const std::vector<std::string>& gestures, const std::string& mode, int num_threads,
              std::uint64_t seed, double template_distance, bool planes, bool left_hands) {
    hp::EstimatorParams ep;
    ep.clock = [] {
      return std::chrono::duration<double, std::milli>(
                 std::chrono::steady_clock::now().time_since_epoch())
          .count();
    };
    ep.matcher.num_threads = num_threads;
    ep.matcher.seed = seed;
    ep.matcher.gestures = gestures;
    if (mode == "gestures")
      ep.matcher.mode = hp::MatchMode::gestures;
    else if (mode == "grasping")
      ep.matcher.mode = hp::MatchMode::grasping;
    else if (mode == "auto")
      ep.matcher.mode = hp::MatchMode::automatic;
    else
      throw py::value_error("mode: 'gestures', 'grasping' or 'auto', not '" + mode + "'");
    if (!planes)
      ep.planes.max_planes = 0;  // nothing planar behind the hand
    hp::synth::TemplateParams tp;
    tp.distance = template_distance;
    // The gestures named; every template (objects, interactions) when grasping.
    const auto templates = [&](hp::Handedness hand) {
      tp.handedness = hand;
      hp::TemplateSet all = hp::synth::make_templates(tp), set;
      for (const auto& t : all.templates)
        if (ep.matcher.mode != hp::MatchMode::gestures ||
            std::find(gestures.begin(), gestures.end(), t.name) != gestures.end())
          set.add(t);
      return set;
    };
    est_ = std::make_unique<hp::HandPoseEstimator>(templates(hp::Handedness::right), ep);
    if (left_hands)
      est_->set_left_templates(templates(hp::Handedness::left));
  }

  void set_view(double fx, double fy, double cx, double cy, int width, int height) {
    est_->set_view(hp::FitView{fx, fy, cx, cy, width, height});
  }
  void reset() { est_->reset(); }

  py::dict process(const py::handle& cloud, const py::object& stamp) {
    const Points p = points_of(cloud, "cloud");
    const std::optional<double> t =
        stamp.is_none() ? std::nullopt : std::optional(stamp.cast<double>());
    const hp::FrameResult* r = nullptr;
    {
      py::gil_scoped_release free;
      r = std::visit([&](const auto& v) { return t ? &est_->process(v, *t) : &est_->process(v); },
                     p.view);
    }
    return frame_dict(*r);
  }

 private:
  static py::dict frame_dict(const hp::FrameResult& r) {
    py::dict d;
    d["frame"] = r.frame;
    d["state"] = std::string(hp::state_name(r.state));
    d["cluster_count"] = r.cluster_count;
    py::dict ms;
    ms["planes"] = r.timings_ms.planes;
    ms["clusters"] = r.timings_ms.clusters;
    ms["matching"] = r.timings_ms.matching;
    ms["total"] = r.timings_ms.total;
    d["timings_ms"] = ms;
    py::list tracks;
    for (const auto& tr : r.tracks) {
      py::dict t;
      t["role"] = tr.role;
      t["template"] = tr.template_name;
      t["matched_template"] = tr.matched_template;
      t["T_camera_model"] = matrix_of(tr.T_camera_model);
      t["rmse"] = tr.rmse;
      t["score"] = tr.score;
      t["fitness"] = tr.fitness;
      py::list candidates;
      for (const auto& c : tr.candidates) {
        py::dict cd;
        cd["template"] = c.template_name;
        cd["rmse"] = c.rmse;
        cd["score"] = c.score;
        cd["probability"] = c.probability;
        cd["fitness"] = c.fitness;
        candidates.append(cd);
      }
      t["candidates"] = candidates;
      if (tr.hand) {
        py::dict h;
        h["gesture"] = tr.hand->gesture;
        h["scale"] = tr.hand->fit.scale;
        h["handedness"] = std::string(hp::handedness_name(tr.hand->fit.handedness));
        py::array_t<double> k(
            {static_cast<py::ssize_t>(tr.hand->fit.keypoints.size()), py::ssize_t{3}});
        auto km = k.mutable_unchecked<2>();
        for (std::size_t i = 0; i < tr.hand->fit.keypoints.size(); ++i)
          for (int c = 0; c < 3; ++c)
            km(static_cast<py::ssize_t>(i), c) = tr.hand->fit.keypoints[i][c];
        h["keypoints"] = k;
        t["hand"] = h;
      } else {
        t["hand"] = py::none();
      }
      tracks.append(t);
    }
    d["tracks"] = tracks;
    return d;
  }

  std::unique_ptr<hp::HandPoseEstimator> est_;
};

/// An organised cloud [m] from a depth image: NaN where there is no depth.
template <class D>
py::array_t<float> depth_cloud(
    const py::array_t<D, py::array::c_style | py::array::forcecast>& depth, double fx, double fy,
    double cx, double cy, double scale, double max_depth) {
  const py::ssize_t h = depth.shape(0), w = depth.shape(1);
  py::array_t<float> out({h, w, py::ssize_t{3}});
  const D* in = depth.data();
  float* o = out.mutable_data();
  {
    py::gil_scoped_release free;
    for (py::ssize_t v = 0; v < h; ++v) {
      for (py::ssize_t u = 0; u < w; ++u) {
        const double z = static_cast<double>(in[v * w + u]) * scale;
        float* q = o + 3 * (v * w + u);
        if (!(z > 0.0) || !(z < max_depth)) {
          q[0] = q[1] = q[2] = std::numeric_limits<float>::quiet_NaN();
          continue;
        }
        q[0] = static_cast<float>((static_cast<double>(u) - cx) * z / fx);
        q[1] = static_cast<float>((static_cast<double>(v) - cy) * z / fy);
        q[2] = static_cast<float>(z);
      }
    }
  }
  return out;
}

py::dict rigid_result(const hp::RigidFit& f) {
  py::dict d;
  d["T_target_source"] = matrix_of(f.T_target_source);
  d["scale"] = f.scale;
  d["rmse"] = f.rmse;
  d["used_pairs"] = f.used_pairs;
  d["status"] = std::string(hp::to_string(f.status));
  return d;
}

py::dict icp_result(const hp::IcpResult& r) {
  py::dict d;
  d["T_target_source"] = matrix_of(r.T_target_source);
  d["rmse"] = r.rmse;
  d["fitness"] = r.fitness;
  d["iterations"] = r.iterations;
  d["converged"] = r.converged;
  d["correspondences"] = r.correspondences;
  d["status"] = std::string(hp::to_string(r.status));
  return d;
}

}  // namespace

PYBIND11_MODULE(handpose, m) {
  m.doc() =
      "handpose: 3-D hand (and grasped object) pose from depth-camera point clouds. Points are "
      "NumPy arrays of shape (N, 3), float32 or float64, in metres, read in place where each "
      "point's coordinates are adjacent; poses are (4, 4) float64 arrays.";
  m.attr("__version__") = std::to_string(HANDPOSE_VERSION_MAJOR) + "." +
                          std::to_string(HANDPOSE_VERSION_MINOR) + "." +
                          std::to_string(HANDPOSE_VERSION_PATCH);

  py::class_<PyKdTree>(m, "KdTree",
                       "Exact nearest-neighbour search over the finite points of an (N, 3) "
                       "array. The tree reads the array in place and keeps it alive: do not "
                       "change it while the tree is used.")
      .def(py::init<const py::handle&, std::size_t>(), py::arg("points"),
           py::arg("max_leaf_size") = 10)
      .def("nearest", &PyKdTree::nearest, py::arg("queries"),
           py::arg("max_distance") = std::numeric_limits<double>::infinity(),
           "nearest(queries, max_distance=inf) -> (indices int64 (M,), squared distances "
           "[m^2] (M,)): per query row the nearest indexed point within max_distance [m], "
           "-1 and inf where there is none.")
      .def("knn", &PyKdTree::knn, py::arg("queries"), py::arg("k"),
           "knn(queries, k) -> (indices int64 (M, k), squared distances [m^2] (M, k)): per "
           "query row the k nearest points, nearest first; -1 and inf past the points there "
           "are.")
      .def("radius", &PyKdTree::radius, py::arg("query"), py::arg("radius"),
           "radius(query, radius) -> (indices int64, squared distances [m^2]): every point "
           "within radius [m] of the query point (3,), nearest first.")
      .def_property_readonly("indexed_count", &PyKdTree::indexed_count,
                             "The number of finite points indexed.");

  m.def(
      "estimate_rigid",
      [](const py::handle& source, const py::handle& target, bool scaling) {
        const Points s = points_of(source, "source"), t = points_of(target, "target");
        const hp::RigidParams params{.scaling = scaling ? hp::Scaling::uniform : hp::Scaling::none};
        hp::RigidFit fit;
        {
          py::gil_scoped_release free;
          fit = std::visit(
              [&](const auto& a, const auto& b) { return hp::estimate_rigid(a, b, params); },
              s.view, t.view);
        }
        return rigid_result(fit);
      },
      py::arg("source"), py::arg("target"), py::arg("scaling") = false,
      "estimate_rigid(source, target, scaling=False) -> dict: the least-squares rigid motion "
      "(with a uniform scale if scaling) taking source[i] to target[i] (Kabsch / Umeyama): "
      "T_target_source (4, 4), scale, rmse [m], used_pairs, status ('ok', 'too_few_points', "
      "'degenerate').");

  m.def(
      "icp",
      [](const py::handle& model, const py::object& data, const py::object& initial,
         int max_iterations, double tolerance, double max_correspondence_distance,
         double trim_fraction, double motion_tolerance, bool acceleration, int num_threads) {
        hp::IcpParams params;
        params.max_iterations = max_iterations;
        params.tolerance = tolerance;
        params.max_correspondence_distance = max_correspondence_distance;
        params.trim_fraction = trim_fraction;
        params.motion_tolerance = motion_tolerance;
        params.acceleration = acceleration;
        params.num_threads = num_threads;
        const Eigen::Isometry3d T0 = pose_of(initial, "initial");
        const Points mv = points_of(model, "model");
        std::optional<PyKdTree> own;
        const PyKdTree* tree = nullptr;
        if (py::isinstance<PyKdTree>(data)) {
          tree = &data.cast<const PyKdTree&>();
        } else {
          own.emplace(data, 10);
          tree = &*own;
        }
        hp::IcpResult r;
        {
          py::gil_scoped_release free;
          r = std::visit(
              [&](const auto& mview, const auto& t) { return hp::icp(mview, t, params, T0); },
              mv.view, tree->tree());
        }
        return icp_result(r);
      },
      py::arg("model"), py::arg("data"), py::arg("initial") = py::none(),
      py::arg("max_iterations") = 30, py::arg("tolerance") = 1e-5,
      py::arg("max_correspondence_distance") = std::numeric_limits<double>::infinity(),
      py::arg("trim_fraction") = 0.0, py::arg("motion_tolerance") = 1e-5,
      py::arg("acceleration") = false, py::arg("num_threads") = 1,
      "icp(model, data, initial=None, max_iterations=30, tolerance=1e-5, "
      "max_correspondence_distance=inf, trim_fraction=0, motion_tolerance=1e-5, "
      "acceleration=False, num_threads=1) -> dict: point-to-point ICP of the model (N, 3) onto "
      "the data ((M, 3) array or a KdTree of it) from the initial (4, 4) pose: "
      "T_target_source, rmse [m], fitness, iterations, converged, correspondences, status.");

  m.def(
      "cluster_dbscan",
      [](const py::handle& points, double eps, std::size_t min_points, int num_threads) {
        const Points p = points_of(points, "points");
        const hp::DbscanParams params{
            .eps = eps, .min_points = min_points, .num_threads = num_threads};
        hp::Clustering c;
        {
          py::gil_scoped_release free;
          c = std::visit([&](const auto& v) { return hp::cluster_dbscan(v, params); }, p.view);
        }
        py::array_t<std::int32_t> labels(static_cast<py::ssize_t>(c.labels.size()));
        std::copy(c.labels.begin(), c.labels.end(), labels.mutable_data());
        py::dict d;
        d["labels"] = labels;
        d["cluster_count"] = c.cluster_count;
        d["status"] = std::string(hp::to_string(c.status));
        return d;
      },
      py::arg("points"), py::arg("eps") = 0.02, py::arg("min_points") = 10,
      py::arg("num_threads") = 1,
      "cluster_dbscan(points, eps=0.02, min_points=10, num_threads=1) -> dict: DBSCAN of the "
      "(N, 3) points with radius eps [m]: labels int32 (N,) (-1 noise and non-finite points; "
      "clusters numbered by size, largest first), cluster_count, status.");

  py::class_<PyEstimator>(m, "HandPoseEstimator",
                          "The whole frame: background planes removed, clusters, the "
                          "templates matched and the hand fitted, frame after frame.")
      .def(py::init<const std::vector<std::string>&, const std::string&, int, std::uint64_t, double,
                    bool, bool>(),
           py::arg("gestures") = std::vector<std::string>{"palm", "gun", "fist"},
           py::arg("mode") = "gestures", py::arg("num_threads") = 2, py::arg("seed") = 1,
           py::arg("template_distance") = 1.8, py::arg("planes") = true,
           py::arg("left_hands") = true,
           "HandPoseEstimator(gestures=['palm', 'gun', 'fist'], mode='gestures', num_threads=2, "
           "seed=1, template_distance=1.8, planes=True, left_hands=True): the library's "
           "templates of the gestures named, rendered at template_distance [m]; mode "
           "'grasping' or 'auto' takes every template (objects, interaction poses); planes: "
           "remove planar background; left_hands: also track a left hand (templates rendered "
           "of one).")
      .def("set_view", &PyEstimator::set_view, py::arg("fx"), py::arg("fy"), py::arg("cx"),
           py::arg("cy"), py::arg("width"), py::arg("height"),
           "set_view(fx, fy, cx, cy, width, height): the camera the next organised clouds come "
           "from [px], for the fitted hand.")
      .def("reset", &PyEstimator::reset, "Forgets the tracks; the next frame searches afresh.")
      .def("process", &PyEstimator::process, py::arg("cloud"), py::arg("stamp") = py::none(),
           "process(cloud, stamp=None) -> dict: one frame ((N, 3) or organised (H, W, 3) "
           "points [m], NaN holes) at time stamp [s] (default: 1/30 s after the last): frame, "
           "state, cluster_count, timings_ms, tracks (role, template, matched_template, "
           "T_camera_model (4, 4), rmse, score, fitness, candidates, hand: gesture, scale, "
           "handedness, keypoints (21, 3) or None).");

  m.def(
      "depth_to_cloud",
      [](const py::array& depth, double fx, double fy, double cx, double cy, double depth_scale,
         double max_depth) -> py::array_t<float> {
        if (depth.ndim() != 2)
          throw py::value_error("depth: expected shape (H, W), got " +
                                std::string(py::str(depth.attr("shape"))));
        const auto positive = [](double x) { return x > 0.0 && std::isfinite(x); };
        if (!positive(fx) || !positive(fy))
          throw py::value_error("fx, fy: must be > 0 and finite");
        if (!std::isfinite(cx) || !std::isfinite(cy))
          throw py::value_error("cx, cy: must be finite");
        if (!positive(depth_scale))
          throw py::value_error("depth_scale: must be > 0 and finite");
        if (!(max_depth > 0.0))
          throw py::value_error("max_depth: must be > 0");
        if (depth.dtype().is(py::dtype::of<std::uint16_t>()))
          return depth_cloud<std::uint16_t>(depth, fx, fy, cx, cy, depth_scale, max_depth);
        if (depth.dtype().is(py::dtype::of<float>()))
          return depth_cloud<float>(depth, fx, fy, cx, cy, depth_scale, max_depth);
        if (depth.dtype().is(py::dtype::of<double>()))
          return depth_cloud<double>(depth, fx, fy, cx, cy, depth_scale, max_depth);
        throw py::type_error("depth: dtype must be uint16, float32 or float64, not " +
                             std::string(py::str(depth.dtype())));
      },
      py::arg("depth"), py::arg("fx"), py::arg("fy"), py::arg("cx"), py::arg("cy"),
      py::arg("depth_scale") = 0.001,
      py::arg("max_depth") = std::numeric_limits<double>::infinity(),
      "depth_to_cloud(depth, fx, fy, cx, cy, depth_scale=0.001, max_depth=inf) -> float32 "
      "(H, W, 3): the organised cloud [m] of a depth image (H, W) (uint16 or float, metres "
      "per unit depth_scale) by the pinhole fx, fy, cx, cy [px]; NaN where the depth is 0 or "
      "at or past max_depth [m].");

  m.def(
      "fit_plane_ransac",
      [](const py::handle& points, double distance_threshold, int max_iterations, double confidence,
         std::uint64_t seed, int num_threads) {
        const Points p = points_of(points, "points");
        hp::PlaneRansacParams params;
        params.distance_threshold = distance_threshold;
        params.max_iterations = max_iterations;
        params.confidence = confidence;
        params.seed = seed;
        params.num_threads = num_threads;
        hp::PlaneFit f;
        {
          py::gil_scoped_release free;
          f = std::visit([&](const auto& v) { return hp::fit_plane_ransac(v, params); }, p.view);
        }
        py::array_t<double> plane(4);
        std::copy(f.plane.data(), f.plane.data() + 4, plane.mutable_data());
        py::array_t<std::int64_t> inliers(static_cast<py::ssize_t>(f.inliers.size()));
        std::copy(f.inliers.begin(), f.inliers.end(), inliers.mutable_data());
        py::dict d;
        d["plane"] = plane;
        d["inliers"] = inliers;
        d["iterations"] = f.iterations;
        d["rms_distance"] = f.rms_distance;
        d["status"] = std::string(hp::to_string(f.status));
        return d;
      },
      py::arg("points"), py::arg("distance_threshold") = 0.02, py::arg("max_iterations") = 1000,
      py::arg("confidence") = 0.99, py::arg("seed") = 0, py::arg("num_threads") = 1,
      "fit_plane_ransac(points, distance_threshold=0.02, max_iterations=1000, confidence=0.99, "
      "seed=0, num_threads=1) -> dict: the plane with the most points within "
      "distance_threshold [m]: plane (a, b, c, d), unit normal, a x + b y + c z + d = 0; "
      "inliers (indices, int64), iterations, rms_distance [m], status.");

  m.def(
      "voxel_downsample",
      [](const py::handle& points, double leaf) {
        const Points p = points_of(points, "points");
        std::vector<Eigen::Vector3f> out;
        {
          py::gil_scoped_release free;
          out = std::visit([&](const auto& v) { return hp::voxel_downsample(v, leaf); }, p.view);
        }
        py::array_t<float> a({static_cast<py::ssize_t>(out.size()), py::ssize_t{3}});
        for (std::size_t i = 0; i < out.size(); ++i)
          std::copy(out[i].data(), out[i].data() + 3, a.mutable_data() + 3 * i);
        return a;
      },
      py::arg("points"), py::arg("leaf"),
      "voxel_downsample(points, leaf) -> float32 (M, 3): the centroid of the finite points in "
      "each cube of side leaf [m].");
}
