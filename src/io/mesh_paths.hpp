// How writers refer to mesh files.
#pragma once

#include <string>

#include "klimt/chain.hpp"

namespace klimt::detail {

/// The reference to write for a mesh: package:// and absolute URIs as they were; otherwise the
/// resolved file relative to `out_dir` (or the URI as written when out_dir is empty or the
/// file was never resolved).
std::string mesh_reference(const Geometry& g, const std::string& out_dir);

}  // namespace klimt::detail
