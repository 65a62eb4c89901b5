// Protobuf fields <-> Eigen, with the checks every call makes on its arguments.
#include <cmath>

#include "server/internal.hpp"

namespace klimt::server {

void fail(grpc::StatusCode code, const std::string& message) { throw RpcError{code, message}; }

Eigen::VectorXd to_vector(const google::protobuf::RepeatedField<double>& values, int size, const std::string& what,
                          const std::string& expected) {
  if (values.size() != size)
    invalid(what + " has " + std::to_string(values.size()) + " entries, expected " + std::to_string(size) + " (" +
            expected + ")");
  Eigen::VectorXd v(size);
  for (int i = 0; i < size; ++i) {
    if (!std::isfinite(values[i])) invalid(what + " entry " + std::to_string(i) + " is not a finite number");
    v[i] = values[i];
  }
  return v;
}

void put(google::protobuf::RepeatedField<double>* out, const Eigen::Ref<const Eigen::VectorXd>& v) {
  out->Resize(static_cast<int>(v.size()), 0.0);
  for (Eigen::Index i = 0; i < v.size(); ++i) out->Set(static_cast<int>(i), v[i]);
}

void put_pose(google::protobuf::RepeatedField<double>* out, const Eigen::Isometry3d& X) {
  out->Resize(16, 0.0);
  const Eigen::Matrix4d& M = X.matrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) out->Set(r * 4 + c, M(r, c));
}

Eigen::Isometry3d to_pose(const google::protobuf::RepeatedField<double>& values, const std::string& what) {
  if (values.size() != 16)
    invalid(what + " has " + std::to_string(values.size()) + " entries, expected 16 (a 4x4 pose, row by row)");
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) {
      const double x = values[r * 4 + c];
      if (!std::isfinite(x)) invalid(what + " entry " + std::to_string(r * 4 + c) + " is not a finite number");
      M(r, c) = x;
    }
  if (M.row(3) != Eigen::RowVector4d(0, 0, 0, 1)) invalid(what + ": the bottom row must be 0 0 0 1");
  const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
  if (!(R.transpose() * R).isApprox(Eigen::Matrix3d::Identity(), 1e-6) || R.determinant() < 0)
    invalid(what + ": the top-left 3x3 block is not a rotation");
  Eigen::Isometry3d X;
  X.matrix() = M;
  return X;
}

Eigen::Vector3d to_vector3(const google::protobuf::RepeatedField<double>& values, const std::string& what,
                           const Eigen::Vector3d& fallback) {
  if (values.empty()) return fallback;
  return to_vector(values, 3, what, "x, y, z");
}

void describe(const Model& model, pb::ModelDescription* out) {
  out->set_name(model.name);
  out->set_source(model.source);
  out->set_nq(model.nq);
  out->set_nv(model.nv);
  out->set_nq_all(model.nq_all);
  out->clear_joint_names();
  for (int j : model.independent) out->add_joint_names(model.joints[j].name);
  out->clear_link_names();
  for (const Body& b : model.bodies) out->add_link_names(b.name);
  out->clear_frame_names();
  for (const FrameInfo& f : model.frames) out->add_frame_names(f.name);
  // Limits per independent coordinate; a floating joint's 7 coordinates have none.
  Eigen::VectorXd lower = Eigen::VectorXd::Constant(model.nq, -kInf), upper = Eigen::VectorXd::Constant(model.nq, kInf);
  for (int j : model.independent) {
    const JointInfo& joint = model.joints[j];
    if (joint.nq == 1) {
      lower[joint.iq] = joint.lower;
      upper[joint.iq] = joint.upper;
    }
  }
  put(out->mutable_lower(), lower);
  put(out->mutable_upper(), upper);
  put(out->mutable_q_initial(), model.q_initial);
}

}  // namespace klimt::server
