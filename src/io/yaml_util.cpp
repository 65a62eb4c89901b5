// klimt's one number grammar and the YAML readers' number helpers.
#include "io/yaml_util.hpp"

#include <muParser.h>

#include <cmath>
#include <cstdlib>

namespace klimt::detail {

std::optional<double> parse_number(const std::string& text) {
  if (text.empty()) return std::nullopt;
  if (text == ".nan" || text == ".NaN" || text == ".NAN") return std::nan("");
  if (text == ".inf" || text == "+.inf" || text == ".Inf" || text == "+.Inf" || text == ".INF") return INFINITY;
  if (text == "-.inf" || text == "-.Inf" || text == "-.INF") return -INFINITY;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end && *end == '\0') return v;
  // muparser evaluates "1,2" as a list of two results: a number is one.
  if (text.find(',') != std::string::npos) return std::nullopt;
  try {
    mu::Parser p;
    p.DefineConst("pi", M_PI);
    p.SetExpr(text);
    return p.Eval();
  } catch (const mu::Parser::exception_type&) {
    return std::nullopt;
  }
}

double yaml_number(const YAML::Node& n, const std::string& source, const std::string& what, Finite finite) {
  if (!n || !n.IsScalar()) throw Error(yaml_where(source, n) + ": " + what + " must be a number");
  const std::optional<double> v = parse_number(n.Scalar());
  const bool need_finite = finite == Finite::Required;
  if (!v || (need_finite && !std::isfinite(*v)))
    throw Error(yaml_where(source, n) + ": " + what + " is '" + n.Scalar() + "' (expected a " +
                (need_finite ? "finite " : "") + "number)");
  return *v;
}

Eigen::Vector3d yaml_vec3(const YAML::Node& n, const std::string& source, const std::string& what) {
  if (!n.IsSequence() || n.size() != 3) throw Error(yaml_where(source, n) + ": " + what + " must be a list of 3 numbers");
  return {yaml_number(n[0], source, what), yaml_number(n[1], source, what), yaml_number(n[2], source, what)};
}

}  // namespace klimt::detail
