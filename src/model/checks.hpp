// Argument checks at the public entry points of the algorithms: integer compares of the sizes a
// caller passes against the model's, and of the indices it passes against the model's arrays.
// Always on (a wrong size would be read or written out of bounds, in every build). The throwing
// halves are out of line and cold, so a passing check costs a compare and a branch, and never
// allocates. Internal to klimt.
#pragma once

#include <Eigen/Core>

#include "klimt/kinematics.hpp"
#include "klimt/model.hpp"

namespace klimt::detail {

/// Which dimension of the model a size is checked against.
enum class Dim { nq, nv, nq_all, nv_all };

inline int dimension(const Model& model, Dim dim) {
  switch (dim) {
    case Dim::nq: return model.nq;
    case Dim::nv: return model.nv;
    case Dim::nq_all: return model.nq_all;
    case Dim::nv_all: return model.nv_all;
  }
  return -1;
}

/// Throws "FUNCTION: ARGUMENT has N UNIT, the model 'NAME' has DIM = M".
[[noreturn, gnu::cold]] void throw_size(const char* function, const char* argument, Eigen::Index size, const char* unit,
                                        const Model& model, Dim dim);
/// Throws "FUNCTION: ARGUMENT is R x C, the model 'NAME' needs M x M (DIM = M)".
[[noreturn, gnu::cold]] void throw_square(const char* function, const char* argument, Eigen::Index rows,
                                          Eigen::Index cols, const Model& model, Dim dim);
/// Throws for a FrameId that names no body or end effector of `model`.
[[noreturn, gnu::cold]] void throw_frame(const char* function, const Model& model, FrameId frame);
/// The same for frame_pose(), which knows only the Data.
[[noreturn, gnu::cold]] void throw_frame(const char* function, const Data& data, FrameId frame);
/// Throws for a Data that was not made for `model` (Data(model) sizes every buffer).
[[noreturn, gnu::cold]] void throw_data(const char* function, const Model& model, const Data& data);
/// Throws "FUNCTION: WHAT INDEX does not exist (OWNER has COUNT WHATS)": `what` singular,
/// `whats` plural; the owner is `model`, or the world when it is null.
[[noreturn, gnu::cold]] void throw_index(const char* function, const char* what, const char* whats, long index,
                                         long count, const Model* model);

/// A vector argument (or the columns of a matrix, unit "columns") of dimension `dim`.
inline void check_size(const char* function, const char* argument, Eigen::Index size, const Model& model, Dim dim,
                       const char* unit = "entries") {
  if (size != dimension(model, dim)) [[unlikely]]
    throw_size(function, argument, size, unit, model, dim);
}

/// A square matrix argument of dimension `dim` x `dim`.
inline void check_square(const char* function, const char* argument, Eigen::Index rows, Eigen::Index cols,
                         const Model& model, Dim dim) {
  const int n = dimension(model, dim);
  if (rows != n || cols != n) [[unlikely]]
    throw_square(function, argument, rows, cols, model, dim);
}

/// A frame of `model`: a body index or an end-effector index in range (an invalid FrameId, both
/// -1, fails).
inline void check_frame(const char* function, const Model& model, FrameId frame) {
  const bool ok = frame.body >= 0 ? frame.body < static_cast<int>(model.bodies.size())
                                  : frame.frame >= 0 && frame.frame < static_cast<int>(model.frames.size());
  if (!ok) [[unlikely]]
    throw_frame(function, model, frame);
}

/// `data` was made by Data(model) (or a model of the same shape).
inline void check_data(const char* function, const Model& model, const Data& data) {
  if (data.q_all.size() != model.nq_all || data.X_WB.size() != model.bodies.size() ||
      data.X_WF.size() != model.frames.size() || data.dqall_dq.cols() != model.nv ||
      data.coupling_gradient.size() != model.couplings.size()) [[unlikely]]
    throw_data(function, model, data);
}

/// An index `index` into an array of `count` elements (closures of `model`, objects of a
/// world when `model` is null, ...).
inline void check_index(const char* function, const char* what, const char* whats, long index, long count,
                        const Model* model) {
  if (index < 0 || index >= count) [[unlikely]]
    throw_index(function, what, whats, index, count, model);
}

}  // namespace klimt::detail
