#include "core/sim/motion.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>

namespace camnav::sim {
namespace {

// A smooth pseudo-random signal in [-1, 1]: three sinusoids with seeded frequencies and phases.
class Wobble {
 public:
  explicit Wobble(std::mt19937_64& rng) {
    std::uniform_real_distribution<double> freq(0.15, 1.2);
    std::uniform_real_distribution<double> phase(0.0, 2.0 * M_PI);
    for (int i = 0; i < 3; ++i) terms_[i] = {freq(rng), phase(rng)};
  }
  double operator()(double t) const {
    double v = 0.0;
    for (const auto& [f, p] : terms_) v += std::sin(2.0 * M_PI * f * t + p);
    return v / 3.0;
  }

 private:
  std::pair<double, double> terms_[3];
};

}  // namespace

std::optional<std::string> PhoneWalk::Check() const {
  if (waypoints.size() < 2) return "a walk needs at least 2 waypoints";
  if (PolylineLength(waypoints) <= 0.0) return "the waypoints of a walk must not all coincide";
  if (!(speed_mps > 0.0) || speed_mps > 5.0) return "speed_mps must be in (0, 5]";
  if (!(fps > 0.0) || fps > 60.0) return "fps must be in (0, 60]";
  if (!(height_m > 0.0)) return "height_m must be > 0";
  if (std::abs(pitch_deg) > 80.0) return "pitch_deg must be in [-80, 80]";
  if (shake_deg < 0.0 || shake_deg > 20.0) return "shake_deg must be in [0, 20]";
  if (bob_m < 0.0 || bob_m > 0.2) return "bob_m must be in [0, 0.2]";
  if (!(lookahead_m > 0.0)) return "lookahead_m must be > 0";
  if (!(look_first_s >= 0.0 && look_first_s <= 30.0)) return "look_s must be in [0, 30]";
  if (!(look_turn_s > 0.0 && look_turn_s <= 10.0)) return "look_turn_s must be in (0, 10]";
  return std::nullopt;
}

double PolylineLength(const std::vector<Eigen::Vector2d>& points) {
  double length = 0.0;
  for (size_t i = 1; i < points.size(); ++i) length += (points[i] - points[i - 1]).norm();
  return length;
}

Eigen::Vector2d PointAlong(const std::vector<Eigen::Vector2d>& points, double s,
                           Eigen::Vector2d* direction) {
  if (points.empty()) return Eigen::Vector2d::Zero();
  double remaining = std::max(0.0, s);
  for (size_t i = 1; i < points.size(); ++i) {
    const Eigen::Vector2d seg = points[i] - points[i - 1];
    const double len = seg.norm();
    if (len <= 0.0) continue;
    if (remaining <= len || i + 1 == points.size()) {
      if (direction) *direction = seg / len;
      return points[i - 1] + std::min(remaining, len) / len * seg;
    }
    remaining -= len;
  }
  if (direction) *direction = Eigen::Vector2d::UnitX();
  return points.back();
}

PhonePose MakePhonePose(const Eigen::Vector3d& position_in_floor, double yaw_deg, double pitch_deg,
                        double roll_deg) {
  PhonePose pose;
  pose.position_in_floor = position_in_floor;
  pose.yaw_deg = std::remainder(yaw_deg, 360.0);
  if (pose.yaw_deg >= 180.0) pose.yaw_deg -= 360.0;
  pose.pitch_deg = pitch_deg;
  pose.roll_deg = roll_deg;
  pose.cam_from_floor =
      CamFromFloor(CamFromFloorRotation(yaw_deg, pitch_deg, roll_deg), position_in_floor);
  return pose;
}

double StepHz(const PhoneWalk& walk) { return 1.8 * walk.speed_mps / 1.2; }

std::vector<PhonePose> SamplePhoneWalk(const PhoneWalk& walk, uint64_t seed) {
  std::vector<PhonePose> poses;
  if (walk.Check()) return poses;
  std::mt19937_64 rng(seed);
  const Wobble yaw_wobble(rng), pitch_wobble(rng), roll_wobble(rng);
  const double length = PolylineLength(walk.waypoints);
  // Standing first (looking at the point, then turning to the way ahead), then walking.
  const double standing = walk.look_first_at_in_floor ? walk.look_first_s + walk.look_turn_s : 0.0;
  const double duration = standing + length / walk.speed_mps;
  const double step_hz = StepHz(walk);
  // Yaw and pitch (degrees) of the way ahead at arc length s.
  const auto way_ahead = [&](double s, const Eigen::Vector2d& here) {
    Eigen::Vector2d end_direction;
    const Eigen::Vector2d ahead = PointAlong(walk.waypoints, s + walk.lookahead_m, &end_direction);
    Eigen::Vector2d facing = ahead - here;
    if (facing.norm() < 1e-6) facing = end_direction;
    return Eigen::Vector2d(std::atan2(facing.y(), facing.x()) * 180.0 / M_PI, walk.pitch_deg);
  };
  for (int i = 0;; ++i) {
    const double t = i / walk.fps;
    if (t > duration + 1e-9) break;
    const double s = walk.speed_mps * std::max(0.0, t - standing);
    const Eigen::Vector2d here = PointAlong(walk.waypoints, s);
    Eigen::Vector2d yaw_pitch = way_ahead(s, here);
    if (t < standing) {
      const Eigen::Vector3d to =
          *walk.look_first_at_in_floor - Eigen::Vector3d(here.x(), here.y(), walk.height_m);
      const Eigen::Vector2d look(
          std::atan2(to.y(), to.x()) * 180.0 / M_PI,
          std::clamp(-std::atan2(to.z(), to.head<2>().norm()) * 180.0 / M_PI, -45.0, 45.0));
      // Turning the shorter way round, smoothly.
      const double u = std::clamp((t - walk.look_first_s) / walk.look_turn_s, 0.0, 1.0);
      const double w = u * u * (3.0 - 2.0 * u);
      yaw_pitch = look + w * Eigen::Vector2d(std::remainder(yaw_pitch.x() - look.x(), 360.0),
                                             yaw_pitch.y() - look.y());
    }
    const double yaw = yaw_pitch.x() + walk.shake_deg * yaw_wobble(t);
    const double pitch = yaw_pitch.y() + walk.shake_deg * pitch_wobble(t);
    const double roll = walk.shake_deg * roll_wobble(t);
    // No walking bob while standing.
    const double z =
        walk.height_m +
        (t < standing ? 0.0 : walk.bob_m * std::sin(2.0 * M_PI * step_hz * (t - standing)));
    PhonePose pose = MakePhonePose(Eigen::Vector3d(here.x(), here.y(), z), yaw, pitch, roll);
    pose.t = t;
    pose.distance_m = s;
    poses.push_back(pose);
  }
  return poses;
}

std::vector<Person> RandomPeople(const Building& b, size_t floor, int count, double speed_mps,
                                 uint64_t seed) {
  std::vector<Person> people;
  std::vector<size_t> nodes;
  for (size_t i = 0; i < b.landmarks().size(); ++i) {
    if (b.landmarks()[i].floor == floor) nodes.push_back(i);
  }
  if (nodes.empty() || count <= 0) return people;
  std::vector<std::vector<size_t>> neighbours(b.landmarks().size());
  for (const Link& l : b.links()) {
    if (b.landmarks()[l.from].floor != floor || b.landmarks()[l.to].floor != floor) continue;
    neighbours[l.from].push_back(l.to);
    neighbours[l.to].push_back(l.from);
  }
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int k = 0; k < count; ++k) {
    Person p;
    p.label = k + 1;
    p.speed_mps = speed_mps * (0.8 + 0.4 * unit(rng));
    p.height_m = 1.55 + 0.35 * unit(rng);
    p.width_m = 0.45 + 0.15 * unit(rng);
    const double lateral = (unit(rng) - 0.5) * 1.0;
    size_t at =
        nodes[static_cast<size_t>(unit(rng) * static_cast<double>(nodes.size())) % nodes.size()];
    size_t previous = at;
    std::vector<Eigen::Vector2d> route{b.landmarks()[at].position};
    for (int hop = 0; hop < 12 && !neighbours[at].empty(); ++hop) {
      std::vector<size_t> options = neighbours[at];
      if (options.size() > 1) std::erase(options, previous);
      const size_t next =
          options[static_cast<size_t>(unit(rng) * static_cast<double>(options.size())) %
                  options.size()];
      previous = at;
      at = next;
      route.push_back(b.landmarks()[at].position);
    }
    // Offset the route sideways so that people do not all walk on the graph's edges.
    for (size_t i = 0; i < route.size(); ++i) {
      const Eigen::Vector2d d =
          (i + 1 < route.size() ? route[i + 1] - route[i] : route[i] - route[i - (i > 0)]);
      if (d.norm() > 1e-9)
        p.path.push_back(route[i] + lateral * Eigen::Vector2d(-d.y(), d.x()).normalized());
      else
        p.path.push_back(route[i]);
    }
    p.start_offset_m = unit(rng) * PolylineLength(p.path);
    people.push_back(std::move(p));
  }
  return people;
}

