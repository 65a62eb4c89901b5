// Forward kinematics: body and end-effector poses from joint coordinates.
#include "klimt/kinematics.hpp"
#include "kinematics/sincos.hpp"
#include "model/checks.hpp"

namespace klimt {

Eigen::Isometry3d joint_motion(const JointInfo& joint, const double* q) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  switch (joint.type) {
    case JointType::Revolute:
    case JointType::Continuous:
      X.linear() = Eigen::AngleAxisd(q[0], joint.axis).toRotationMatrix();
      break;
    case JointType::Prismatic:
      X.translation() = joint.axis * q[0];
      break;
    case JointType::Floating:
      X.translation() = Eigen::Vector3d(q[0], q[1], q[2]);
      X.linear() = Eigen::Quaterniond(q[3], q[4], q[5], q[6]).normalized().toRotationMatrix();
      break;
    case JointType::Fixed:
      break;
  }
  return X;
}

namespace {

// Poses are Eigen::Isometry3d: a column-major 4x4 whose bottom row stays (0 0 0 1). The hot
// loop works on the raw 3x4 part; Eigen's expression templates on blocks of a 4x4 cost several
// times more instructions here.
inline double* raw(Eigen::Isometry3d& X) { return X.matrix().data(); }
inline const double* raw(const Eigen::Isometry3d& X) { return X.matrix().data(); }

// Columns of a pose as one 4-wide vector each (GCC/Clang vector extension: SSE2 pairs by
// default, one AVX register in the avx2 clone of fk_from_all).
typedef double v4 __attribute__((vector_size(32), aligned(8)));
// The helpers below are always inlined, so their vector ABI never crosses a call.
#pragma GCC diagnostic ignored "-Wpsabi"
#define KLIMT_INLINE inline __attribute__((always_inline))

KLIMT_INLINE v4 load(const double* p) {
  v4 v;
  __builtin_memcpy(&v, p, sizeof v);
  return v;
}
KLIMT_INLINE void store(double* p, v4 v) { __builtin_memcpy(p, &v, sizeof v); }

// C = A * B; each column of C is a combination of A's columns. Bottom rows stay (0 0 0 1).
KLIMT_INLINE void compose(const double* A, const double* B, double* C) {
  const v4 a0 = load(A), a1 = load(A + 4), a2 = load(A + 8), a3 = load(A + 12);
  for (int c = 0; c < 3; ++c) store(C + 4 * c, a0 * B[4 * c] + a1 * B[4 * c + 1] + a2 * B[4 * c + 2]);
  store(C + 12, a0 * B[12] + a1 * B[13] + a2 * B[14] + a3);
}

// L = A * Rot(axis k, angle) for a coordinate axis: two columns change, the others are copied.
KLIMT_INLINE void rotate_about_axis(const double* A, int k, double s, double c, double* L) {
  const v4 a0 = load(A), a1 = load(A + 4), a2 = load(A + 8);
  store(L + 12, load(A + 12));
  switch (k) {
    case 0:  // x: columns y, z
      store(L, a0);
      store(L + 4, a1 * c + a2 * s);
      store(L + 8, a2 * c - a1 * s);
      break;
    case 1:  // y: columns z, x
      store(L + 4, a1);
      store(L + 8, a2 * c + a0 * s);
      store(L, a0 * c - a2 * s);
      break;
    default:  // z: columns x, y
      store(L + 8, a2);
      store(L, a0 * c + a1 * s);
      store(L + 4, a1 * c - a0 * s);
      break;
  }
}

}  // namespace

