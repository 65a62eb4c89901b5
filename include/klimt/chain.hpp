// The chain structure of "A General Approach for Modeling Robots" (KLIMT), definitions 1-7.
//
// A chain K = (B, L) has bases B_i = (b_name, b_att) and links Omega = (l_name, j_value, D, E, S).
// A link and its joint are one unit: the link's joint moves it about (or along) its axis in the
// frame that its predecessor's attribute (or its base's b_att) gives. Successors that are not
// links are end effectors: RTCP (another chain can be mounted there) or VTCP (nothing can).
//
// Chains are name-based and editable; compile() (model.hpp) turns one into an index-based Model
// and does all validation once.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace klimt {

enum class JointType { Revolute, Continuous, Prismatic, Fixed, Floating };

/// "revolute", "continuous", "prismatic", "fixed", "floating".
const char* to_string(JointType type);
/// Parses a joint type name; throws klimt::Error naming `context` on an unknown one.
JointType joint_type_from_string(const std::string& name, const std::string& context);
/// True for revolute, continuous and prismatic joints (one coordinate each).
bool is_scalar(JointType type);

enum class DhConvention {
  Standard,  ///< Rz(theta) Tz(d) Tx(a) Rx(alpha)
  Modified,  ///< Craig: Rx(alpha) Tx(a) Rz(theta) Tz(d)
};
const char* to_string(DhConvention convention);

/// One row of Denavit-Hartenberg parameters, always with its convention named.
struct DhRow {
  double a = 0, alpha = 0, d = 0, theta = 0;
  DhConvention convention = DhConvention::Standard;
  Eigen::Isometry3d transform() const;
};

/// Pose given as xyz + rpy (URDF order: roll about X, pitch about Y, yaw about Z, fixed axes).
struct Origin {
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();
  Eigen::Vector3d rpy = Eigen::Vector3d::Zero();
  Eigen::Isometry3d transform() const;
  static Origin from_transform(const Eigen::Isometry3d& X);
};

/// The attribute a_i of a successor, or b_att of a base: the relation between two frames.
/// It is a product of elementary steps (origins and DH rows), applied left to right; the files
/// give one step, and mounting composes a_RTCP with b_att by concatenation, which keeps both
/// exactly so that separate() can undo it.
struct Attribute {
  struct Step {
    bool is_dh = false;
    Origin origin;  ///< when !is_dh
    DhRow dh;       ///< when is_dh
  };
  std::vector<Step> steps;  ///< empty: identity

  static Attribute from_origin(const Origin& origin);
  static Attribute from_dh(const DhRow& row);
  Eigen::Isometry3d transform() const;
  /// a_first followed by a_second.
  static Attribute compose(const Attribute& first, const Attribute& second);
  /// True when every step is an origin (so the whole can be written as one origin).
  bool all_origins() const;
};

/// Limits of a joint (part of E). Absent values mean "not given".
struct Limits {
  std::optional<double> lower, upper, velocity, acceleration, jerk, effort;
};

/// Mass properties (part of E), in the link frame.
struct Inertial {
  double mass = 0;
  Origin origin;  ///< centre of mass and orientation of the inertia frame
  /// ixx iyy izz ixy ixz iyz about the centre of mass, in the inertia frame.
  std::array<double, 6> inertia{0, 0, 0, 0, 0, 0};
};

/// How the simulator turns a mesh into a collider (issue 11). Auto: a concave mesh (its volume
/// clearly below its convex hull's) becomes several convex pieces (HACD, cached per file), a
/// convex one its hull. Hull: always the one convex hull of all its vertices (cheaper, but a cup
/// or a finger collides as its hull). Set per robot: `collision: {decompose: auto|hull}`.
enum class MeshCollider { Auto, Hull };

/// Visual or collision geometry (part of E), placed in the link frame.
struct Geometry {
  enum class Kind { Box, Cylinder, Sphere, Capsule, Mesh };
  Kind kind = Kind::Box;
  std::string name;
  Eigen::Vector3d size = Eigen::Vector3d::Zero();  ///< box
  /// Cylinder, sphere, capsule, along z and centred at the origin. A capsule's length is its
  /// straight part, between the centres of its two end spheres (total length + 2 radius).
  double radius = 0, length = 0;
  std::string mesh_uri;                            ///< as written in the file
  std::string mesh_path;                           ///< resolved absolute path
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();  ///< mesh scale (may be negative)
  std::optional<Eigen::Vector4d> color;            ///< rgba
  std::string material;
  Origin origin;
  MeshCollider collider = MeshCollider::Auto;      ///< meshes in the simulator
};

/// The set D of a link: j_value = d_fct(values of the links named in `on`).
/// Either an expression `fn` (muparser syntax; `x` is the input when there is one, x1..xm the
/// inputs in order, and link names that are valid identifiers may be used too) or, when `fn` is
/// empty, the linear form j = multiplier * x + offset of a single input (URDF's <mimic>).
struct Dependency {
  std::vector<std::string> on;
  std::string fn;
  double multiplier = 1, offset = 0;
  bool empty() const { return on.empty(); }
  bool is_linear_form() const { return fn.empty(); }
};

