// Definition 3 (classification) and theorem 4 (decomposition into simple open chains).
#include <algorithm>
#include <deque>
#include <set>

#include "chain/graph.hpp"
#include "klimt/error.hpp"

namespace klimt {
namespace detail {

AttachmentGraph build_graph(const Chain& chain) {
  AttachmentGraph g;
  g.nbases = static_cast<int>(chain.bases.size());
  g.nlinks = static_cast<int>(chain.links.size());
  for (int i = 0; i < g.nlinks; ++i) g.link_index.emplace(chain.links[i].name, i);
  const int n = g.nbases + g.nlinks;
  g.out.resize(n);
  g.adjacent.resize(n);
  auto attach = [&](int from, const std::string& to_name, int successor) {
    auto it = g.link_index.find(to_name);
    if (it == g.link_index.end()) return;  // an end effector, or unknown
    const int to = g.link_node(it->second);
    if (to == from) return;  // self attachment is rejected by compile()
    g.out[from].push_back({to, successor});
    auto add = [&](int a, int b) {
      if (std::find(g.adjacent[a].begin(), g.adjacent[a].end(), b) == g.adjacent[a].end())
        g.adjacent[a].push_back(b);
    };
    add(from, to);
    add(to, from);
  };
  for (int b = 0; b < g.nbases; ++b) attach(b, chain.bases[b].name, -1);
  for (int l = 0; l < g.nlinks; ++l) {
    const auto& succ = chain.links[l].successors;
    for (int s = 0; s < static_cast<int>(succ.size()); ++s) attach(g.link_node(l), succ[s].name, s);
  }
  return g;
}

ShortestPaths shortest_paths(const AttachmentGraph& g) {
  const int n = g.nbases + g.nlinks;
  ShortestPaths sp;
  sp.parent.assign(n, -1);
  sp.successor.assign(n, -1);
  sp.depth.assign(n, -1);
  std::deque<int> queue;
  for (int b = 0; b < g.nbases; ++b) {
    sp.depth[b] = 0;
    queue.push_back(b);
  }
  while (!queue.empty()) {
    const int u = queue.front();
    queue.pop_front();
    for (const auto& e : g.out[u]) {
      if (sp.depth[e.to] >= 0) continue;
      sp.depth[e.to] = sp.depth[u] + 1;
      sp.parent[e.to] = u;
      sp.successor[e.to] = e.successor;
      queue.push_back(e.to);
    }
  }
  return sp;
}

bool is_chain(const Chain& chain) {
  const AttachmentGraph g = build_graph(chain);
  const ShortestPaths sp = shortest_paths(g);
  for (int l = 0; l < g.nlinks; ++l)
    if (sp.depth[g.link_node(l)] < 0) return false;
  return true;
}

namespace {

// The largest set of links in which every link is attached to at least two distinct elements
// (links of the set or bases), restricted to links that still reach a base through the set:
// the union of all closed sub chains. `removed` node is left out entirely.
std::vector<bool> closed_core(const AttachmentGraph& g, int removed) {
  const int n = g.nbases + g.nlinks;
  std::vector<bool> alive(n, true);
  if (removed >= 0) alive[removed] = false;
  bool changed = true;
  while (changed) {
    changed = false;
    for (int u = g.nbases; u < n; ++u) {
      if (!alive[u]) continue;
      int degree = 0;
      for (int v : g.adjacent[u]) degree += alive[v];
      if (degree < 2) {
        alive[u] = false;
        changed = true;
      }
    }
  }
  // Keep the components that touch a base (a sub chain needs its links connected to a base).
  std::vector<bool> keep(n, false);
  std::deque<int> queue;
  for (int b = 0; b < g.nbases; ++b)
    if (alive[b]) {
      keep[b] = true;
      queue.push_back(b);
    }
  while (!queue.empty()) {
    const int u = queue.front();
    queue.pop_front();
    for (int v : g.adjacent[u])
      if (alive[v] && !keep[v] && !g.is_base(v)) {
        keep[v] = true;
        queue.push_back(v);
      }
  }
  for (int b = 0; b < g.nbases; ++b) keep[b] = false;
  return keep;
}

bool any_link(const AttachmentGraph& g, const std::vector<bool>& set) {
  for (int l = 0; l < g.nlinks; ++l)
    if (set[g.link_node(l)]) return true;
  return false;
}

}  // namespace
}  // namespace detail

Classification classify(const Chain& chain) {
  using detail::AttachmentGraph;
  const AttachmentGraph g = detail::build_graph(chain);
  Classification c;

  c.is_true = true;
  for (int b = 0; b < g.nbases; ++b)
    if (g.adjacent[b].size() != 1) c.is_true = false;

  // Connected: every two links joined through links only.
  bool links_connected = true;
  if (g.nlinks > 0) {
    std::vector<bool> seen(g.nbases + g.nlinks, false);
    std::deque<int> queue{g.link_node(0)};
    seen[g.link_node(0)] = true;
    int count = 1;
    while (!queue.empty()) {
      const int u = queue.front();
      queue.pop_front();
      for (int v : g.adjacent[u])
        if (!g.is_base(v) && !seen[v]) {
          seen[v] = true;
          ++count;
          queue.push_back(v);
        }
    }
    links_connected = count == g.nlinks;
  }
  c.connected = c.is_true && links_connected && detail::is_chain(chain);
  if (!c.connected) return c;

  c.simple = true;
  c.closed = true;
  for (int l = 0; l < g.nlinks; ++l) {
    const size_t degree = g.adjacent[g.link_node(l)].size();
    if (degree > 2) c.simple = false;
    if (degree < 2) c.closed = false;
  }
  const std::vector<bool> core = detail::closed_core(g, -1);
  c.open = !detail::any_link(g, core);
  // Partly closed: some closed sub chain leaves an element out; the shortest path from a base
  // to that element (theorem 4) is then an open sub chain not inside it.
  if (!c.open) {
    for (int node = 0; node < g.nbases + g.nlinks && !c.partly_closed; ++node)
      if (detail::any_link(g, detail::closed_core(g, node))) c.partly_closed = true;
  }
  return c;
}

std::vector<OpenChain> decompose(const Chain& chain) {
  const detail::AttachmentGraph g = detail::build_graph(chain);
  const detail::ShortestPaths sp = detail::shortest_paths(g);
  std::vector<OpenChain> result;
  for (int l = 0; l < g.nlinks; ++l) {
    int node = g.link_node(l);
    if (sp.depth[node] < 0)
      throw Error((chain.source.empty() ? chain.name : chain.source) + ": link '" +
                  chain.links[l].name + "' has no path to a base");
    OpenChain oc;
    oc.link = chain.links[l].name;
    for (; node >= 0; node = sp.parent[node])
      oc.path.push_back(g.is_base(node) ? chain.bases[node].name
                                        : chain.links[node - g.nbases].name);
    std::reverse(oc.path.begin(), oc.path.end());
    result.push_back(std::move(oc));
  }
  return result;
}

Chain simple_open_chain(const Chain& chain, const std::string& name) {
  std::string link = name;
  const EndEffector* ee = chain.find_end_effector(name);
  if (ee) {
    link.clear();
    for (const Link& l : chain.links)
      for (const Successor& s : l.successors)
        if (s.name == name) link = l.name;
  } else if (!chain.find_link(name)) {
    throw Error((chain.source.empty() ? chain.name : chain.source) + ": no link or end effector named '" + name + "'");
  }
  Chain sub;
  sub.name = chain.name;
  sub.source = chain.source;
  if (link.empty()) {  // an end effector carried by a base
    for (const Base& b : chain.bases)
      if (b.name == name) sub.bases.push_back(b);
    sub.end_effectors.push_back(*ee);
    return sub;
  }
  std::vector<std::string> path;
  for (const OpenChain& oc : decompose(chain))
    if (oc.link == link) path = oc.path;
  for (const Base& b : chain.bases)
    if (b.name == path[1]) {
      sub.bases.push_back(b);
      break;
    }
  for (size_t i = 1; i < path.size(); ++i) {
    Link l = *chain.find_link(path[i]);
    const std::string next = i + 1 < path.size() ? path[i + 1] : (ee ? name : "");
    l.successors.erase(std::remove_if(l.successors.begin(), l.successors.end(),
                                      [&](const Successor& s) { return s.name != next; }),
                       l.successors.end());
    sub.links.push_back(std::move(l));
  }
  if (ee) sub.end_effectors.push_back(*ee);
  return sub;
}

}  // namespace klimt
