// The shooting solver's side of what goes out of core (link branches are
// read and logged in EvaluateFresh, solver/transfer_pages.h): radiosity
// texture chunks (solver/texture_pager.h: attaching the
// pager, and bringing every chunk back at the end).
#include <algorithm>

#include "solver/shooting_solver.h"

namespace hrad {

// ---- radiosity textures out of core (texture_pager.h) -------------------------

void ShootingSolver::PageTextures(storage::PagedStore& store, uint64_t cap_bytes, uint64_t mapped_limit_bytes,
                                  EvictionPolicy policy, double shot_cache_share) {
  texture_pager_ =
      std::make_unique<TexturePager>(textures_, store, cap_bytes, mapped_limit_bytes, policy, shot_cache_share);
}

Status ShootingSolver::FinishSolve(Textures textures) {
  links_ = LinkPool();
  visit_ = {}, kept_ = {}, cost_ = {}, emitter_seen_ = {};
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