/// An elastic joint (a compliant gearbox, a series-elastic actuator): the motor is a coordinate
/// of its own behind a spring, and the link follows it through the spring (Spong's model: the
/// rotor's kinetic energy is that of its own spin alone). Values on the joint side of the
/// gearbox: the motor inertia is the rotor's reflected inertia N^2 J_rotor.
struct Elastic {
  double stiffness = 0;      ///< N m/rad (prismatic: N/m); positive
  double damping = 0;        ///< N m s/rad (N s/m) in parallel with the spring; not negative
  double motor_inertia = 0;  ///< kg m^2 (prismatic: kg); positive
};

/// The losses and the drive inertia of a joint, as a robot file gives them (URDF's
/// `<dynamics damping friction>`, klimt YAML's `dynamics: {damping, friction, armature}`).
/// The armature is the rotor inertia reflected through the gear, gear_ratio^2 * rotor_inertia:
/// it adds to the joint's diagonal of the mass matrix (the rotor spins with the joint alone, as
/// in Spong's model; its gyroscopic coupling with the links is left out).
struct JointDynamics {
  double damping = 0;   ///< viscous, N m s/rad (prismatic: N s/m); not negative
  double friction = 0;  ///< Coulomb, N m (prismatic: N); not negative
  double armature = 0;  ///< kg m^2 (prismatic: kg); not negative
  bool empty() const { return damping == 0 && friction == 0 && armature == 0; }
};

/// The joint of a link.
struct Joint {
  JointType type = JointType::Fixed;
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  std::string name;  ///< joint name where it differs from the link's (URDF); empty: the link's
  std::optional<Elastic> elastic;  ///< absent: the joint is rigid
  JointDynamics dynamics;
};

/// One successor (n_i, a_i) of a link or, for bases, the attachment itself.
struct Successor {
  std::string name;
  Attribute attribute;
  /// For a second attachment of a link (a closed chain): "point" keeps the two frames'
  /// origins together, "fixed" the whole frames. Ignored on the first (tree) attachment.
  std::string closure = "point";
  int line = 0;  ///< line in the source file; 0 when unknown
};

/// The extension set E of a link.
struct Extensions {
  Limits limits;
  std::optional<Inertial> inertial;
  std::vector<Geometry> visual, collision;
  /// Links whose collisions with this one the simulator's self-collision leaves out (a klimt
  /// robot file's `collision: {ignore: [[LINK, LINK], ...]}`); renamed with the links on mounting.
  std::vector<std::string> collision_ignore;
  std::map<std::string, std::string> extras;  ///< free-form
};

/// A link Omega = (l_name, j_value, D, E, S) together with its joint.
struct Link {
  std::string name;
  Joint joint;
  double value = 0;  ///< j_value: the initial joint value
  Dependency depends;
  Extensions ext;
  std::vector<Successor> successors;
  int line = 0;  ///< line in the source file where it is defined; 0 when unknown
  /// The joint's user-facing name: joint.name if set, else the link's name.
  const std::string& joint_name() const { return joint.name.empty() ? name : joint.name; }
};

/// A base B = (b_name, b_att): b_name names the link or end effector it carries, b_att its
/// pose in the global frame. Bases are fixed and attached to each other by definition.
struct Base {
  std::string name;
  Attribute attribute;
  int line = 0;  ///< line in the source file; 0 when unknown
};

enum class EndEffectorKind { RTCP, VTCP };
const char* to_string(EndEffectorKind kind);

struct EndEffector {
  std::string name;
  EndEffectorKind kind = EndEffectorKind::VTCP;
  int line = 0;  ///< line in the source file; 0 when unknown
};

/// What mount() did, so that separate() can undo it exactly.
struct MountRecord {
  std::string guest;      ///< the guest chain's name; also its prefix for clashing names
  std::string host_link;  ///< link that held the RTCP ("" when the RTCP sat on a base)
  EndEffector rtcp;       ///< the consumed end effector
  Attribute rtcp_attribute;
  std::vector<Base> guest_bases;  ///< the guest's bases as they were
  std::map<std::string, std::string> renamed;  ///< new name -> original name
  std::vector<std::string> links, end_effectors;  ///< guest elements (new names)
};

