#include "storage/memory_page_store.h"

#include <array>
#include <map>

namespace hrad::storage {
namespace {

size_t Slot(PageKind kind) { return static_cast<size_t>(kind) - 1; }
bool Valid(PageKind kind) { return kind >= PageKind::kMeta && kind <= PageKind::kChunk; }

// Committed pages per kind, plus the open transaction's changes as an overlay
// (nullopt: erased), merged on read. Commit applies the overlay; Abort drops it.
class MemoryPageStore final : public PageStore {
 public:
  Status BeginWrite(uint64_t /*expected_bytes*/) override {
    if (in_txn_) return Status::Internal("memory store: BeginWrite with a write transaction open");
    in_txn_ = true;
    return Status::Ok();
  }

  Status Put(PageKind kind, uint32_t id, std::span<const uint8_t> bytes) override {
    HRAD_RETURN_IF_ERROR(CheckWrite(kind, "Put"));
    pending_[Slot(kind)][id] = std::vector<uint8_t>(bytes.begin(), bytes.end());
    return Status::Ok();
  }

  Status Erase(PageKind kind, uint32_t id) override {
    HRAD_RETURN_IF_ERROR(CheckWrite(kind, "Erase"));
    pending_[Slot(kind)][id] = std::nullopt;
    return Status::Ok();
  }

  Status Commit() override {
    if (!in_txn_) return Status::Internal("memory store: Commit outside a write transaction");
    for (size_t k = 0; k < pending_.size(); ++k) {
      for (auto& [id, value] : pending_[k]) {
        if (value) {
          auto& slot = committed_[k][id];
          bytes_used_ -= slot.size();
          bytes_used_ += value->size();
          slot = std::move(*value);
        } else if (auto it = committed_[k].find(id); it != committed_[k].end()) {
          bytes_used_ -= it->second.size();
          committed_[k].erase(it);
        }
      }
    }
    Abort();
    return Status::Ok();
  }

  void Abort() override {
    for (auto& p : pending_) p.clear();
    in_txn_ = false;
  }

  Expected<std::optional<std::vector<uint8_t>>> Get(PageKind kind, uint32_t id) const override {
    if (!Valid(kind)) return Status::InvalidInput("memory store: no page kind " + std::to_string(int{static_cast<uint8_t>(kind)}));
    const auto& pending = pending_[Slot(kind)];
    if (auto it = pending.find(id); it != pending.end()) {
      if (!it->second) return std::optional<std::vector<uint8_t>>();
      return std::optional<std::vector<uint8_t>>(*it->second);
    }
    const auto& committed = committed_[Slot(kind)];
    if (auto it = committed.find(id); it != committed.end()) return std::optional<std::vector<uint8_t>>(it->second);
    return std::optional<std::vector<uint8_t>>();
  }

  Status ForEach(PageKind kind,
                 const std::function<Status(uint32_t id, std::span<const uint8_t> bytes)>& fn) const override {
    if (!Valid(kind)) return Status::InvalidInput("memory store: no page kind " + std::to_string(int{static_cast<uint8_t>(kind)}));
    const auto& committed = committed_[Slot(kind)];
    const auto& pending = pending_[Slot(kind)];
    auto c = committed.begin();
    auto p = pending.begin();
    // A merge of two sorted maps; the overlay wins on equal ids.
    while (c != committed.end() || p != pending.end()) {
      if (p == pending.end() || (c != committed.end() && c->first < p->first)) {
        HRAD_RETURN_IF_ERROR(fn(c->first, c->second));
        ++c;
        continue;
      }
      if (c != committed.end() && c->first == p->first) ++c;
      if (p->second) HRAD_RETURN_IF_ERROR(fn(p->first, *p->second));
      ++p;
    }
    return Status::Ok();
  }

  Expected<uint64_t> PageCount(PageKind kind) const override {
    if (!Valid(kind)) return Status::InvalidInput("memory store: no page kind " + std::to_string(int{static_cast<uint8_t>(kind)}));
    const auto& committed = committed_[Slot(kind)];
    uint64_t n = committed.size();
    for (const auto& [id, value] : pending_[Slot(kind)]) {
      const bool present = committed.count(id) != 0;
      if (value && !present) ++n;
      if (!value && present) --n;
    }
    return n;
  }

  uint64_t bytes_used() const override { return bytes_used_; }
  std::string name() const override { return "memory store"; }

 private:
  Status CheckWrite(PageKind kind, const char* what) {
    if (!in_txn_) return Status::Internal(std::string("memory store: ") + what + " outside a write transaction");
    if (!Valid(kind)) {
      Abort();
      return Status::InvalidInput("memory store: no page kind " + std::to_string(int{static_cast<uint8_t>(kind)}));
    }
    return Status::Ok();
  }

  std::array<std::map<uint32_t, std::vector<uint8_t>>, 5> committed_;
  std::array<std::map<uint32_t, std::optional<std::vector<uint8_t>>>, 5> pending_;
  uint64_t bytes_used_ = 0;
  bool in_txn_ = false;
};

}  // namespace

std::unique_ptr<PageStore> NewMemoryPageStore() { return std::make_unique<MemoryPageStore>(); }

}  // namespace hrad::storage
