// zstd levels, a trained dictionary and page sizes on the checkpoint pages of
// a real store (doc/storage.md, "Compression level"). Not Google Benchmark.
//   page_codec_bench STORE [--seconds S] [--slow-mb M] [--dict-kib K]
// Opens STORE read-only, decodes every checkpoint page (PagedStore::GetPage)
// and takes their concatenation in id order as the stream. Then, single
// threaded, each measurement repeats whole passes until >= S seconds (0.5):
//   1. the stream in the store's pages, zstd levels -5 -1 1 2 3 6 9 15 19;
//   2. the stream re-sliced into 64 KiB, 256 KiB, 1 MiB, 4 MiB pages, levels -1 1 3;
//   3. a dictionary of K KiB (112) trained (ZDICT_trainFromBuffer) on 4 KiB
//      slices spread over the stream, for 64 KiB and 1 MiB pages, levels 1 3.
// Levels >= 9 compress an evenly spaced subset of the pages of at most M MB
// (64; 0: all) so that level 19 finishes; the table says how many pages.
// Compression is ZSTD_compress2 with EncodePage's parameters (content size,
// no zstd checksum); "stored" adds the 28-byte page header per page; "LMDB"
// rounds each value (+16 bytes of page header) up to 4 KiB overflow pages.
// Speeds are given by steady_clock and by this thread's CPU time (the machine
// may be shared; repeats until both reach S). "write s/GB" models one
// checkpoint write per GB of raw state: compression at the CPU-time speed
// plus the stored bytes at 1 GB/s (LMDB into the page cache).
#include <zdict.h>
#include <zstd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "storage/crc32c.h"
#include "storage/lmdb_page_store.h"
#include "storage/page_codec.h"
#include "storage/paged_store.h"

namespace {

using Clock = std::chrono::steady_clock;
using Bytes = std::span<const uint8_t>;

double Since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

// This thread's CPU seconds: the machine is shared, so wall-clock speeds
// depend on the other processes' load; CPU time much less.
double ThreadSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_nsec) * 1e-9;
}

// Wall (steady_clock) and CPU seconds since construction.
struct Stopwatch {
  Clock::time_point wall = Clock::now();
  double cpu = ThreadSeconds();
  double Wall() const { return Since(wall); }
  double Cpu() const { return ThreadSeconds() - cpu; }
};

struct Result {
  size_t chunks = 0;  // how many pages were compressed (a subset for slow levels)
  uint64_t raw = 0, frames = 0, stored = 0, lmdb = 0;
  double compress_mbps = 0, decompress_mbps = 0;          // steady_clock
  double compress_cpu_mbps = 0, decompress_cpu_mbps = 0;  // this thread's CPU time
};

uint64_t LmdbBytes(uint64_t value_bytes) { return (value_bytes + 16 + 4095) / 4096 * 4096; }

std::vector<Bytes> Slice(Bytes stream, size_t page_bytes) {
  std::vector<Bytes> out;
  for (size_t at = 0; at < stream.size(); at += page_bytes) {
    out.push_back(stream.subspan(at, std::min(page_bytes, stream.size() - at)));
  }
  return out;
}

// An evenly spaced subset of chunks holding at most max_bytes (0: all).
std::vector<Bytes> Subset(const std::vector<Bytes>& chunks, uint64_t max_bytes) {
  uint64_t total = 0;
  for (Bytes c : chunks) total += c.size();
  if (max_bytes == 0 || total <= max_bytes) return chunks;
  const size_t keep = std::max<size_t>(1, static_cast<size_t>(static_cast<double>(chunks.size()) *
                                                              static_cast<double>(max_bytes) /
                                                              static_cast<double>(total)));
  std::vector<Bytes> out;
  for (size_t i = 0; i < keep; ++i) out.push_back(chunks[i * chunks.size() / keep]);
  return out;
}

struct Ctx {
  ZSTD_CCtx* c = ZSTD_createCCtx();
  ZSTD_DCtx* d = ZSTD_createDCtx();
  ~Ctx() {
    ZSTD_freeCCtx(c);
    ZSTD_freeDCtx(d);
  }
};

