#include "clothmix/synth/decompose.hpp"

#include <string>

#include "clothmix/core/error.hpp"
#include "synth/detail.hpp"

namespace clothmix::synth {

namespace {

std::string motion_label(const mesh::Motion& motion, std::size_t index) {
  if (!motion.name.empty()) return "motion '" + motion.name + "'";
  return "motion " + std::to_string(index);
}

}  // namespace

std::string to_string(Domain domain) {
  return domain == Domain::Velocity ? "velocity" : "position";
}

Domain parse_domain(const std::string& text) {
  if (text == "velocity") return Domain::Velocity;
  if (text == "position") return Domain::Position;
  throw UsageError("unknown domain '" + text + "' (expected velocity or position)");
}

ColumnRef Decomposition::column_ref(Index column) const {
  for (std::size_t k = 0; k < spans.size(); ++k) {
    if (column >= spans[k].offset && column < spans[k].offset + spans[k].frames)
      return {static_cast<int>(k), column - spans[k].offset};
  }
  throw UsageError("column " + std::to_string(column) + " is outside the decomposition (" +
                   std::to_string(column_count()) + " columns)");
}

int Decomposition::find_motion(const std::string& name) const {
  for (std::size_t k = 0; k < motions.size(); ++k)
    if (motions[k].name == name) return static_cast<int>(k);
  return -1;
}

void check_compatible(const std::vector<mesh::Motion>& motions) {
  if (motions.empty()) throw UsageError("no motions to decompose (expected at least one motion)");
  const mesh::Motion& first = motions.front();
  for (std::size_t k = 0; k < motions.size(); ++k) {
    const mesh::Motion& m = motions[k];
    const std::string label = motion_label(m, k);
    if (m.X.rows() != 3 * m.mesh.vertex_count()) {
      throw InputError({.file = m.name},
                       label + " has " + std::to_string(m.X.rows() / 3) +
                           " animated vertices but its mesh has " +
                           std::to_string(m.mesh.vertex_count()),
                       "as many animated vertices as mesh vertices");
    }
    if (m.X.cols() < 2) {
      throw InputError({.file = m.name}, label + " has " + std::to_string(m.X.cols()) + " frame(s)",
                       "at least 2 frames");
    }
    if (k == 0) continue;
    if (m.X.rows() != first.X.rows()) {
      throw InputError({.file = m.name},
                       label + " has " + std::to_string(m.X.rows() / 3) + " vertices but " +
                           motion_label(first, 0) + " has " + std::to_string(first.X.rows() / 3),
                       "motions of one mesh (same vertex count and order)");
    }
    if (m.mesh.F.cols() != first.mesh.F.cols() || m.mesh.F != first.mesh.F) {
      throw InputError({.file = m.name},
                       label + " has different faces from " + motion_label(first, 0) + " (" +
                           std::to_string(m.mesh.F.cols()) + " vs " +
                           std::to_string(first.mesh.F.cols()) + " triangles)",
                       "motions of one mesh (same triangles)");
    }
  }
}

Frames domain_data(const mesh::Motion& motion, Domain domain) {
  if (domain == Domain::Position) return motion.X;
  return mesh::to_velocities(motion.X);
}

Eigen::MatrixXd concatenate(const std::vector<mesh::Motion>& motions, Domain domain) {
  Index total = 0;
  for (const auto& m : motions) total += m.X.cols();
  const Index rows = motions.empty() ? 0 : motions.front().X.rows();
  Eigen::MatrixXd x(rows, total);
  Index offset = 0;
  for (const auto& m : motions) {
    x.middleCols(offset, m.X.cols()) = domain_data(m, domain);
    offset += m.X.cols();
  }
  return x;
}

Decomposition make_decomposition(std::vector<mesh::Motion> motions, Domain domain,
                                 ica::IcaModel model) {
  check_compatible(motions);
  Eigen::MatrixXd data = concatenate(motions, domain);
  return detail::assemble(std::move(motions), domain, std::move(data), std::move(model));
}

Decomposition detail::assemble(std::vector<mesh::Motion> motions, Domain domain,
                               Eigen::MatrixXd data, ica::IcaModel model) {
  Decomposition d;
  d.domain = domain;
  d.data = std::move(data);
  Index offset = 0;
  for (const auto& m : motions) {
    d.spans.push_back({offset, m.X.cols()});
    offset += m.X.cols();
  }
  const Index m = d.data.rows();
  const Index n = d.data.cols();
  const Index a = model.sources.rows();
  if (model.sources.cols() != n) {
    throw UsageError("model has sources of " + std::to_string(model.sources.cols()) +
                     " frames but the motions have " + std::to_string(n) + " in all");
  }
  if (a < 1) throw UsageError("model has no components (expected at least one)");
  if (model.mixing.rows() != m || model.mixing.cols() != a) {
    throw UsageError("model mixing is " + std::to_string(model.mixing.rows()) + " × " +
                     std::to_string(model.mixing.cols()) + " (expected " + std::to_string(m) +
                     " × " + std::to_string(a) + ")");
  }
  if (model.mean.size() != m) {
    throw UsageError("model mean has " + std::to_string(model.mean.size()) + " entries (expected " +
                     std::to_string(m) + ")");
  }
  if (model.unmixing.size() != 0 && (model.unmixing.rows() != a || model.unmixing.cols() != m)) {
    throw UsageError("model unmixing is " + std::to_string(model.unmixing.rows()) + " × " +
                     std::to_string(model.unmixing.cols()) + " (expected " + std::to_string(a) +
                     " × " + std::to_string(m) + ")");
  }
  d.motions = std::move(motions);
  d.model = std::move(model);
  return d;
}

}  // namespace clothmix::synth
