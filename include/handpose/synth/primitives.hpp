// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace handpose::synth {

/// What a pixel sees: the ground-truth segmentation of a rendered frame.
enum class Label : std::uint8_t {
  none = 0,  ///< nothing hit, or no return (shadow, grazing angle, out of range)
  wall = 1,  ///< a background plane
  table = 2,
  hand = 3,
  arm = 4,  ///< the forearm
  object = 5,
};

/// Name of a label ("none", "wall", "table", "hand", "arm", "object").
[[nodiscard]] inline const char* label_name(Label l) noexcept {
  switch (l) {
    case Label::wall:
      return "wall";
    case Label::table:
      return "table";
    case Label::hand:
      return "hand";
    case Label::arm:
      return "arm";
    case Label::object:
      return "object";
    case Label::none:
      break;
  }
  return "none";
}

/// A ray hit: distance along the (unit) direction and the outward unit normal there.
struct Hit {
  double t = std::numeric_limits<double>::infinity();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
};

/// A convex solid (or a plane) that a ray can hit exactly. Built by the named constructors;
/// metres, camera or model coordinates alike (transform() moves it).
class Primitive {
 public:
  enum class Shape : std::uint8_t { plane, sphere, capsule, cylinder, ellipsoid, box };

  /// The infinite plane through `point` with normal `normal`, or a rectangle on it when
  /// half_u, half_v are finite (u_axis in the plane, v = normal x u).
  static Primitive plane(const Eigen::Vector3d& point, const Eigen::Vector3d& normal, Label label,
                         const Eigen::Vector3d& u_axis = Eigen::Vector3d::Zero(),
                         double half_u = std::numeric_limits<double>::infinity(),
                         double half_v = std::numeric_limits<double>::infinity()) {
    Primitive p(Shape::plane, label);
    p.a_ = point;
    const Eigen::Vector3d n = checked_unit(normal, "plane normal");
    Eigen::Vector3d u = u_axis - u_axis.dot(n) * n;
    if (u.norm() < 1e-12)
      u = n.unitOrthogonal();
    u.normalize();
    p.R_.col(0) = u;
    p.R_.col(1) = n.cross(u);
    p.R_.col(2) = n;
    p.half_ = {half_u, half_v, 0.0};
    if (!(half_u > 0.0) || !(half_v > 0.0))
      throw std::invalid_argument("Primitive::plane: half_u and half_v must be > 0");
    return p;
  }
  static Primitive sphere(const Eigen::Vector3d& centre, double radius, Label label) {
    Primitive p(Shape::sphere, label);
    p.a_ = centre;
    p.radius_ = checked_radius(radius);
    return p;
  }
  /// A cylinder from a to b of the given radius with hemispherical ends.
  static Primitive capsule(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius,
                           Label label) {
    Primitive p(Shape::capsule, label);
    p.a_ = a;
    p.b_ = b;
    p.radius_ = checked_radius(radius);
    return p;
  }
  /// A cylinder from a to b with flat ends.
  static Primitive cylinder(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius,
                            Label label) {
    if ((b - a).norm() < 1e-12)
      throw std::invalid_argument("Primitive::cylinder: the axis must have a length");
    Primitive p(Shape::cylinder, label);
    p.a_ = a;
    p.b_ = b;
    p.radius_ = checked_radius(radius);
    return p;
  }
  /// An ellipsoid centred at `centre` with semi-axes half(k) along the columns of `axes`.
  static Primitive ellipsoid(const Eigen::Vector3d& centre, const Eigen::Matrix3d& axes,
                             const Eigen::Vector3d& half, Label label) {
    return oriented(Shape::ellipsoid, centre, axes, half, label);
  }
  /// A box centred at `centre` with half extents half(k) along the columns of `axes`.
  static Primitive box(const Eigen::Vector3d& centre, const Eigen::Matrix3d& axes,
                       const Eigen::Vector3d& half, Label label) {
    return oriented(Shape::box, centre, axes, half, label);
  }

  [[nodiscard]] Shape shape() const noexcept { return shape_; }
  [[nodiscard]] Label label() const noexcept { return label_; }
  [[nodiscard]] bool bounded() const noexcept {
    return shape_ != Shape::plane || (std::isfinite(half_.x()) && std::isfinite(half_.y()));
  }

  /// The primitive moved by T (a rigid transform).
  [[nodiscard]] Primitive transformed(const Eigen::Isometry3d& T) const {
    Primitive p = *this;
    p.a_ = T * a_;
    p.b_ = T * b_;
    p.R_ = T.linear() * R_;
    return p;
  }

  /// Centre and radius of a sphere enclosing the primitive (infinite for an unbounded plane).
  [[nodiscard]] std::pair<Eigen::Vector3d, double> bounding_sphere() const {
    switch (shape_) {
      case Shape::sphere:
        return {a_, radius_};
      case Shape::capsule:
      case Shape::cylinder:
        return {(a_ + b_) / 2, (b_ - a_).norm() / 2 + radius_};
      case Shape::ellipsoid:
        return {a_, half_.maxCoeff()};
      case Shape::box:
        return {a_, half_.norm()};
      case Shape::plane:
        break;
    }
    if (bounded())
      return {a_, std::hypot(half_.x(), half_.y())};
    return {a_, std::numeric_limits<double>::infinity()};
  }

