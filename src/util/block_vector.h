// BlockVector<T>: a growable, random-access array of trivially copyable T
// kept in fixed-size blocks that are mapped (mmap) one by one, for the
// solvers' pools that a memory budget holds.
//
// Why not std::vector: a vector that grows reallocates, and while it copies
// it holds the old array and the new one, a spike of the pool's whole size
// in the peak RSS (at XXL the link pool alone is about 700 MB); the old
// array, once freed, is left in malloc's heap as a hole that later, smaller
// allocations fragment. A BlockVector never moves an element: growing maps
// more blocks, shrinking unmaps them, and an unmapped block leaves the
// resident set at once. Untouched pages of a mapped block cost nothing.
//
// Capacity is the vector's own number, as std::vector would have it
// (reserve(n) gives at least n; a push_back or resize past it grows as
// libstdc++'s vector does: size + max(size, added)), so that a budget that
// counts capacity() * sizeof(T) counts the same bytes, and a checkpoint
// that records the capacity restores the same accounting. The mapped bytes
// are capacity rounded up to a whole block (at most kBlockBytes more).
//
// scene/block_array.h is the loader's append-only cousin: it maps one block
// at a time, exactly, for an address-space cap (prlimit --as), where this one
// maps what its vector-like capacity asks for.
//
// Indexing costs one more load than a vector (the block's address).
// REQUIRES i < size() for operator[]; growing aborts (std::bad_alloc) if a
// block cannot be mapped, as a vector would.
#pragma once

#include <sys/mman.h>

#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstring>
#include <initializer_list>
#include <new>
#include <type_traits>
#include <utility>
#include <vector>

namespace hrad {

template <typename T>
class BlockVector {
  static_assert(std::is_trivially_copyable_v<T>);

 public:
  // Elements a block: the largest power of two whose bytes fit 64 KiB.
  static constexpr size_t kPerBlock = std::bit_floor(size_t{65536} / sizeof(T));
  static constexpr size_t kShift = std::countr_zero(kPerBlock);
  static constexpr size_t kBlockBytes = kPerBlock * sizeof(T);

  BlockVector() = default;
  ~BlockVector() { Unmap(0); }
  BlockVector(const BlockVector& other) { *this = other; }
  BlockVector& operator=(const BlockVector& other) {
    if (this == &other) return *this;
    clear();
    reserve(other.capacity_);
    size_ = other.size_;
    for (size_t b = 0; b * kPerBlock < size_; ++b)
      std::memcpy(blocks_[b], other.blocks_[b], std::min(kPerBlock, size_ - b * kPerBlock) * sizeof(T));
    return *this;
  }
  BlockVector(BlockVector&& other) noexcept { swap(other); }
  BlockVector& operator=(BlockVector&& other) noexcept {
    BlockVector gone;  // takes this one's blocks away when it goes
    gone.swap(other);
    swap(gone);
    return *this;
  }
  // From an initializer list, as a vector (tests and small callers).
  BlockVector(std::initializer_list<T> values) {
    reserve(values.size());
    for (const T& v : values) push_back(v);
  }

  size_t size() const { return size_; }
  size_t capacity() const { return capacity_; }
  bool empty() const { return size_ == 0; }

  T& operator[](size_t i) { return blocks_[i >> kShift][i & (kPerBlock - 1)]; }
  const T& operator[](size_t i) const { return blocks_[i >> kShift][i & (kPerBlock - 1)]; }
  T& back() { return (*this)[size_ - 1]; }
  const T& back() const { return (*this)[size_ - 1]; }

  void push_back(const T& v) {
    if (size_ == capacity_) Grow(1);
    (*this)[size_] = v;
    ++size_;
  }
  void pop_back() { --size_; }

  // Capacity at least n (exactly n if it was below), as vector::reserve.
  void reserve(size_t n) {
    if (n <= capacity_) return;
    const size_t blocks = (n + kPerBlock - 1) >> kShift;
    blocks_.reserve(blocks);
    while (blocks_.size() < blocks) {
      void* p = mmap(nullptr, kBlockBytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
      if (p == MAP_FAILED) throw std::bad_alloc();
      blocks_.push_back(static_cast<T*>(p));
    }
    capacity_ = n;
  }
  void resize(size_t n, const T& value = T{}) {
    if (n > capacity_) Grow(n - size_);
    for (size_t i = size_; i < n; ++i) (*this)[i] = value;
    size_ = n;
  }
  void assign(size_t n, const T& value) {
    size_ = 0;
    resize(n, value);
  }
  // Size 0; the capacity stays (as vector::clear).
  void clear() { size_ = 0; }
  // Capacity down to the size; the blocks past it are unmapped.
  void shrink_to_fit() {
    Unmap((size_ + kPerBlock - 1) >> kShift);
    capacity_ = size_;
  }
  void swap(BlockVector& other) noexcept {
    blocks_.swap(other.blocks_);
    std::swap(size_, other.size_);
    std::swap(capacity_, other.capacity_);
  }

  // Appends every element to `out` (reserved to exactly its old size plus
  // size()) and leaves this one empty, unmapping each block once it is
  // copied: the peak is `out` and one block, not both arrays whole.
  void MoveTo(std::vector<T>& out) {
    out.reserve(out.size() + size_);
    for (size_t b = 0; b < blocks_.size(); ++b) {
      if (b * kPerBlock < size_)
        out.insert(out.end(), blocks_[b], blocks_[b] + std::min(kPerBlock, size_ - b * kPerBlock));
      munmap(blocks_[b], kBlockBytes);
    }
    blocks_.clear();
    size_ = capacity_ = 0;
  }

  // Calls f(T* data, size_t count) for consecutive runs of the elements
  // [0, size()), in order: bulk reads and writes (checkpoints).
  template <typename F>
  void ForEachRun(F&& f) {
    for (size_t b = 0; b * kPerBlock < size_; ++b) f(blocks_[b], std::min(kPerBlock, size_ - b * kPerBlock));
  }
  template <typename F>
  void ForEachRun(F&& f) const {
    for (size_t b = 0; b * kPerBlock < size_; ++b)
      f(static_cast<const T*>(blocks_[b]), std::min(kPerBlock, size_ - b * kPerBlock));
  }

 private:
  // libstdc++'s vector growth for `added` more elements past a full vector.
  void Grow(size_t added) { reserve(size_ + std::max(size_, added)); }
  // Unmaps the blocks from index `keep` on, each run of adjacent ones in
  // one call: the kernel tends to place successive mappings side by side,
  // and every munmap is a TLB shootdown on each core the process runs on
  // (the standard solver's Refine freed its new links' blocks one by one:
  // 22 K munmaps, 0.8 s of SH's solve, `strace -c`, 2026-12-24).
  void Unmap(size_t keep) {
    if (keep >= blocks_.size()) return;
    std::vector<T*> gone(blocks_.begin() + static_cast<std::ptrdiff_t>(keep), blocks_.end());
    std::sort(gone.begin(), gone.end());
    size_t run = 0;  // first block of the current run in `gone`
    for (size_t i = 1; i <= gone.size(); ++i) {
      const bool adjacent = i < gone.size() && reinterpret_cast<std::byte*>(gone[i]) ==
                                                   reinterpret_cast<std::byte*>(gone[i - 1]) + kBlockBytes;
      if (adjacent) continue;
      munmap(gone[run], (i - run) * kBlockBytes);
      run = i;
    }
    blocks_.resize(keep);
  }

  std::vector<T*> blocks_;
  size_t size_ = 0;
  size_t capacity_ = 0;
};

}  // namespace hrad
