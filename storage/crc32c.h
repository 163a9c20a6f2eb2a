// CRC32C (Castagnoli, polynomial 0x1EDC6F41, reflected 0x82F63B78), the
// checksum of iSCSI, ext4 and leveldb. Table driven, slicing-by-8.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace hrad::storage::crc32c {

// The CRC32C of `data` appended to a stream whose CRC32C is `crc` (0 for an
// empty stream): Extend(Extend(0, a), b) == Value(a + b).
uint32_t Extend(uint32_t crc, std::span<const uint8_t> data);

inline uint32_t Value(std::span<const uint8_t> data) { return Extend(0, data); }

}  // namespace hrad::storage::crc32c