Eigen::Vector2d PersonPosition(const Person& person, double t, Eigen::Vector2d* direction) {
  const double length = PolylineLength(person.path);
  if (length <= 0.0) {
    if (direction) *direction = Eigen::Vector2d::UnitX();
    return person.path.empty() ? Eigen::Vector2d::Zero() : person.path.front();
  }
  // Back and forth along the path.
  const double s =
      std::fmod(person.start_offset_m + person.speed_mps * std::max(0.0, t), 2.0 * length);
  Eigen::Vector2d dir;
  Eigen::Vector2d p;
  if (s <= length) {
    p = PointAlong(person.path, s, &dir);
  } else {
    p = PointAlong(person.path, 2.0 * length - s, &dir);
    dir = -dir;
  }
  if (direction) *direction = dir;
  return p;
}

std::vector<Surface> PersonCutouts(const Eigen::Vector2d& at, const Eigen::Vector2d& direction,
                                   double height_m, double width_m) {
  std::vector<Surface> out;
  for (int k = 0; k < 2; ++k) {
    const Eigen::Vector2d across =
        k == 0 ? Eigen::Vector2d(-direction.y(), direction.x()) : direction;
    Surface s;
    const Eigen::Vector3d half(0.5 * width_m * across.x(), 0.5 * width_m * across.y(), 0.0);
    s.origin = Eigen::Vector3d(at.x(), at.y(), height_m) - half;
    s.u_edge = 2.0 * half;
    s.v_edge = Eigen::Vector3d(0.0, 0.0, -height_m);
    out.push_back(s);
  }
  return out;
}