// Compiled twice (AVX2+FMA and baseline x86-64), picked once at load time by the CPU.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(__SANITIZE_ADDRESS__)
__attribute__((target_clones("arch=x86-64-v3", "default")))
#endif
void fk_from_all(const Model& model, Data& data) {
  detail::check_data("fk_from_all", model, data);
  const int n = static_cast<int>(model.bodies.size());
  // All sines and cosines in one vectorized pass (for every coordinate; cheaper than sorting
  // out which are angles).
  detail::sincos_many(data.q_all.data(), data.sin_q.data(), data.cos_q.data(), model.nq_all);
  alignas(32) double L[16];  // the body in its parent's frame: attachment times joint motion
  v4 c0{}, c1{}, c2{}, c3{};  // columns of the pose computed last
  for (int i = 0; i < n; ++i) {
    const Body& b = model.bodies[i];
    double* C = raw(data.X_WB[i]);
    // First the local pose L = X_PJ * motion(q), which does not depend on the parent: the
    // CPU works on it while the parent's pose is still being computed. The chain of
    // dependent work is then one product per body.
    const double* local = raw(b.X_PJ);
    if (b.joint >= 0) {
      const JointInfo& j = model.joints[b.joint];
      const double q = data.q_all[j.iq_all];
      const double* A = raw(b.X_PJ);
      switch (j.type) {
        case JointType::Revolute:
        case JointType::Continuous:
          if (j.axis_index >= 0) {
            rotate_about_axis(A, j.axis_index, j.axis_sign * data.sin_q[j.iq_all], data.cos_q[j.iq_all], L);
          } else {
            Eigen::Isometry3d M = Eigen::Isometry3d::Identity();
            M.linear() = Eigen::AngleAxisd(q, j.axis).toRotationMatrix();
            compose(A, raw(M), L);
            L[3] = L[7] = L[11] = 0;
            L[15] = 1;
          }
          break;
        case JointType::Prismatic:
          for (int k = 0; k < 16; ++k) L[k] = A[k];
          store(L + 12, load(A + 12) + (load(A) * j.axis[0] + load(A + 4) * j.axis[1] + load(A + 8) * j.axis[2]) * q);
          L[15] = 1;
          break;
        case JointType::Floating: {
          const Eigen::Isometry3d M = joint_motion(j, data.q_all.data() + j.iq_all);
          compose(A, raw(M), L);
          L[3] = L[7] = L[11] = 0;
          L[15] = 1;
          break;
        }
        case JointType::Fixed:
          break;
      }
      local = L;
    }
    // The parent's columns: still in registers when it is the body just computed (serial
    // chains), which saves the store-to-load round trip on the critical path.
    if (b.parent != i - 1 && b.parent >= 0) {
      const double* P = raw(data.X_WB[b.parent]);
      c0 = load(P);
      c1 = load(P + 4);
      c2 = load(P + 8);
      c3 = load(P + 12);
    }
    if (b.parent < 0) {
      c0 = load(local);
      c1 = load(local + 4);
      c2 = load(local + 8);
      c3 = load(local + 12);
    } else if (b.joint < 0 && b.X_PJ_translation_only) {
      const Eigen::Vector3d& t = b.X_PJ.translation();
      c3 = c0 * t[0] + c1 * t[1] + c2 * t[2] + c3;
    } else {
      const v4 n0 = c0 * local[0] + c1 * local[1] + c2 * local[2];
      const v4 n1 = c0 * local[4] + c1 * local[5] + c2 * local[6];
      const v4 n2 = c0 * local[8] + c1 * local[9] + c2 * local[10];
      c3 = c0 * local[12] + c1 * local[13] + c2 * local[14] + c3;
      c0 = n0;
      c1 = n1;
      c2 = n2;
    }
    store(C, c0);
    store(C + 4, c1);
    store(C + 8, c2);
    store(C + 12, c3);
  }
  for (size_t f = 0; f < model.frames.size(); ++f) {
    const FrameInfo& fr = model.frames[f];
    if (fr.body < 0) data.X_WF[f] = fr.X_BF;
    else compose(raw(data.X_WB[fr.body]), raw(fr.X_BF), raw(data.X_WF[f]));
  }
}

void fk(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& q) {
  detail::check_size("fk", "q", q.size(), model, detail::Dim::nq);
  detail::check_data("fk", model, data);
  expand_dependent(model, data, q);
  fk_from_all(model, data);
}

double loop_closure_residual(const Model& model, const Data& data, int closure) {
  detail::check_index("loop_closure_residual", "closure", "closures", closure, static_cast<long>(model.closures.size()),
                      &model);
  detail::check_data("loop_closure_residual", model, data);
  const LoopClosure& c = model.closures[closure];
  const Eigen::Isometry3d X_WA = c.body_a < 0 ? c.X_AF : data.X_WB[c.body_a] * c.X_AF;
  // The joint frame of body b: where its own joint sits.
  const Body& b = model.bodies[c.body_b];
  const Eigen::Isometry3d X_WJ = b.parent < 0 ? b.X_PJ : data.X_WB[b.parent] * b.X_PJ;
  double r = (X_WA.translation() - X_WJ.translation()).norm();
  if (c.fixed) r += Eigen::AngleAxisd(X_WA.linear().transpose() * X_WJ.linear()).angle();
  return r;
}

}  // namespace klimt
