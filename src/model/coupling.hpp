// Expressions of dependent joints (muparser), kept out of the public headers.
#pragma once

#include <memory>
#include <optional>
#include <utility>
#include <string>
#include <vector>

#include "klimt/chain.hpp"

namespace klimt::detail {

/// One compiled expression f(x1..xm) with its own input buffer.
class Expression {
 public:
  /// Parses `fn` over inputs named x (when m == 1), x1..xm and `names` where they are valid
  /// identifiers. Throws klimt::Error with `context` on a syntax error or unknown variable.
  Expression(const std::string& fn, const std::vector<std::string>& names, const std::string& context);
  ~Expression();
  Expression(const Expression&) = delete;
  Expression& operator=(const Expression&) = delete;

  double* inputs() { return inputs_.data(); }
  int size() const { return static_cast<int>(inputs_.size()); }
  /// f at the current inputs; no allocation.
  double eval();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::vector<double> inputs_;
};

/// multiplier and offset when `e` (one input) is affine: f(x) = multiplier * x + offset at every
/// sample point to 1e-12 relative; nullopt otherwise.
std::optional<std::pair<double, double>> affine_form(Expression& e);

/// The dependency as multiplier and offset of its single input, when it is given so or its
/// expression is affine; nullopt otherwise. Throws klimt::Error (with `context`) on a bad
/// expression.
std::optional<std::pair<double, double>> linear_dependency(const Dependency& d, const std::string& context);

}  // namespace klimt::detail

namespace klimt::detail {
struct CouplingEvaluators {
  std::vector<std::unique_ptr<Expression>> expr;  ///< per coupling; null for linear ones
};
}  // namespace klimt::detail