std::vector<Surface> PersonSurfaces(const Person& person, double t,
                                    const std::shared_ptr<const Texture>& texture) {
  Eigen::Vector2d dir;
  const Eigen::Vector2d at = PersonPosition(person, t, &dir);
  std::vector<Surface> out = PersonCutouts(at, dir, person.height_m, person.width_m);
  for (Surface& s : out) {
    s.texture = texture;
    s.label = person.label;
    s.name = "person:" + std::to_string(person.label);
  }
  return out;
}

cv::Mat PersonSilhouette(int w, int h) {
  cv::Mat alpha = cv::Mat::zeros(h, w, CV_8UC1);
  const cv::Scalar on(255);
  const double cx = 0.5 * w;
  auto pt = [&](double x, double y) {
    return cv::Point(static_cast<int>(std::lround(x)), static_cast<int>(std::lround(y)));
  };
  const int head_r = std::max(1, static_cast<int>(0.065 * h));
  cv::circle(alpha, pt(cx, 0.075 * h), head_r, on, cv::FILLED, cv::LINE_AA);
  cv::ellipse(alpha, pt(cx, 0.33 * h),
              cv::Size(static_cast<int>(0.30 * w), static_cast<int>(0.19 * h)), 0, 0, 360, on,
              cv::FILLED, cv::LINE_AA);
  const int limb = std::max(1, static_cast<int>(0.12 * w));
  cv::line(alpha, pt(cx - 0.30 * w, 0.22 * h), pt(cx - 0.40 * w, 0.55 * h), on, limb, cv::LINE_AA);
  cv::line(alpha, pt(cx + 0.30 * w, 0.22 * h), pt(cx + 0.40 * w, 0.55 * h), on, limb, cv::LINE_AA);
  const int leg = std::max(1, static_cast<int>(0.17 * w));
  cv::line(alpha, pt(cx - 0.12 * w, 0.50 * h), pt(cx - 0.16 * w, 0.98 * h), on, leg, cv::LINE_AA);
  cv::line(alpha, pt(cx + 0.12 * w, 0.50 * h), pt(cx + 0.16 * w, 0.98 * h), on, leg, cv::LINE_AA);
  return alpha;
}

}  // namespace camnav::sim
