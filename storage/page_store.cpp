#include "storage/page_store.h"

namespace hrad::storage {

const char* PageKindName(PageKind kind) {
  switch (kind) {
    case PageKind::kMeta: return "meta";
    case PageKind::kCheckpoint: return "checkpoint";
    case PageKind::kElementSubtree: return "element_subtree";
    case PageKind::kLinkBranch: return "link_branch";
    case PageKind::kChunk: return "chunk";
  }
  return "unknown";
}

std::string StoreLabel(const PageStore& store) {
  std::string name = store.name();
  // A store in a folder is named by its path; anything else names itself.
  if (name.find('/') == std::string::npos && name.ends_with("store")) return name;
  return "store " + name;
}

std::string PageLabel(PageKind kind, uint32_t id) {
  return std::string(PageKindName(kind)) + " page " + std::to_string(id);
}

}  // namespace hrad::storage