size_t Compress(Ctx& ctx, Bytes src, int level, const ZSTD_CDict* cdict, std::vector<uint8_t>& dst) {
  dst.resize(ZSTD_compressBound(src.size()));
  size_t n;
  if (cdict != nullptr) {
    n = ZSTD_compress_usingCDict(ctx.c, dst.data(), dst.size(), src.data(), src.size(), cdict);
  } else {
    // As EncodePage does for every page.
    ZSTD_CCtx_reset(ctx.c, ZSTD_reset_session_and_parameters);
    ZSTD_CCtx_setParameter(ctx.c, ZSTD_c_compressionLevel, level);
    ZSTD_CCtx_setParameter(ctx.c, ZSTD_c_contentSizeFlag, 1);
    ZSTD_CCtx_setParameter(ctx.c, ZSTD_c_checksumFlag, 0);
    n = ZSTD_compress2(ctx.c, dst.data(), dst.size(), src.data(), src.size());
  }
  if (ZSTD_isError(n)) {
    std::fprintf(stderr, "zstd: %s\n", ZSTD_getErrorName(n));
    std::exit(1);
  }
  dst.resize(n);
  return n;
}

Result Measure(Ctx& ctx, const std::vector<Bytes>& chunks, int level, const ZSTD_CDict* cdict,
               const ZSTD_DDict* ddict, double min_seconds) {
  Result r;
  r.chunks = chunks.size();
  std::vector<std::vector<uint8_t>> frames(chunks.size());
  std::vector<uint8_t> scratch;
  // Compression: the first pass keeps the frames.
  int passes = 0;
  const Stopwatch c_watch;
  do {
    for (size_t i = 0; i < chunks.size(); ++i) Compress(ctx, chunks[i], level, cdict, passes == 0 ? frames[i] : scratch);
    ++passes;
  } while (c_watch.Wall() < min_seconds || c_watch.Cpu() < min_seconds);
  const double c_seconds = c_watch.Wall(), c_cpu = c_watch.Cpu();
  for (size_t i = 0; i < chunks.size(); ++i) {
    r.raw += chunks[i].size();
    r.frames += frames[i].size();
    // EncodePage stores raw when zstd does not shrink the page.
    const uint64_t payload = std::min<uint64_t>(frames[i].size(), chunks[i].size());
    r.stored += hrad::storage::kPageHeaderBytes + payload;
    r.lmdb += LmdbBytes(hrad::storage::kPageHeaderBytes + payload);
  }
  r.compress_mbps = static_cast<double>(r.raw) * passes / c_seconds / 1e6;
  r.compress_cpu_mbps = static_cast<double>(r.raw) * passes / c_cpu / 1e6;
  // Decompression, checked against the source on the first pass.
  size_t max_chunk = 0;
  for (Bytes c : chunks) max_chunk = std::max(max_chunk, c.size());
  std::vector<uint8_t> out(max_chunk);
  passes = 0;
  const Stopwatch d_watch;
  do {
    for (size_t i = 0; i < chunks.size(); ++i) {
      const size_t n = ddict != nullptr
                           ? ZSTD_decompress_usingDDict(ctx.d, out.data(), out.size(), frames[i].data(),
                                                        frames[i].size(), ddict)
                           : ZSTD_decompressDCtx(ctx.d, out.data(), out.size(), frames[i].data(), frames[i].size());
      if (ZSTD_isError(n) || n != chunks[i].size() ||
          (passes == 0 && std::memcmp(out.data(), chunks[i].data(), n) != 0)) {
        std::fprintf(stderr, "round trip failed at chunk %zu\n", i);
        std::exit(1);
      }
    }
    ++passes;
  } while (d_watch.Wall() < min_seconds || d_watch.Cpu() < min_seconds);
  const double d_seconds = d_watch.Wall(), d_cpu = d_watch.Cpu();
  r.decompress_mbps = static_cast<double>(r.raw) * passes / d_seconds / 1e6;
  r.decompress_cpu_mbps = static_cast<double>(r.raw) * passes / d_cpu / 1e6;
  return r;
}

