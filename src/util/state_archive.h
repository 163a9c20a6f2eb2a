// A solver's state as a byte stream, for checkpoints (hrad solve --store):
// one function template per class lists its members once, and the same
// list writes them (StateWriter) and reads them back (StateReader), so that
// saving and loading cannot drift apart:
//
//   template <class Archive> void Hierarchy::Archive(Archive& ar) {
//     ar.Tag(kTag); ar.Vector(elements_); ar(some_scalar_); ...
//   }
//
// Vectors keep their capacity as well as their contents: the budgeted
// solver's decisions read capacities (what the pools hold is what the
// budget counts), so a resumed solve must see the very capacities the
// interrupted one had to take the same decisions.
//
// The stream is the build's own memory layout (trivially copyable records
// copied as they are, little-endian on every platform hrad builds for):
// it is meant to be read by the build that wrote it, and a checkpoint
// records a layout fingerprint (LayoutFingerprint()) beside it. Integrity
// (checksums) is the store's job; the reader still checks every size
// against the bytes left before it allocates, so a damaged or hostile
// stream gives Status::Corrupt, never a huge allocation.
#pragma once

#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

#include "hrad/status.h"
#include "util/block_vector.h"

namespace hrad {

// Where a StateWriter's bytes go (a checkpoint's pages).
class ByteSink {
 public:
  virtual ~ByteSink() = default;
  virtual Status Append(std::span<const uint8_t> bytes) = 0;
};

// Where a StateReader's bytes come from: exactly out.size() bytes or an error.
class ByteSource {
 public:
  virtual ~ByteSource() = default;
  virtual Status Read(std::span<uint8_t> out) = 0;
  virtual uint64_t remaining() const = 0;
};

// A ByteSink and ByteSource over memory (tests, and small streams).
class MemoryBytes final : public ByteSink, public ByteSource {
 public:
  MemoryBytes() = default;
  explicit MemoryBytes(std::vector<uint8_t> bytes) : bytes_(std::move(bytes)) {}
  Status Append(std::span<const uint8_t> bytes) override {
    bytes_.insert(bytes_.end(), bytes.begin(), bytes.end());
    return Status::Ok();
  }
  Status Read(std::span<uint8_t> out) override {
    if (out.size() > remaining()) return Status::Corrupt("state stream: ends early");
    if (!out.empty()) std::memcpy(out.data(), bytes_.data() + read_, out.size());
    read_ += out.size();
    return Status::Ok();
  }
  uint64_t remaining() const override { return bytes_.size() - read_; }
  const std::vector<uint8_t>& bytes() const { return bytes_; }

 private:
  std::vector<uint8_t> bytes_;
  size_t read_ = 0;
};

class StateWriter {
 public:
  static constexpr bool kLoading = false;
  explicit StateWriter(ByteSink& sink) : sink_(sink) { buffer_.reserve(kBufferBytes); }
  StateWriter(const StateWriter&) = delete;
  StateWriter& operator=(const StateWriter&) = delete;

  // A trivially copyable value.
  template <typename T>
  void operator()(const T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    Put(&value, sizeof(T));
  }
  // A section marker: a reader that meets another tag stops with Corrupt.
  void Tag(uint32_t tag) { (*this)(tag); }
  template <typename T>
  void Vector(const std::vector<T>& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    (*this)(static_cast<uint64_t>(v.size()));
    (*this)(static_cast<uint64_t>(v.capacity()));
    Put(v.data(), v.size() * sizeof(T));
  }
  // The same bytes as a std::vector of the same elements and capacity.
  template <typename T>
  void Vector(const BlockVector<T>& v) {
    (*this)(static_cast<uint64_t>(v.size()));
    (*this)(static_cast<uint64_t>(v.capacity()));
    v.ForEachRun([&](const T* data, size_t n) { Put(data, n * sizeof(T)); });
  }
  // Only a vector's capacity (scratch whose contents do not outlive a call).
  template <typename T>
  void Capacity(const std::vector<T>& v) {
    (*this)(static_cast<uint64_t>(v.capacity()));
  }
  // Sends what is buffered; returns the first error of the sink.
  Status Flush();
  const Status& status() const { return status_; }
  uint64_t bytes_written() const { return written_; }

