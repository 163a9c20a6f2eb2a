// BlockArray<T>: an append-only array of trivially copyable T in fixed-size
// blocks that are mapped (mmap) and unmapped one by one, for a reader that
// does not know how many elements it will produce.
//
// Why: a std::vector grown by push_back holds up to twice its size, and three
// times during a reallocation; making it exact afterwards (shrink_to_fit)
// copies it once more. MoveTo() instead fills an exactly sized vector and
// unmaps each block as soon as it is copied, so the peak is the final array
// plus one block. Blocks come straight from mmap, never from malloc's heap,
// so an unmapped block leaves the resident set at once.
//
// push_back aborts (std::bad_alloc) if a block cannot be mapped, as a vector
// would. operator[] REQUIRES i < size().
#pragma once

#include <sys/mman.h>

#include <algorithm>
#include <cstddef>
#include <cstring>
#include <new>
#include <type_traits>
#include <vector>

namespace hrad {

template <typename T>
class BlockArray {
  static_assert(std::is_trivially_copyable_v<T>);

 public:
  static constexpr size_t kBlockBytes = size_t{1} << 20;
  static constexpr size_t kPerBlock = kBlockBytes / sizeof(T);

  BlockArray() = default;
  ~BlockArray() { Clear(); }
  BlockArray(const BlockArray&) = delete;
  BlockArray& operator=(const BlockArray&) = delete;

  size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  const T& operator[](size_t i) const { return blocks_[i / kPerBlock][i % kPerBlock]; }

  void push_back(const T& v) {
    if (size_ == blocks_.size() * kPerBlock) {
      void* p = mmap(nullptr, kBlockBytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
      if (p == MAP_FAILED) throw std::bad_alloc();
      blocks_.push_back(static_cast<T*>(p));
    }
    blocks_[size_ / kPerBlock][size_ % kPerBlock] = v;
    ++size_;
  }

  // Appends every element to `out` (reserved to exactly its old size plus
  // size()) and leaves this array empty, unmapping blocks as it goes.
  void MoveTo(std::vector<T>& out) {
    out.reserve(out.size() + size_);
    for (size_t b = 0; b < blocks_.size(); ++b) {
      const size_t n = std::min(kPerBlock, size_ - b * kPerBlock);
      out.insert(out.end(), blocks_[b], blocks_[b] + n);
      munmap(blocks_[b], kBlockBytes);
      blocks_[b] = nullptr;
    }
    blocks_.clear();
    size_ = 0;
  }

  void Clear() {
    for (T* b : blocks_)
      if (b) munmap(b, kBlockBytes);
    blocks_.clear();
    size_ = 0;
  }

 private:
  std::vector<T*> blocks_;
  size_t size_ = 0;
};

}  // namespace hrad
