// The shooting solver's memory accounting (solver/shooting_solver.h): what
// the budget holds (links, elements, textures, the transfer cache), and the
// cut-off depth of stored links that it leaves room for.
#include <algorithm>

#include "solver/shooting_solver.h"

namespace hrad {

// ---- memory ----------------------------------------------------------------

size_t ShootingSolver::ResidentBytes() const { return links_bytes() + hierarchy_bytes(); }

size_t ShootingSolver::FixedBytes() const {
  return hierarchy_.cluster_bytes() + cluster_state_bytes() + scene_.polygon_material.capacity() * sizeof(uint32_t) +
         scene_.materials.capacity() * sizeof(Material);
}

void ShootingSolver::NoteResident() { resident_peak_ = std::max(resident_peak_, ResidentBytes()); }

size_t ShootingSolver::links_bytes() const {
  const size_t scratch = (scratch_todo_.capacity() + scratch_cost_.capacity()) * sizeof(uint32_t) +
                         scratch_mirrored_.capacity() * sizeof(std::pair<uint32_t, uint32_t>) + scratch_batch_.bytes();
  return links_.bytes() + visit_.capacity() + kept_.capacity() + cost_.capacity() + emitter_seen_.capacity() +
         cache_.bytes() + scratch + scratch_receiver_seen_.capacity();
}

size_t ShootingSolver::hierarchy_bytes() const {
  return hierarchy_.element_bytes() + (element_texture_.capacity() + refs_.capacity()) * sizeof(uint32_t) +
         TextureBudgetBytes();
}

size_t ShootingSolver::LiveBytes() const {
  return links_.live() * kLinkBytes + cache_.bytes() + hierarchy_bytes();
}

size_t ShootingSolver::OnTheFlyReserve() const {
  const size_t measured = transient_links_ * kLinkBytes;
  return std::max(budget_bytes_ / 10, measured + measured / 8);
}

void ShootingSolver::EstimateCutoff() {
  cutoff_ = UINT32_MAX;
  if (budget_bytes_ == 0 || last_demand_.empty()) return;
  // The deepest level whose links, with all the levels above, fit in what
  // the budget leaves after the hierarchy, the cache and the links the
  // last traversal used on the fly (the most alive at once beyond those it
  // stored, with an eighth for the pool's growth step; at least a tenth of
  // the budget), from the demand measured last time.
  const size_t hierarchy = hierarchy_bytes();
  const double fixed = static_cast<double>(cache_.bytes());
  const double room = static_cast<double>(budget_bytes_) - static_cast<double>(OnTheFlyReserve()) -
                      static_cast<double>(hierarchy) - fixed;
  double used = 0.0;
  cutoff_ = 0;
  for (size_t d = 0; d < last_demand_.size(); ++d) {
    used += static_cast<double>(last_demand_[d] * kLinkBytes);
    if (used > room) break;
    cutoff_ = static_cast<uint32_t>(d);
  }
  if (used <= room) cutoff_ = UINT32_MAX;  // everything fits
}

}  // namespace hrad