std::string SizeName(size_t bytes) {
  return bytes >= (1u << 20) ? std::to_string(bytes >> 20) + " MiB" : std::to_string(bytes >> 10) + " KiB";
}

void PrintHeader(const char* first) {
  std::printf("| %s | pages | raw MB | stored MB | ratio | LMDB MB | compress MB/s wall (CPU) "
              "| decompress MB/s wall (CPU) | write s/GB |\n",
              first);
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
}

void PrintRow(const std::string& first, const Result& r) {
  const double ratio = static_cast<double>(r.raw) / static_cast<double>(r.stored);
  // Per GB of raw state: compress it, then write the stored bytes at 1 GB/s.
  // CPU-time speed: what an unloaded core does.
  const double write_s = 1e3 / r.compress_cpu_mbps + 1.0 / ratio;
  std::printf("| %s | %zu | %.1f | %.1f | %.3f | %.1f | %.0f (%.0f) | %.0f (%.0f) | %.2f |\n", first.c_str(),
              r.chunks, static_cast<double>(r.raw) / 1e6, static_cast<double>(r.stored) / 1e6, ratio,
              static_cast<double>(r.lmdb) / 1e6, r.compress_mbps, r.compress_cpu_mbps, r.decompress_mbps,
              r.decompress_cpu_mbps, write_s);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace hrad::storage;
  using hrad::Status;
  if (argc < 2) {
    std::fprintf(stderr, "usage: page_codec_bench STORE [--seconds S] [--slow-mb M] [--dict-kib K]\n");
    return 2;
  }
  const std::string folder = argv[1];
  double min_seconds = 0.5;
  uint64_t slow_bytes = 64'000'000;
  size_t dict_bytes = 112 << 10;
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--seconds") {
      min_seconds = std::strtod(argv[i + 1], nullptr);
    } else if (a == "--slow-mb") {
      slow_bytes = static_cast<uint64_t>(std::strtod(argv[i + 1], nullptr) * 1e6);
    } else if (a == "--dict-kib") {
      dict_bytes = static_cast<size_t>(std::strtoul(argv[i + 1], nullptr, 10)) << 10;
    } else {
      std::fprintf(stderr, "unknown option %s\n", a.c_str());
      return 2;
    }
  }

  LmdbOptions lmdb;
  lmdb.create = false;
  auto opened = OpenLmdbPageStore(folder, lmdb);
  if (!opened.ok()) {
    std::fprintf(stderr, "%s\n", opened.status().message().c_str());
    return 1;
  }
  PageStore& store = **opened;
  std::vector<uint32_t> ids;
  Status s = store.ForEach(PageKind::kCheckpoint, [&](uint32_t id, Bytes) {
    ids.push_back(id);
    return Status::Ok();
  });
  if (!s.ok()) {
    std::fprintf(stderr, "%s\n", s.message().c_str());
    return 1;
  }
  PagedStore paged(store);
  std::vector<uint8_t> stream;
  std::vector<Bytes> pages;  // the store's pages, as spans of the stream
  std::vector<size_t> page_sizes;
  for (uint32_t id : ids) {
    auto page = paged.GetPage(PageKind::kCheckpoint, id);
    if (!page.ok() || !page->has_value()) {
      std::fprintf(stderr, "%s\n", page.ok() ? "page vanished" : page.status().message().c_str());
      return 1;
    }
    page_sizes.push_back((*page)->size());
    stream.insert(stream.end(), (*page)->begin(), (*page)->end());
  }
  if (stream.empty()) {
    std::fprintf(stderr, "store %s holds no checkpoint pages\n", folder.c_str());
    return 1;
  }
  {
    size_t at = 0;
    for (size_t n : page_sizes) {
      pages.push_back(Bytes(stream).subspan(at, n));
      at += n;
    }
  }
  const Bytes all(stream);
  std::printf("store %s: %zu checkpoint pages, %.1f MB raw, %.1f MB as stored, "
              "store uses %.1f MB\n\n",
              folder.c_str(), pages.size(), static_cast<double>(paged.stats().raw_bytes_read) / 1e6,
              static_cast<double>(paged.stats().stored_bytes_read) / 1e6,
              static_cast<double>(store.bytes_used()) / 1e6);

  {
    const Stopwatch watch;
    uint32_t crc = 0;
    int passes = 0;
    do {
      crc += crc32c::Value(all);  // used, so not optimised away
      ++passes;
    } while (watch.Wall() < min_seconds || watch.Cpu() < min_seconds);
    const double bytes = static_cast<double>(all.size()) * passes;
    std::printf("CRC32C: %.0f MB/s wall, %.0f MB/s CPU (sum %08x)\n\n", bytes / watch.Wall() / 1e6,
                bytes / watch.Cpu() / 1e6, crc);
  }

  Ctx ctx;
  std::printf("Levels, the store's pages (%s):\n\n", SizeName(page_sizes.front()).c_str());
  PrintHeader("level");
  for (int level : {-5, -1, 1, 2, 3, 6, 9, 15, 19}) {
    const auto chunks = level >= 9 ? Subset(pages, slow_bytes) : pages;
    PrintRow(std::to_string(level), Measure(ctx, chunks, level, nullptr, nullptr, min_seconds));
  }

  std::printf("\nPage sizes (the stream re-sliced):\n\n");
  PrintHeader("page, level");
  for (size_t page_bytes : {size_t{64} << 10, size_t{256} << 10, size_t{1} << 20, size_t{4} << 20}) {
    const auto chunks = Slice(all, page_bytes);
    for (int level : {-1, 1, 3}) {
      PrintRow(SizeName(page_bytes) + ", " + std::to_string(level),
               Measure(ctx, chunks, level, nullptr, nullptr, min_seconds));
    }
  }

  // Training samples: 4 KiB slices spread evenly over the stream, about 100x
  // the dictionary (zstd's advice), or the whole stream when it is smaller.
  constexpr size_t kSample = 4096;
  const size_t slices = all.size() / kSample;
  const size_t want = std::min(slices, dict_bytes * 100 / kSample);
  std::vector<uint8_t> samples;
  std::vector<size_t> sample_sizes;
  for (size_t i = 0; i < want; ++i) {
    const size_t at = (i * slices / want) * kSample;
    samples.insert(samples.end(), all.begin() + static_cast<std::ptrdiff_t>(at),
                   all.begin() + static_cast<std::ptrdiff_t>(at + kSample));
    sample_sizes.push_back(kSample);
  }
  std::vector<uint8_t> dict(dict_bytes);
  const auto t_start = Clock::now();
  const size_t dict_size =
      ZDICT_trainFromBuffer(dict.data(), dict.size(), samples.data(), sample_sizes.data(),
                            static_cast<unsigned>(sample_sizes.size()));
  if (ZDICT_isError(dict_size)) {
    std::fprintf(stderr, "ZDICT_trainFromBuffer: %s\n", ZDICT_getErrorName(dict_size));
    return 1;
  }
  dict.resize(dict_size);
  std::printf("\nDictionary: %zu bytes trained on %zu 4 KiB slices (%.1f MB) of this stream in %.1f s "
              "(trained and tested on the same stream: an optimistic bound):\n\n",
              dict_size, sample_sizes.size(), static_cast<double>(samples.size()) / 1e6, Since(t_start));
  PrintHeader("page, level, dict");
  ZSTD_DDict* ddict = ZSTD_createDDict(dict.data(), dict.size());
  for (size_t page_bytes : {size_t{64} << 10, size_t{1} << 20}) {
    const auto chunks = Slice(all, page_bytes);
    for (int level : {1, 3}) {
      ZSTD_CDict* cdict = ZSTD_createCDict(dict.data(), dict.size(), level);
      PrintRow(SizeName(page_bytes) + ", " + std::to_string(level) + ", none",
               Measure(ctx, chunks, level, nullptr, nullptr, min_seconds));
      PrintRow(SizeName(page_bytes) + ", " + std::to_string(level) + ", " + std::to_string(dict_size) + " B",
               Measure(ctx, chunks, level, cdict, ddict, min_seconds));
      ZSTD_freeCDict(cdict);
    }
  }
  ZSTD_freeDDict(ddict);
  return 0;
}