  /// The nearest hit with t in (t_min, t_max) of the ray o + t d (d a unit vector), if any.
  [[nodiscard]] std::optional<Hit> intersect(
      const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min = 1e-9,
      double t_max = std::numeric_limits<double>::infinity()) const {
    if (shape_ == Shape::plane) {  // the common case of a frame (the wall), inlined
      const Eigen::Vector3d n = R_.col(2);
      const double dn = d.dot(n);
      if (std::abs(dn) < 1e-15)
        return std::nullopt;
      // t = num / dn within (t_min, t_max), decided without dividing (most rays miss).
      const double num = (a_ - o).dot(n);
      const double sn = dn > 0.0 ? num : -num;
      const double adn = std::abs(dn);
      if (!(sn > t_min * adn && sn < t_max * adn))
        return std::nullopt;
      const double t = num / dn;
      if (std::isfinite(half_.x()) || std::isfinite(half_.y())) {
        const Eigen::Vector3d q = o + t * d - a_;
        if (std::abs(q.dot(R_.col(0))) > half_.x() || std::abs(q.dot(R_.col(1))) > half_.y())
          return std::nullopt;
      }
      return Hit{t, dn < 0.0 ? n : Eigen::Vector3d(-n)};
    }
    return intersect_solid(o, d, t_min, t_max);
  }

 private:
  [[nodiscard]] std::optional<Hit> intersect_solid(const Eigen::Vector3d& o,
                                                   const Eigen::Vector3d& d, double t_min,
                                                   double t_max) const {
    Hit h;
    bool found = false;
    const auto take = [&](double t, const Eigen::Vector3d& n) {
      if (t > t_min && t < t_max && t < h.t) {
        h.t = t;
        h.normal = n;
        found = true;
      }
    };
    switch (shape_) {
      case Shape::sphere:
        sphere_hits(o, d, a_, radius_, take);
        break;
      case Shape::capsule: {
        cylinder_body(o, d, take);
        sphere_hits(o, d, a_, radius_, take);
        sphere_hits(o, d, b_, radius_, take);
        break;
      }
      case Shape::cylinder:
        cylinder_body(o, d, take);
        cylinder_caps(o, d, take);
        break;
      case Shape::ellipsoid:
        ellipsoid_hits(o, d, take);
        break;
      case Shape::plane:
        break;  // handled by intersect()
      case Shape::box:
        box_hits(o, d, take);
        break;
    }
    if (!found)
      return std::nullopt;
    return h;
  }

  /// The flat ends of a cylinder.
  template <class Take>
  void cylinder_caps(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Take& take) const {
    const Eigen::Vector3d axis = (b_ - a_).normalized();
    for (const auto& [c, n] : {std::pair{a_, Eigen::Vector3d(-axis)}, std::pair{b_, axis}}) {
      const double dn = d.dot(n);
      if (std::abs(dn) < 1e-15)
        continue;
      const double t = (c - o).dot(n) / dn;
      if ((o + t * d - c).squaredNorm() <= radius_ * radius_)
        take(t, n);
    }
  }

  /// An ellipsoid: a unit sphere in the scaled frame, with the same t.
  template <class Take>
  void ellipsoid_hits(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Take& take) const {
    const Eigen::Vector3d ol = (R_.transpose() * (o - a_)).cwiseQuotient(half_);
    const Eigen::Vector3d dl = (R_.transpose() * d).cwiseQuotient(half_);
    const double A = dl.squaredNorm();
    const double B = ol.dot(dl);
    const double C = ol.squaredNorm() - 1.0;
    const double disc = B * B - A * C;
    if (disc < 0.0)
      return;
    const double s = std::sqrt(disc);
    for (const double t : {(-B - s) / A, (-B + s) / A}) {
      const Eigen::Vector3d pl = ol + t * dl;
      take(t, (R_ * pl.cwiseQuotient(half_)).normalized());
    }
  }

  /// A box: the slab test in its frame, each hit with its face's normal.
  template <class Take>
  void box_hits(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Take& take) const {
    const Eigen::Vector3d ol = R_.transpose() * (o - a_);
    const Eigen::Vector3d dl = R_.transpose() * d;
    double t0 = -std::numeric_limits<double>::infinity();
    double t1 = std::numeric_limits<double>::infinity();
    int axis0 = 0, axis1 = 0;
    for (int k = 0; k < 3; ++k) {
      if (std::abs(dl[k]) < 1e-15) {
        if (std::abs(ol[k]) > half_[k])
          return;
        continue;
      }
      double ta = (-half_[k] - ol[k]) / dl[k];
      double tb = (half_[k] - ol[k]) / dl[k];
      if (ta > tb)
        std::swap(ta, tb);
      if (ta > t0) {
        t0 = ta;
        axis0 = k;
      }
      if (tb < t1) {
        t1 = tb;
        axis1 = k;
      }
    }
    if (t0 > t1)
      return;
    const auto face = [&](int k, double t) {
      Eigen::Vector3d n = Eigen::Vector3d::Zero();
      n[k] = (ol[k] + t * dl[k]) > 0.0 ? 1.0 : -1.0;
      return Eigen::Vector3d(R_ * n);
    };
    take(t0, face(axis0, t0));
    take(t1, face(axis1, t1));
  }

