#include "transport/transfer_cache.h"

#include <algorithm>
#include <bit>
#include <cmath>

namespace hrad {

TransferCache::TransferCache(size_t slots) {
  if (slots == 0) return;
  size_t n = 1;
  while (n * 2 <= slots) n *= 2;
  slots_.resize(n);
  mask_ = n - 1;
}

uint64_t TransferCache::Key(uint64_t r, uint64_t e) {
  // splitmix64 of an ordered combination; 0 is kept for empty slots.
  uint64_t z = r * 0x9E3779B97F4A7C15ull + (e ^ (e >> 29)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  z &= kHashMask;
  return z == 0 ? 1 : z;
}

std::optional<CachedTransfer> TransferCache::Find(uint64_t receiver_key, uint64_t emitter_key) const {
  if (slots_.empty()) return std::nullopt;
  const uint64_t k = Key(receiver_key, emitter_key);
  const Slot& s = slots_[k & mask_];
  if ((s.key() & kHashMask) != k) return std::nullopt;
  ++hits_;
  const uint64_t cost_class = s.key() >> kClassShift;
  return CachedTransfer{std::abs(s.unoccluded), std::abs(s.visibility), std::signbit(s.visibility),
                        std::signbit(s.unoccluded), s.receiver_seen, s.emitter_seen,
                        cost_class == 0 ? 0 : uint64_t{1} << (cost_class - 1)};
}

void TransferCache::Store(uint64_t receiver_key, uint64_t emitter_key, const CachedTransfer& t, uint64_t cost) {
  if (slots_.empty()) return;
  const uint64_t k = Key(receiver_key, emitter_key);
  const uint64_t cost_class = std::min<uint64_t>(std::bit_width(cost), 15);
  Slot& s = slots_[k & mask_];
  if (s.key() != 0 && (s.key() & kHashMask) != k && (s.key() >> kClassShift) > cost_class) return;  // keep the dearer
  s.set_key(k | cost_class << kClassShift);
  s.unoccluded = t.overlap_measured ? -t.unoccluded : t.unoccluded;
  s.visibility = t.must_refine ? -t.visibility : t.visibility;
  s.receiver_seen = t.receiver_seen, s.emitter_seen = t.emitter_seen;
}

}  // namespace hrad
