// The attachment graph of a chain: bases and links as nodes, attachments as edges. Shared by
// classification, decomposition and compile.
#pragma once

#include <string>
#include <unordered_map>
#include <vector>

#include "klimt/chain.hpp"

namespace klimt::detail {

struct AttachmentGraph {
  int nbases = 0, nlinks = 0;
  /// Node ids: bases 0..nbases-1, then links in chain order.
  int link_node(int link) const { return nbases + link; }
  bool is_base(int node) const { return node < nbases; }
  /// Directed edges node -> link node (from a base's b_name or a link's successor list),
  /// with the index of the successor (-1 for a base).
  struct Edge {
    int to = -1;
    int successor = -1;
  };
  std::vector<std::vector<Edge>> out;
  /// Undirected neighbours, without duplicates (the paper's attachment relation).
  std::vector<std::vector<int>> adjacent;
  std::unordered_map<std::string, int> link_index;
};

/// Builds the graph; names that are neither links nor end effectors are skipped (compile()
/// reports them).
AttachmentGraph build_graph(const Chain& chain);

/// Shortest paths from the bases along attachments (breadth first, bases and successors in
/// file order): for each node its predecessor node (-1 for bases and unreached links) and the
/// edge used.
struct ShortestPaths {
  std::vector<int> parent;
  std::vector<int> successor;  ///< successor index in the parent link, -1 from a base
  std::vector<int> depth;      ///< -1 when unreached
};
ShortestPaths shortest_paths(const AttachmentGraph& graph);

/// Definition 1 on the structure: every link is reached from a base.
bool is_chain(const Chain& chain);

}  // namespace klimt::detail