 public:
  // Read access for tests and users who build their own renderers.
  [[nodiscard]] const Eigen::Vector3d& a() const noexcept { return a_; }
  [[nodiscard]] const Eigen::Vector3d& b() const noexcept { return b_; }
  [[nodiscard]] double radius() const noexcept { return radius_; }
  [[nodiscard]] const Eigen::Matrix3d& axes() const noexcept { return R_; }
  [[nodiscard]] const Eigen::Vector3d& half() const noexcept { return half_; }

 private:
  Primitive(Shape s, Label l) : shape_(s), label_(l) {}

  static Primitive oriented(Shape shape, const Eigen::Vector3d& centre, const Eigen::Matrix3d& axes,
                            const Eigen::Vector3d& half, Label label) {
    Primitive p(shape, label);
    p.a_ = centre;
    p.R_ = checked_rotation(axes);
    p.half_ = checked_half(half);
    return p;
  }

  static Eigen::Vector3d checked_unit(const Eigen::Vector3d& v, const char* what) {
    if (!v.allFinite() || v.norm() < 1e-12)
      throw std::invalid_argument(std::string("Primitive: ") + what +
                                  " must be a finite, non-zero vector");
    return v.normalized();
  }
  static double checked_radius(double r) {
    if (!(r > 0.0) || !std::isfinite(r))
      throw std::invalid_argument("Primitive: radius must be > 0 and finite");
    return r;
  }
  static Eigen::Vector3d checked_half(const Eigen::Vector3d& h) {
    if (!h.allFinite() || !(h.minCoeff() > 0.0))
      throw std::invalid_argument("Primitive: half extents must be > 0 and finite");
    return h;
  }
  static Eigen::Matrix3d checked_rotation(const Eigen::Matrix3d& R) {
    if (!R.allFinite() || !(R.transpose() * R).isApprox(Eigen::Matrix3d::Identity(), 1e-6))
      throw std::invalid_argument("Primitive: axes must be orthonormal");
    return R;
  }

  template <class Take>
  static void sphere_hits(const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                          const Eigen::Vector3d& c, double r, const Take& take) {
    const Eigen::Vector3d oc = o - c;
    const double B = oc.dot(d);
    const double C = oc.squaredNorm() - r * r;
    const double disc = B * B - C;
    if (disc < 0.0)
      return;
    const double s = std::sqrt(disc);
    for (const double t : {-B - s, -B + s})
      take(t, (oc + t * d) / r);
  }

  // The open cylinder between a_ and b_ (the side only).
  template <class Take>
  void cylinder_body(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Take& take) const {
    const Eigen::Vector3d ab = b_ - a_;
    const double len2 = ab.squaredNorm();
    if (len2 < 1e-24)
      return;
    const Eigen::Vector3d ao = o - a_;
    const double dab = d.dot(ab);
    const double aoab = ao.dot(ab);
    const double A = len2 - dab * dab;
    const double B = len2 * ao.dot(d) - aoab * dab;
    const double C = len2 * ao.squaredNorm() - aoab * aoab - radius_ * radius_ * len2;
    if (std::abs(A) < 1e-18)
      return;  // parallel to the axis: only the ends can be hit
    const double disc = B * B - A * C;
    if (disc < 0.0)
      return;
    const double s = std::sqrt(disc);
    for (const double t : {(-B - s) / A, (-B + s) / A}) {
      const double y = aoab + t * dab;  // position along the axis, times len2
      if (y < 0.0 || y > len2)
        continue;
      const Eigen::Vector3d p = ao + t * d;
      take(t, (p - ab * (y / len2)) / radius_);
    }
  }

  Shape shape_;
  Label label_;
  Eigen::Vector3d a_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d b_ = Eigen::Vector3d::Zero();
  double radius_ = 0.0;
  Eigen::Matrix3d R_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d half_ = Eigen::Vector3d::Zero();
};

/// What a camera sees: a set of primitives (the camera's own coordinates when rendered).
struct Scene {
  std::vector<Primitive> primitives;

  Scene& add(const Primitive& p) {
    primitives.push_back(p);
    return *this;
  }
  Scene& add(const Scene& s) {
    primitives.insert(primitives.end(), s.primitives.begin(), s.primitives.end());
    return *this;
  }
  /// Every primitive moved by T.
  [[nodiscard]] Scene transformed(const Eigen::Isometry3d& T) const {
    Scene s;
    s.primitives.reserve(primitives.size());
    for (const auto& p : primitives)
      s.primitives.push_back(p.transformed(T));
    return s;
  }
};

}  // namespace handpose::synth
