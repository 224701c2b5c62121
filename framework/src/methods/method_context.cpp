#include "spinvar/methods/method_context.hpp"

#include <algorithm>

namespace spinvar {

Eigen::Index NominalPath::column(std::size_t param) const {
  const auto it = std::lower_bound(variables.begin(), variables.end(), param);
  return static_cast<Eigen::Index>(it - variables.begin());
}

Status nominal_mode_status(const NominalPath& path, std::size_t i, std::size_t mode) {
  const Equilibrium& e = path.equilibria[i];
  const ModalResult& m = path.modal[i];
  if (e.status != Status::ok) return e.status;
  if (m.status != Status::ok) return m.status;
  if (mode >= m.modes.size()) return Status::failed;
  return m.modes[mode].status;
}

}  // namespace spinvar
