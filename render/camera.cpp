// Cameras: look-at, orbit, following a point, fitting a frame, projecting points.
#include <algorithm>
#include <cmath>

#include "internal.hpp"

namespace klimt::render {

namespace {

using Eigen::Vector3d;

constexpr double kDeg = M_PI / 180.0;

// Right, up and forward unit vectors of a camera; a degenerate up (parallel to the view) is
// replaced by the world axis least parallel to it.
void basis(const Camera& c, Vector3d& right, Vector3d& up, Vector3d& forward) {
  forward = c.target - c.position;
  if (forward.norm() < 1e-12) forward = -Vector3d::UnitX();
  forward.normalize();
  Vector3d u = c.up.norm() > 1e-12 ? Vector3d(c.up.normalized()) : Vector3d::UnitZ();
  if (std::abs(forward.dot(u)) > 0.9999) {
    const Vector3d a = forward.cwiseAbs();
    u = a.x() <= a.y() && a.x() <= a.z() ? Vector3d::UnitX() : (a.y() <= a.z() ? Vector3d::UnitY() : Vector3d::UnitZ());
  }
  right = forward.cross(u).normalized();
  up = right.cross(forward);
}

// Corners of the oriented boxes of every item, and the trail points: what a camera must see.
std::vector<Vector3d> visible_points(const Frame& frame) {
  std::vector<Vector3d> points;
  for (const Item& item : frame.items) {
    const Eigen::AlignedBox3d local = detail::local_bounds(item);
    if (local.isEmpty()) continue;
    for (int corner = 0; corner < 8; ++corner)
      points.push_back(item.X_WG * local.corner(static_cast<Eigen::AlignedBox3d::CornerType>(corner)));
  }
  for (const Trail& t : frame.trails) points.insert(points.end(), t.points.begin(), t.points.end());
  for (const Axes& a : frame.axes)
    for (int k = 0; k < 4; ++k)
      points.push_back(a.X_WF * (k < 3 ? Vector3d(a.length * Vector3d::Unit(k)) : Vector3d(Vector3d::Zero())));
  return points;
}

}  // namespace

Camera Camera::look_at(const Vector3d& position, const Vector3d& target, const Vector3d& up, double fov_deg) {
  Camera c;
  c.position = position;
  c.target = target;
  c.up = up;
  c.fov_deg = fov_deg;
  return c;
}

Camera Camera::orbit(const Vector3d& target, double distance, double azimuth_deg, double elevation_deg,
                     double fov_deg) {
  const double az = azimuth_deg * kDeg, el = elevation_deg * kDeg;
  const Vector3d dir(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
  return look_at(target + distance * dir, target, Vector3d::UnitZ(), fov_deg);
}

Camera Camera::following(const Vector3d& p_W) const {
  Camera c = *this;
  c.position = p_W + (position - target);
  c.target = p_W;
  return c;
}

double Camera::azimuth_deg() const {
  const Vector3d d = position - target;
  return std::atan2(d.y(), d.x()) / kDeg;
}

double Camera::elevation_deg() const {
  const Vector3d d = position - target;
  const double n = d.norm();
  return n > 0 ? std::asin(std::clamp(d.z() / n, -1.0, 1.0)) / kDeg : 0.0;
}

Eigen::Matrix4d Camera::view() const {
  Vector3d r, u, f;
  basis(*this, r, u, f);
  Eigen::Matrix4d V = Eigen::Matrix4d::Identity();
  V.block<1, 3>(0, 0) = r.transpose();
  V.block<1, 3>(1, 0) = u.transpose();
  V.block<1, 3>(2, 0) = -f.transpose();
  V(0, 3) = -r.dot(position);
  V(1, 3) = -u.dot(position);
  V(2, 3) = f.dot(position);
  return V;
}

Eigen::Matrix4d Camera::projection(double aspect, double near_d, double far_d) const {
  const double f = 1.0 / std::tan(0.5 * std::clamp(fov_deg, 1.0, 170.0) * kDeg);
  Eigen::Matrix4d P = Eigen::Matrix4d::Zero();
  P(0, 0) = f / aspect;
  P(1, 1) = f;
  P(2, 2) = (far_d + near_d) / (near_d - far_d);
  P(2, 3) = 2 * far_d * near_d / (near_d - far_d);
  P(3, 2) = -1;
  return P;
}

Camera fit(const Frame& frame, double aspect, const Camera& camera) {
  const std::vector<Vector3d> points = visible_points(frame);
  Camera c = camera;
  if (points.empty()) return c;
  Vector3d r, u, f;
  basis(camera, r, u, f);
  constexpr double margin = 1.06;
  const double tan_v = std::tan(0.5 * std::clamp(camera.fov_deg, 1.0, 170.0) * kDeg) / margin;
  const double tan_h = tan_v * aspect;
  Eigen::AlignedBox3d box;
  for (const Vector3d& p : points) box.extend(p);
  Vector3d target = box.center();
  double distance = 1;
  // Distance that fits every point around the target, then the target moved to the middle of
  // what the camera sees; three rounds settle it.
  for (int round = 0; round < 3; ++round) {
    distance = 1e-3;
    for (const Vector3d& p : points) {
      const Vector3d d = p - target;
      const double x = d.dot(r), y = d.dot(u), z = d.dot(f);
      distance = std::max({distance, std::abs(x) / tan_h - z, std::abs(y) / tan_v - z});
    }
    double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
    for (const Vector3d& p : points) {
      const Vector3d d = p - target;
      const double depth = distance + d.dot(f);
      const double x = d.dot(r) / (depth * tan_h), y = d.dot(u) / (depth * tan_v);
      xmin = std::min(xmin, x), xmax = std::max(xmax, x), ymin = std::min(ymin, y), ymax = std::max(ymax, y);
    }
    target += r * (0.5 * (xmin + xmax) * distance * tan_h) + u * (0.5 * (ymin + ymax) * distance * tan_v);
  }
  distance = 1e-3;
  for (const Vector3d& p : points) {
    const Vector3d d = p - target;
    distance = std::max({distance, std::abs(d.dot(r)) / tan_h - d.dot(f), std::abs(d.dot(u)) / tan_v - d.dot(f)});
  }
  c.target = target;
  c.position = target - distance * f;
  return c;
}

Camera auto_frame(const Frame& frame, double aspect, double azimuth_deg, double elevation_deg, double fov_deg) {
  const Eigen::AlignedBox3d box = frame.bounds();
  const Vector3d centre = box.isEmpty() ? Vector3d(Vector3d::Zero()) : Vector3d(box.center());
  return fit(frame, aspect, Camera::orbit(centre, 1.0, azimuth_deg, elevation_deg, fov_deg));
}

std::optional<Eigen::Vector2d> project(const Camera& camera, int width, int height, const Vector3d& p_W) {
  const double aspect = static_cast<double>(width) / std::max(1, height);
  const Eigen::Vector4d clip = camera.projection(aspect, 0.01, 100.0) * camera.view() * p_W.homogeneous();
  if (clip.w() <= 1e-12) return std::nullopt;
  const double x = clip.x() / clip.w(), y = clip.y() / clip.w();
  return Eigen::Vector2d((0.5 * x + 0.5) * width, (0.5 - 0.5 * y) * height);
}

}  // namespace klimt::render
