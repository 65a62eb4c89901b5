// Collision queries without dynamics: every body's collision shapes as sim::World makes them
// (ShapeStore: primitives as primitives, meshes as their hulls), placed by klimt's forward
// kinematics and tested by Bullet's narrow phase. For the checks before a run (robots apart and
// free of themselves at the start, the plan against static objects and the ground) and for the
// pairs of a robot's own links that touch in its reference pose, which a World leaves out of
// self-collision. Internal to klimt (Bullet stays in its source file).
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

#include "klimt/model.hpp"
#include "klimt/sim.hpp"

namespace klimt::sim {

/// Two shapes that overlap: bodies by index (-1 for the other kinds), objects by the name they
/// were added with, the ground as "ground".
struct Penetration {
  int body_a = -1, body_b = -1;
  std::string object;   ///< the static object of a body-object pair
  bool ground = false;  ///< a body against the ground
  double depth = 0;     ///< m, how far the shapes overlap (> 0)
};

class CollisionQuery {
 public:
  /// Which pairs a query reports (and tests at all: the broad phase leaves the others out).
  struct Pairs {
    bool self = false;           ///< links of one tree under the world, neither parent of the other
    bool between_trees = false;  ///< links of different trees (the robots of a work cell)
    bool objects = false;        ///< links against the static objects
    bool ground = false;         ///< links against the ground
    bool moving_only = false;    ///< against objects and the ground, only links a joint moves
    /// Body pairs left out (a * bodies + b, both orders): World's self-collision filter.
    std::vector<char> ignore;
  };

  /// The collision shapes of every body (the visual ones where a body has none); throws
  /// klimt::Error naming the model and the link for a shape that cannot be made. `model` must
  /// outlive the query.
  CollisionQuery(const Model& model, Pairs pairs);
  CollisionQuery(Model&&, Pairs) = delete;
  ~CollisionQuery();
  CollisionQuery(const CollisionQuery&) = delete;
  CollisionQuery& operator=(const CollisionQuery&) = delete;

  /// A static object (its geometry's origin ignored, placed at `pose`). Throws as World does.
  void add_object(const std::string& name, const Geometry& geometry, const Eigen::Isometry3d& pose);
  /// The ground plane z = height.
  void add_ground(double height);

  /// Places the bodies at the independent coordinates q (size model.nq).
  void set_configuration(const Eigen::Ref<const Eigen::VectorXd>& q);

  /// Every pair that overlaps by more than `tolerance` (m) at the present configuration, deepest
  /// first. A negative tolerance also reports shapes closer than -tolerance where Bullet's narrow
  /// phase gives separated points (convex shapes within 2 cm; two boxes only once they overlap).
  std::vector<Penetration> penetrations(double tolerance);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The pairs of links of one robot that self-collision leaves out, as a body-pair matrix for
/// Pairs::ignore: those that overlap by more than `tolerance` in the model's initial
/// configuration, those one joint apart (bodies fixed to each other counting as one), the links
/// of each closed loop, the pairs the robot file lists (Model::collision_ignore), and the links
/// of one coupled mechanism
/// (the bodies of joints joined by couplings, with what is fixed to them: a gripper's fingers).
std::vector<char> self_collision_exclusions(const Model& model, double tolerance);

/// Marks in `pairs` (bodies x bodies, both orders) the pairs among the links of the loop that a
/// closure of body a on body b makes: a and b and the links between each and their common
/// ancestor, which stays out (a five-bar leg's four links, not the trunk they hang from). Their
/// pins hold them where their meshes meet, as a mechanism's; colliding, they would jam it.
void exclude_loop(const Model& model, int body_a, int body_b, std::vector<char>& pairs);

/// What a World with `options` leaves out of self-collision: self_collision_exclusions with
/// "touching" as closer than 1 mm, and the pairs in options.self_collision_ignore (klimt::Error
/// naming the model for a name that is no link of it).
std::vector<char> self_collision_ignored(const Model& model, const WorldOptions& options);

}  // namespace klimt::sim