/// What a maker publishes about a robot or gripper: the `datasheet:` section of a klimt YAML
/// file (the library's catalogue, library.hpp). Not used by kinematics or simulation; the
/// numbers are the maker's, kept beside the model so that users comparing robots see them.
struct Datasheet {
  std::string maker, model;
  std::string kind;  ///< "arm" or "gripper"
  std::string type;  ///< the class as free text: collaborative, industrial, scara, delta, gantry, parallel, ...
  std::optional<double> payload;        ///< kg
  std::optional<double> reach;          ///< m, as the maker measures it (see reach_point, reach_from)
  std::optional<double> mass;           ///< kg
  std::optional<double> repeatability;  ///< m
  std::optional<double> stroke;         ///< m: a gripper's opening range (both fingers together)
  std::optional<double> grip_force_min, grip_force_max;  ///< N
  /// The frame whose position the reach measures (a link or end effector); empty: the first RTCP.
  std::string reach_point;
  /// Where it is measured from: "axis1" (distance from the first joint's axis line, the usual
  /// "horizontal reach") or a link whose frame origin is the centre (a shoulder); empty: axis1.
  std::string reach_from;
  std::vector<std::string> sources;  ///< datasheets and manuals, with their year
  std::string notes;
};

/// A chain K = (B, L) with its end effectors.
struct Chain {
  std::string name;
  std::vector<Base> bases;
  std::vector<Link> links;
  std::vector<EndEffector> end_effectors;
  std::vector<MountRecord> mounts;
  std::optional<Datasheet> datasheet;  ///< the maker's published data, when the file has it
  std::string source;  ///< file it came from, for messages; may be empty

  const Link* find_link(const std::string& name) const;
  Link* find_link(const std::string& name);
  const EndEffector* find_end_effector(const std::string& name) const;
  /// Finds a link by its joint name (URDF; movable joints first) or its own name.
  const Link* find_joint(const std::string& name) const;
};

// ---- Definition 2: chain arithmetic -------------------------------------------------------

/// Element-of: a base or a link of that name (with equal content when `element_of(K, Omega)`).
bool has_base(const Chain& chain, const Base& base);
bool has_link(const Chain& chain, const Link& link);

/// Sub chain: `sub` is a chain and every element of `sub` is an element of `chain`. Links
/// compare by name, j_value, D, E and those successors that lie inside `sub`; attributes compare
/// by their transforms to 1e-12.
bool is_sub_chain(const Chain& sub, const Chain& chain);
/// Equality: each is a sub chain of the other.
bool equal(const Chain& a, const Chain& b);
/// True sub chain: sub chain and not equal.
bool is_true_sub_chain(const Chain& sub, const Chain& chain);
/// Sets how the simulator makes colliders of every mesh of the chain (visual geometry included:
/// a link without collision geometry collides with its visual one).
void set_mesh_collider(Chain& chain, MeshCollider collider);
/// Junction (B1 u B2, L1 u L2). Elements present in both must be equal; a name that means two
/// different things is an error.
Chain junction(const Chain& a, const Chain& b);

// ---- Definition 3: classification ---------------------------------------------------------

struct Classification {
  bool is_true = false;       ///< every base is attached to exactly one link
  bool connected = false;     ///< true, and every two links are joined through links
  bool simple = false;        ///< connected, no link attached to more than two elements
  bool open = false;          ///< connected, and no sub chain is closed
  bool closed = false;        ///< connected, every link attached to two distinct elements
  bool partly_closed = false; ///< connected, an open sub chain not inside a closed one
};
/// Classifies a chain by definition 3 (simple, open, closed and partly closed are defined for
/// connected chains only and are false otherwise).
Classification classify(const Chain& chain);

/// Theorem 4: for each link, the shortest simple open chain connecting it to a base, as the
/// list of names from the base to the link. Ties go to the earlier base / successor in file
/// order. Throws klimt::Error for a link without a path to a base.
struct OpenChain {
  std::string link;
  std::vector<std::string> path;  ///< base name, then links, ending with `link`
};
std::vector<OpenChain> decompose(const Chain& chain);

/// The simple open chain of theorem 4 that connects a link (or the link holding an end
/// effector, which is kept) with a base, as a sub chain of `chain`: its base, the links on the
/// path and only the successors along it. Throws klimt::Error for an unknown name.
Chain simple_open_chain(const Chain& chain, const std::string& link_or_end_effector);

// ---- Section 3.3: mounting --------------------------------------------------------------

/// Mounts `guest` on the RTCP `rtcp` of `host`: every base of the guest becomes a successor of
/// the element that holds the RTCP, with attribute a_RTCP followed by b_att. The RTCP is
/// consumed. Guest names that clash with host names get the prefix `guest.name + "/"`.
/// Throws klimt::Error when `rtcp` is unknown or a VTCP.
Chain mount(const Chain& host, const std::string& rtcp, const Chain& guest);

/// Undoes a mount: returns {host, guest}, equal (definition 2) to the chains given to mount().
/// `guest` is the guest's name as recorded by mount().
std::pair<Chain, Chain> separate(const Chain& assembly, const std::string& guest);

/// Frees a robot from its base (legged and mobile robots, a URDF with no floating joint): the
/// link its one base carries gets a floating joint, and the base moves to the world origin so
/// that the floating coordinates are that link's world pose. Returns the pose the base gave the
/// link (the initial pose of the floating joint). Throws klimt::Error naming the file for a
/// chain on several bases, a base that carries an end effector, or a root link whose joint moves.
Eigen::Isometry3d free_root(Chain& chain);

}  // namespace klimt
