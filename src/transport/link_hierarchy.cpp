#include "transport/link_hierarchy.h"

#include "util/check.h"
#include "util/pool_growth.h"

namespace hrad {

uint32_t LinkPool::Allocate(const HierLink& link) {
  if (!free_.empty()) {
    const uint32_t id = free_.back();
    free_.pop_back();
    links_[id] = link;
    free_flag_[id] = 0;
    return id;
  }
  HRAD_CHECK(links_.size() < kNoLink);
  if (links_.size() == links_.capacity()) {
    const size_t cap = GrownCapacity(links_.capacity(), 256);
    links_.reserve(cap);
    free_flag_.reserve(cap);
    free_.reserve(cap);  // in step: every slot may be freed
  }
  links_.push_back(link);
  free_flag_.push_back(0);
  return static_cast<uint32_t>(links_.size() - 1);
}

void LinkPool::Free(uint32_t id) {
  HRAD_CHECK(free_flag_[id] == 0);
  free_flag_[id] = 1;
  free_.push_back(id);
}

}  // namespace hrad
