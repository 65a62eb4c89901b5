// Section 3.3 of the paper: mounting one chain on another's RTCP, and separating them again.
#include <algorithm>
#include <set>

#include "klimt/chain.hpp"
#include "klimt/error.hpp"

namespace klimt {
namespace {

std::string chain_label(const Chain& c) { return c.source.empty() ? "chain '" + c.name + "'" : c.source; }

// Applies a name map to every name in `chain` that refers to one of its elements.
void rename_elements(Chain& chain, const std::map<std::string, std::string>& map) {
  auto re = [&](std::string& n) {
    auto it = map.find(n);
    if (it != map.end()) n = it->second;
  };
  for (Base& b : chain.bases) re(b.name);
  for (EndEffector& e : chain.end_effectors) re(e.name);
  for (Link& l : chain.links) {
    re(l.name);
    if (!l.joint.name.empty()) re(l.joint.name);
    for (Successor& s : l.successors) re(s.name);
    for (std::string& d : l.depends.on) re(d);
    for (std::string& other : l.ext.collision_ignore) re(other);
  }
  for (MountRecord& r : chain.mounts) {
    re(r.host_link);
    for (std::string& n : r.links) re(n);
    for (std::string& n : r.end_effectors) re(n);
  }
}

}  // namespace

Chain mount(const Chain& host, const std::string& rtcp, const Chain& guest) {
  const EndEffector* ee = host.find_end_effector(rtcp);
  if (!ee) {
    std::string known;
    for (const EndEffector& e : host.end_effectors) known += (known.empty() ? "" : ", ") + e.name;
    throw Error(chain_label(host) + ": mount: unknown end effector '" + rtcp + "' (end effectors: " +
                (known.empty() ? "none" : known) + ")");
  }
  if (ee->kind != EndEffectorKind::RTCP)
    throw Error(chain_label(host) + ": mount: end effector '" + rtcp +
                "' is a VTCP; chains can only be mounted on an RTCP");
  if (guest.name.empty()) throw Error(chain_label(guest) + ": mount: the guest chain needs a name");
  for (const MountRecord& r : host.mounts)
    if (r.guest == guest.name)
      throw Error(chain_label(host) + ": mount: a chain named '" + guest.name + "' is already mounted");

  MountRecord record;
  record.guest = guest.name;
  record.rtcp = *ee;
  record.guest_bases = guest.bases;

  // Where the RTCP sits: a link's successor, or a base.
  const Link* holder = nullptr;
  const Base* holder_base = nullptr;
  for (const Link& l : host.links)
    for (const Successor& s : l.successors)
      if (s.name == rtcp && !holder) {
        holder = &l;
        record.rtcp_attribute = s.attribute;
      }
  if (!holder)
    for (const Base& b : host.bases)
      if (b.name == rtcp) {
        holder_base = &b;
        record.rtcp_attribute = b.attribute;
      }
  if (!holder && !holder_base)
    throw Error(chain_label(host) + ": mount: end effector '" + rtcp + "' is not attached to anything");
  record.host_link = holder ? holder->name : "";

  // Clashing guest names get the guest's name as prefix.
  // Joint names too (a URDF's, or `joint: {name}`): two arms of one model beside each other would
  // otherwise have two joints 'a1', and a lookup by name find the first.
  std::set<std::string> taken;
  for (const Link& l : host.links) {
    taken.insert(l.name);
    if (!l.joint.name.empty()) taken.insert(l.joint.name);
  }
  for (const EndEffector& e : host.end_effectors) taken.insert(e.name);
  const std::set<std::string> host_names = taken;
  std::map<std::string, std::string> to_new;
  auto claim = [&](const std::string& n) {
    std::string fresh = n;
    if (taken.count(n)) fresh = guest.name + "/" + n;
    if (taken.count(fresh))
      throw Error(chain_label(host) + ": mount: name '" + fresh + "' of guest '" + guest.name +
                  "' is taken even with its prefix");
    taken.insert(fresh);
    if (fresh != n) {
      to_new[n] = fresh;
      record.renamed[fresh] = n;
    }
    return fresh;
  };
  for (const Link& l : guest.links) record.links.push_back(claim(l.name));
  for (const EndEffector& e : guest.end_effectors) record.end_effectors.push_back(claim(e.name));
  for (const Link& l : guest.links)
    if (!l.joint.name.empty() && !to_new.count(l.joint.name) && host_names.count(l.joint.name)) claim(l.joint.name);

  Chain g = guest;
  rename_elements(g, to_new);

  Chain k = host;
  k.end_effectors.erase(std::remove_if(k.end_effectors.begin(), k.end_effectors.end(),
                                       [&](const EndEffector& e) { return e.name == rtcp; }),
                        k.end_effectors.end());
  if (holder) {
    // The RTCP's place among the successors is taken by the guest's bases, each with the
    // attribute a_RTCP followed by b_att.
    Link* h = k.find_link(holder->name);
    auto it = std::find_if(h->successors.begin(), h->successors.end(),
                           [&](const Successor& s) { return s.name == rtcp; });
    const auto pos = it - h->successors.begin();
    h->successors.erase(it);
    std::vector<Successor> added;
    for (const Base& b : g.bases)
      added.push_back({b.name, Attribute::compose(record.rtcp_attribute, b.attribute), "point"});
    h->successors.insert(h->successors.begin() + pos, added.begin(), added.end());
  } else {
    k.bases.erase(std::remove_if(k.bases.begin(), k.bases.end(),
                                 [&](const Base& b) { return b.name == rtcp; }),
                  k.bases.end());
    for (const Base& b : g.bases)
      k.bases.push_back({b.name, Attribute::compose(record.rtcp_attribute, b.attribute)});
  }
  k.links.insert(k.links.end(), g.links.begin(), g.links.end());
  k.end_effectors.insert(k.end_effectors.end(), g.end_effectors.begin(), g.end_effectors.end());
  k.mounts.insert(k.mounts.end(), g.mounts.begin(), g.mounts.end());
  k.mounts.push_back(std::move(record));
  return k;
}

std::pair<Chain, Chain> separate(const Chain& assembly, const std::string& guest_name) {
  auto rec_it = std::find_if(assembly.mounts.begin(), assembly.mounts.end(),
                             [&](const MountRecord& r) { return r.guest == guest_name; });
  if (rec_it == assembly.mounts.end()) {
    std::string known;
    for (const MountRecord& r : assembly.mounts) known += (known.empty() ? "" : ", ") + r.guest;
    throw Error(chain_label(assembly) + ": separate: no mounted chain named '" + guest_name +
                "' (mounted: " + (known.empty() ? "none" : known) + ")");
  }
  const MountRecord& rec = *rec_it;
  const std::set<std::string> guest_links(rec.links.begin(), rec.links.end());
  const std::set<std::string> guest_ees(rec.end_effectors.begin(), rec.end_effectors.end());
  std::set<std::string> guest_elements = guest_links;
  guest_elements.insert(guest_ees.begin(), guest_ees.end());
  std::map<std::string, std::string> to_new;  // original -> name in the assembly
  for (const auto& [fresh, orig] : rec.renamed) to_new[orig] = fresh;
  auto in_assembly = [&](const std::string& original) {
    auto it = to_new.find(original);
    return it == to_new.end() ? original : it->second;
  };

  Chain guest;
  guest.name = rec.guest;
  guest.bases = rec.guest_bases;
  for (const Link& l : assembly.links)
    if (guest_links.count(l.name)) guest.links.push_back(l);
  for (const EndEffector& e : assembly.end_effectors)
    if (guest_ees.count(e.name)) guest.end_effectors.push_back(e);
  for (const MountRecord& r : assembly.mounts)
    if (&r != &rec && guest_links.count(r.host_link)) guest.mounts.push_back(r);
  rename_elements(guest, rec.renamed);

  Chain host = assembly;
  host.links.erase(std::remove_if(host.links.begin(), host.links.end(),
                                  [&](const Link& l) { return guest_links.count(l.name) > 0; }),
                   host.links.end());
  host.end_effectors.erase(
      std::remove_if(host.end_effectors.begin(), host.end_effectors.end(),
                     [&](const EndEffector& e) { return guest_ees.count(e.name) > 0; }),
      host.end_effectors.end());
  host.mounts.erase(std::remove_if(host.mounts.begin(), host.mounts.end(),
                                   [&](const MountRecord& r) {
                                     return r.guest == rec.guest || guest_links.count(r.host_link);
                                   }),
                    host.mounts.end());
  std::set<std::string> base_names;
  for (const Base& b : rec.guest_bases) base_names.insert(in_assembly(b.name));
  if (!rec.host_link.empty()) {
    Link* h = host.find_link(rec.host_link);
    if (!h) throw Error(chain_label(assembly) + ": separate: host link '" + rec.host_link + "' is gone");
    auto first = std::find_if(h->successors.begin(), h->successors.end(),
                              [&](const Successor& s) { return base_names.count(s.name) > 0; });
    const auto pos = first - h->successors.begin();
    h->successors.erase(std::remove_if(h->successors.begin(), h->successors.end(),
                                       [&](const Successor& s) { return base_names.count(s.name) > 0; }),
                        h->successors.end());
    h->successors.insert(h->successors.begin() + std::min<long>(pos, h->successors.size()),
                         Successor{rec.rtcp.name, rec.rtcp_attribute, "point"});
  } else {
    host.bases.erase(std::remove_if(host.bases.begin(), host.bases.end(),
                                    [&](const Base& b) { return base_names.count(b.name) > 0; }),
                     host.bases.end());
    host.bases.push_back({rec.rtcp.name, rec.rtcp_attribute});
  }
  host.end_effectors.push_back(rec.rtcp);
  return {host, guest};
}

Eigen::Isometry3d free_root(Chain& chain) {
  const std::string where = chain.source.empty() ? chain.name : chain.source;
  if (chain.bases.size() != 1)
    throw Error(where + ": --floating-base frees a robot on one base; this one has " + std::to_string(chain.bases.size()));
  Base& base = chain.bases[0];
  Link* root = chain.find_link(base.name);
  if (!root) throw Error(where + ": the base carries '" + base.name + "', not a link: there is no link to free");
  if (root->joint.type == JointType::Floating) return Eigen::Isometry3d::Identity();
  if (root->joint.type != JointType::Fixed)
    throw Error(where + ": link '" + root->name + "' stands on the base with a " + to_string(root->joint.type) +
                " joint; only a link fixed to its base can be freed");
  const Eigen::Isometry3d pose = base.attribute.transform();
  root->joint.type = JointType::Floating;
  root->joint.axis = Eigen::Vector3d::UnitZ();
  base.attribute = Attribute{};
  return pose;
}

}  // namespace klimt
