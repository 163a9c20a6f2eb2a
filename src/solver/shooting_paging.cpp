// The shooting solver's side of what goes out of core: link branches
// (solver/transfer_pages.h: reading the transfers of a refined link's
// children back from its page, and writing the ones it had to evaluate)
// and radiosity texture chunks (solver/texture_pager.h: attaching the
// pager, and bringing every chunk back at the end).
#include <algorithm>

#include "solver/shooting_solver.h"

namespace hrad {

namespace {

// Calls fn(begin, end) for each run of consecutive todo links with the same
// parent (Expand appends a parent's children together).
template <typename Fn>
void ForEachParent(const std::vector<uint32_t>& todo_parent,
                   const std::vector<std::pair<uint64_t, uint64_t>>& fresh_parent, Fn fn) {
  size_t begin = 0;
  while (begin < todo_parent.size()) {
    const auto parent = fresh_parent[todo_parent[begin]];
    size_t end = begin + 1;
    while (end < todo_parent.size() && fresh_parent[todo_parent[end]] == parent) ++end;
    fn(begin, end, parent);
    begin = end;
  }
}

}  // namespace

void ShootingSolver::ReadPagedTransfers(const std::vector<uint32_t>& todo, const std::vector<uint32_t>& todo_parent,
                                        std::vector<uint32_t>& cost, std::vector<uint8_t>& found) {
  ForEachParent(todo_parent, fresh_parent_, [&](size_t begin, size_t end, std::pair<uint64_t, uint64_t> parent) {
    if (!pages_->Find(parent.first, parent.second, scratch_page_)) return;
    uint64_t read = 0;
    for (size_t i = begin; i < end; ++i) {
      HierLink& l = links_[todo[i]];
      const uint64_t kr = NodeKey(l.receiver), ke = NodeKey(l.emitter);
      auto it = std::find_if(scratch_page_.begin(), scratch_page_.end(), [&](const PagedTransfer& t) {
        return t.receiver_key == kr && t.emitter_key == ke;
      });
      if (it == scratch_page_.end()) continue;
      l.unoccluded = it->unoccluded;
      l.visibility = it->visibility;
      l.set_must_refine(it->must_refine != 0);
      cost[i] = it->cost;
      found[i] = 1;
      ++read;
    }
    pages_->NoteTransfersRead(read);
  });
}

void ShootingSolver::WritePagedTransfers(const std::vector<uint32_t>& todo, const std::vector<uint32_t>& todo_parent,
                                         const std::vector<uint32_t>& cost, const std::vector<uint8_t>& found) {
  ForEachParent(todo_parent, fresh_parent_, [&](size_t begin, size_t end, std::pair<uint64_t, uint64_t> parent) {
    uint64_t evaluated = 0;
    for (size_t i = begin; i < end; ++i)
      if (!found[i]) evaluated += cost[i];
    if (evaluated < TransferPages::kMinCost) return;  // cheaper to evaluate again than to read back
    scratch_page_.clear();
    for (size_t i = begin; i < end; ++i) {
      const HierLink& l = links_[todo[i]];
      scratch_page_.push_back({NodeKey(l.receiver), NodeKey(l.emitter), l.unoccluded, l.visibility, cost[i],
                               static_cast<uint8_t>(l.must_refine() ? 1 : 0)});
    }
    pages_->Write(parent.first, parent.second, scratch_page_);
  });
}

// ---- radiosity textures out of core (texture_pager.h) -------------------------

void ShootingSolver::PageTextures(storage::PagedStore& store, uint64_t cap_bytes, uint64_t mapped_limit_bytes,
                                  EvictionPolicy policy, double shot_cache_share) {
  texture_pager_ =
      std::make_unique<TexturePager>(textures_, store, cap_bytes, mapped_limit_bytes, policy, shot_cache_share);
}

Status ShootingSolver::FinishSolve(Textures textures) {
  links_ = LinkPool();
  visit_ = {}, kept_ = {}, cost_ = {};
  cache_ = TransferCache(0);
  if (!texture_pager_) return Status::Ok();
  if (textures == Textures::kKeepPaged) {
    texture_pager_.reset();
    return Status::Ok();
  }
  try {
    textures_.LoadAll();
  } catch (const TextureBackingError& e) {
    return Status::IoError(e.what());
  }
  texture_pager_.reset();
  return Status::Ok();
}

}  // namespace hrad