 private:
  static constexpr size_t kBufferBytes = 1 << 16;
  void Put(const void* data, size_t n);

  ByteSink& sink_;
  std::vector<uint8_t> buffer_;
  Status status_;
  uint64_t written_ = 0;
};

class StateReader {
 public:
  static constexpr bool kLoading = true;
  // capacity_limit_bytes: the most a vector's recorded capacity may ask
  // for (a guard against damaged streams; capacities are not checked by
  // the bytes present since scratch holds none).
  StateReader(ByteSource& source, uint64_t capacity_limit_bytes)
      : source_(source), capacity_limit_(capacity_limit_bytes) {}
  StateReader(const StateReader&) = delete;
  StateReader& operator=(const StateReader&) = delete;

  template <typename T>
  void operator()(T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    Get(&value, sizeof(T));
  }
  void Tag(uint32_t tag);
  template <typename T>
  void Vector(std::vector<T>& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    uint64_t size = 0, capacity = 0;
    if (!VectorShape(sizeof(T), size, capacity)) return;
    std::vector<T> fresh;
    fresh.reserve(capacity);
    fresh.resize(size);
    Get(fresh.data(), size * sizeof(T));
    v = std::move(fresh);
  }
  template <typename T>
  void Vector(BlockVector<T>& v) {
    uint64_t size = 0, capacity = 0;
    if (!VectorShape(sizeof(T), size, capacity)) return;
    BlockVector<T> fresh;
    fresh.reserve(capacity);
    fresh.resize(size);
    fresh.ForEachRun([&](T* data, size_t n) { Get(data, n * sizeof(T)); });
    v = std::move(fresh);
  }
  template <typename T>
  void Capacity(std::vector<T>& v) {
    uint64_t capacity = 0;
    (*this)(capacity);
    if (!status_.ok()) return;
    if (capacity > capacity_limit_ / sizeof(T)) {
      Fail("a scratch capacity exceeds the limit");
      return;
    }
    std::vector<T> fresh;
    fresh.reserve(capacity);
    v = std::move(fresh);
  }
  // Records a failure found by the caller (an invariant of what was read).
  void Fail(const std::string& why);
  const Status& status() const { return status_; }

 private:
  void Get(void* data, size_t n);
  // Reads a vector's size and capacity; false (and the failure recorded)
  // where they do not fit the stream or the capacity limit.
  bool VectorShape(size_t element_bytes, uint64_t& size, uint64_t& capacity);

  ByteSource& source_;
  uint64_t capacity_limit_;
  Status status_;
};

// Writes everything `object.Archive()` lists to `sink`.
template <class T>
Status WriteState(T& object, ByteSink& sink) {
  StateWriter w(sink);
  object.Archive(w);
  return w.Flush();
}

// Reads everything `object.Archive()` lists from `source`, which must hold
// exactly that (`what` names the object in the error). Capacities may ask
// for at most 4 x the stream plus 256 MiB (they are near sizes but for
// scratch).
template <class T>
Status ReadState(T& object, ByteSource& source, const std::string& what) {
  StateReader r(source, 4 * source.remaining() + (uint64_t{256} << 20));
  object.Archive(r);
  HRAD_RETURN_IF_ERROR(r.status());
  if (source.remaining() != 0) return Status::Corrupt("solver state: bytes left after the " + what);
  return Status::Ok();
}

// A fingerprint of the record layouts a checkpoint copies as they are: a
// build whose records differ refuses the stream instead of misreading it.
uint64_t LayoutFingerprint(std::span<const uint64_t> sizes);

}  // namespace hrad
