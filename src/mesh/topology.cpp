#include "clothmix/mesh/topology.hpp"

#include <algorithm>
#include <string>
#include <unordered_map>

#include "clothmix/core/error.hpp"

namespace clothmix::mesh {

Topology build_topology(const Triangles& F, Index vertex_count) {
  struct Incidence {
    int t[2] = {-1, -1};
    int corner[2] = {-1, -1};  // local index of the edge's first vertex in each triangle
    int count = 0;
  };
  std::unordered_map<std::uint64_t, int> index;
  index.reserve(static_cast<std::size_t>(F.cols()) * 2);
  std::vector<std::pair<int, int>> edge_list;
  std::vector<Incidence> incidence;
  edge_list.reserve(static_cast<std::size_t>(F.cols()) * 2);

  for (Index t = 0; t < F.cols(); ++t) {
    for (int k = 0; k < 3; ++k) {
      const int a = F(k, t);
      const int b = F((k + 1) % 3, t);
      const int lo = std::min(a, b);
      const int hi = std::max(a, b);
      const std::uint64_t key =
          (static_cast<std::uint64_t>(lo) << 32) | static_cast<std::uint32_t>(hi);
      auto [it, inserted] = index.try_emplace(key, static_cast<int>(edge_list.size()));
      if (inserted) {
        edge_list.emplace_back(lo, hi);
        incidence.emplace_back();
      }
      Incidence& inc = incidence[static_cast<std::size_t>(it->second)];
      if (inc.count == 2) {
        throw InputError({},
                         "edge (" + std::to_string(lo) + ", " + std::to_string(hi) +
                             ") is shared by more than two triangles (triangle " +
                             std::to_string(t) + ")",
                         "a manifold mesh");
      }
      inc.t[inc.count] = static_cast<int>(t);
      inc.corner[inc.count] = k;
      ++inc.count;
    }
  }

  Topology topo;
  topo.edges.resize(2, static_cast<Index>(edge_list.size()));
  topo.boundary_vertex.assign(static_cast<std::size_t>(vertex_count), false);
  for (std::size_t e = 0; e < edge_list.size(); ++e) {
    topo.edges(0, static_cast<Index>(e)) = edge_list[e].first;
    topo.edges(1, static_cast<Index>(e)) = edge_list[e].second;
    const Incidence& inc = incidence[e];
    if (inc.count == 1) {
      topo.boundary_edges.push_back(static_cast<int>(e));
      topo.boundary_vertex[static_cast<std::size_t>(edge_list[e].first)] = true;
      topo.boundary_vertex[static_cast<std::size_t>(edge_list[e].second)] = true;
    } else {
      InteriorEdge ie;
      ie.t0 = inc.t[0];
      ie.t1 = inc.t[1];
      const int k0 = inc.corner[0];
      ie.v0 = F(k0, ie.t0);
      ie.v1 = F((k0 + 1) % 3, ie.t0);
      ie.o0 = F((k0 + 2) % 3, ie.t0);
      ie.o1 = F((inc.corner[1] + 2) % 3, ie.t1);
      topo.interior.push_back(ie);
    }
  }
  return topo;
}

}  // namespace clothmix::mesh
