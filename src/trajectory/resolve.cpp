// Names of a program resolved against a model: the joints a motion, a start pose or a gain
// names, within the scope of the whole model or of one robot of an assembly.
#include <algorithm>

#include "klimt/error.hpp"
#include "klimt/trajectory.hpp"

namespace klimt {

JointScope whole_model_scope(const Model& model) {
  JointScope scope;
  for (int ji : model.independent)
    if (model.joints[ji].nq == 1) scope.joints.push_back(ji);
  return scope;
}

namespace {

std::string scope_name(const Model& model, const JointScope& scope, size_t k) {
  return scope.names.empty() ? model.joints[scope.joints[k]].name : scope.names[k];
}

}  // namespace

int resolve_coordinate(const Model& model, const JointScope& scope, const std::string& name, const std::string& where) {
  for (size_t k = 0; k < scope.joints.size(); ++k)
    if (scope_name(model, scope, k) == name) return model.joints[scope.joints[k]].iq;
  const std::string context = scope.owner.empty() ? where : where + ": " + scope.owner;
  // The whole model: joints also by the name of their link, and a precise reason otherwise.
  if (scope.names.empty()) return require_coordinate(model, name, context);
  std::vector<std::string> known;
  for (size_t k = 0; k < scope.joints.size(); ++k) known.push_back(scope_name(model, scope, k));
  throw Error(context + ": " + unknown_name("independent joint", name, known));
}

std::vector<std::pair<int, double>> resolve_joint_values(const std::vector<MotionSpec::JointValue>& values, bool in_order,
                                                         const std::string& where, const Model& model,
                                                         const JointScope& scope) {
  std::vector<std::pair<int, double>> out;
  if (in_order) {
    if (values.size() != scope.joints.size())
      throw Error(where + ": " + (scope.owner.empty() ? "" : scope.owner + ": ") + "a joint target needs " +
                  std::to_string(scope.joints.size()) + " values (the independent joints in order) or a map by name");
    for (size_t k = 0; k < values.size(); ++k) out.emplace_back(model.joints[scope.joints[k]].iq, values[k].value);
    return out;
  }
  for (const MotionSpec::JointValue& jv : values) out.emplace_back(resolve_coordinate(model, scope, jv.name, jv.where), jv.value);
  return out;
}

Motion resolve_motion(const MotionSpec& spec, const Model& model, const JointScope& scope) {
  Motion m = spec.motion;
  m.joints.clear();
  const std::string owner = scope.owner.empty() ? "" : scope.owner + ": ";
  if (m.kind == Motion::Kind::Ptp && !m.goal) m.joints = resolve_joint_values(spec.joints, spec.in_order, spec.joints_where, model, scope);
  if (m.kind == Motion::Kind::Grip) {
    int iq = -1;
    if (!spec.grip_joint.empty()) {
      iq = resolve_coordinate(model, scope, spec.grip_joint, spec.grip_joint_where);
    } else {
      if (scope.joints.size() != 1)
        throw Error(spec.grip_joint_where + ": " + owner + "grip needs 'joint' (" +
                    (scope.owner.empty() ? std::string("the model") : scope.owner) + " has " +
                    std::to_string(scope.joints.size()) + " independent joints)");
      iq = model.joints[scope.joints[0]].iq;
    }
    double value = spec.grip_value;
    if (spec.grip == MotionSpec::Grip::Open) {
      // Open is the joint's initial value in the robot file (j_value).
      for (int ji : model.independent)
        if (model.joints[ji].iq == iq) value = model.joints[ji].initial;
    }
    m.joints.emplace_back(iq, value);
  }
  return m;
}

}  // namespace klimt
