// The throwing halves of the argument checks (model/checks.hpp): the messages name the function,
// the argument and both sizes.
#include "model/checks.hpp"

#include <string>

#include "klimt/error.hpp"

namespace klimt::detail {
namespace {

const char* dimension_name(Dim dim) {
  switch (dim) {
    case Dim::nq: return "nq";
    case Dim::nv: return "nv";
    case Dim::nq_all: return "nq_all";
    case Dim::nv_all: return "nv_all";
  }
  return "?";
}

std::string the_model(const Model& model) { return "the model '" + model.name + "'"; }

// "1 body", "3 bodies".
std::string count(std::size_t n, const char* one, const char* many) {
  return std::to_string(n) + " " + (n == 1 ? one : many);
}

}  // namespace

void throw_size(const char* function, const char* argument, Eigen::Index size, const char* unit, const Model& model,
                Dim dim) {
  throw Error(std::string(function) + ": " + argument + " has " + std::to_string(size) + " " + unit + ", " +
              the_model(model) + " has " + dimension_name(dim) + " = " + std::to_string(dimension(model, dim)));
}

void throw_square(const char* function, const char* argument, Eigen::Index rows, Eigen::Index cols, const Model& model,
                  Dim dim) {
  const std::string n = std::to_string(dimension(model, dim));
  throw Error(std::string(function) + ": " + argument + " is " + std::to_string(rows) + " x " + std::to_string(cols) +
              ", " + the_model(model) + " needs " + n + " x " + n + " (" + dimension_name(dim) + " = " + n + ")");
}

void throw_frame(const char* function, const Model& model, FrameId frame) {
  if (!frame.valid())
    throw Error(std::string(function) + ": the frame is invalid (it names no link or end effector of " +
                the_model(model) + "; look names up with require_frame, which says which names exist)");
  if (frame.body >= 0)
    throw Error(std::string(function) + ": frame names body " + std::to_string(frame.body) + ", " + the_model(model) +
                " has " + count(model.bodies.size(), "body", "bodies"));
  throw Error(std::string(function) + ": frame names end effector " + std::to_string(frame.frame) + ", " +
              the_model(model) + " has " + count(model.frames.size(), "end effector", "end effectors"));
}

void throw_frame(const char* function, const Data& data, FrameId frame) {
  if (!frame.valid())
    throw Error(std::string(function) +
                ": the frame is invalid (it names no link or end effector; look names up with require_frame, which "
                "says which names exist)");
  if (frame.body >= 0)
    throw Error(std::string(function) + ": frame names body " + std::to_string(frame.body) + ", the Data has " +
                count(data.X_WB.size(), "body", "bodies"));
  throw Error(std::string(function) + ": frame names end effector " + std::to_string(frame.frame) + ", the Data has " +
              count(data.X_WF.size(), "end effector", "end effectors"));
}

void throw_data(const char* function, const Model& model, const Data& data) {
  throw Error(std::string(function) + ": the Data was made for another model (" + std::to_string(data.X_WB.size()) +
              " bodies, " + std::to_string(data.q_all.size()) + " coordinates; " + the_model(model) + " has " +
              std::to_string(model.bodies.size()) + " bodies, nq_all = " + std::to_string(model.nq_all) +
              "): make it with Data(model)");
}

void throw_index(const char* function, const char* what, const char* whats, long index, long count,
                 const Model* model) {
  throw Error(std::string(function) + ": " + what + " " + std::to_string(index) + " does not exist (" +
              (model ? the_model(*model) : std::string("the world")) + " has " + std::to_string(count) + " " +
              (count == 1 ? what : whats) + ")");
}

}  // namespace klimt::detail
