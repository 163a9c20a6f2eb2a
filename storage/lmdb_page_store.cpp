// The LMDB page store. Flags (see doc/storage.md for the reasoning):
//   MDB_WRITEMAP   a write transaction's dirty pages live in the shared file
//                  map, not in malloc'ed memory: they are page cache the kernel
//                  can write back and reclaim, so a big transaction does not
//                  grow the process's anonymous memory past a memory cap.
//   MDB_NOMETASYNC commit flushes the data pages but not the meta page; a
//                  power loss can lose the last commit, never corrupt the
//                  store. kill -9 loses nothing committed (the page cache
//                  survives the process).
//   MDB_NORDAHEAD  pages are read at random; readahead would fill memory.
// With WRITEMAP the data file is sparse up to the map size, and a write into a
// hole on a full disk is a SIGBUS, not an error. So the store reserves disk
// (fallocate) ahead of every write it may make, and a full disk surfaces as
// kNoSpace from BeginWrite or Put instead.
#include "storage/lmdb_page_store.h"

#include <fcntl.h>
#include <cstdio>
#include <string_view>
#include <lmdb.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <filesystem>

namespace hrad::storage {
namespace {

namespace fs = std::filesystem;

constexpr uint64_t kMiB = uint64_t{1} << 20;
// Room for LMDB's own pages (branches, free list) beyond the bytes Put.
constexpr uint64_t kSlackBytes = 8 * kMiB;
// Disk is reserved in steps of at least this much, to keep fallocate calls rare.
constexpr uint64_t kReserveStep = 32 * kMiB;
// Values at least this big have their own (overflow) pages in the map, which
// are dropped from the process after each use (see ReleaseMapped).
constexpr size_t kReleaseMinBytes = 64 * 1024;

size_t Slot(PageKind kind) { return static_cast<size_t>(kind) - 1; }
bool Valid(PageKind kind) { return kind >= PageKind::kMeta && kind <= PageKind::kChunk; }

// "96 MiB", "4 GiB": sizes in messages.
std::string Mib(uint64_t bytes) {
  if (bytes >= (kMiB << 10) && bytes % (kMiB << 10) == 0) return std::to_string(bytes >> 30) + " GiB";
  return std::to_string((bytes + kMiB - 1) / kMiB) + " MiB";
}

bool IsNoSpace(int rc) { return rc == ENOSPC || rc == EDQUOT || rc == EFBIG; }

// Maps an LMDB or errno code to the error model; `where` already names the store.
Status FromLmdb(const std::string& where, const std::string& what, int rc) {
  const std::string msg = where + ": " + what + ": ";
  if (IsNoSpace(rc)) return Status::NoSpace(msg + "no space left on the device");
  switch (rc) {
    case MDB_CORRUPTED:
    case MDB_PAGE_NOTFOUND:
    case MDB_INVALID: return Status::Corrupt(msg + mdb_strerror(rc));
    case MDB_VERSION_MISMATCH:
    case MDB_INCOMPATIBLE: return Status::Unsupported(msg + mdb_strerror(rc));
    default: return Status::IoError(msg + mdb_strerror(rc));
  }
}

// Drops the process's mapping of [p, p+n) (whole OS pages inside it). The map
// is a shared file mapping, so the bytes stay in the file and its page cache,
// dirty ones included, and the next access faults them back in; only RSS
// shrinks. Best effort: an error just keeps the pages mapped.
void ReleaseMapped(const void* p, size_t n) {
  if (n < kReleaseMinBytes) return;
  const auto page = static_cast<uintptr_t>(sysconf(_SC_PAGESIZE));
  const auto begin = reinterpret_cast<uintptr_t>(p);
  const uintptr_t first = (begin + page - 1) / page * page;  // never a page shared with other data
  const uintptr_t last = (begin + n) / page * page;
  if (last > first) madvise(reinterpret_cast<void*>(first), last - first, MADV_DONTNEED);
}

class LmdbPageStore final : public PageStore {
 public:
  LmdbPageStore(std::string folder, const LmdbOptions& options)
      : folder_(std::move(folder)), label_("store " + folder_), options_(options) {}

  ~LmdbPageStore() override {
    if (txn_) mdb_txn_abort(txn_);
    if (env_) {
      // NOMETASYNC leaves the last meta page unflushed; a clean close makes
      // the last commit durable too.
      mdb_env_sync(env_, 1);
      mdb_env_close(env_);
    }
  }

  Status Open() {
    std::error_code ec;
    const bool exists = fs::exists(folder_, ec);
    if (!exists) {
      if (!options_.create) return Status::InvalidInput(label_ + ": no such folder");
      fs::create_directories(folder_, ec);
      if (ec) return NoSpaceOr(ec.value(), "creating the folder: " + ec.message());
    } else if (!fs::is_directory(folder_, ec)) {
      return Status::InvalidInput(label_ + ": not a folder");
    }
    const bool has_data = fs::exists(fs::path(folder_) / "data.mdb", ec);
    if (!has_data) {
      if (!options_.create) return Status::InvalidInput(label_ + ": not an hrad store (no data.mdb in it)");
      // Never scatter a store among someone's files (a mistyped --store path).
      for (const auto& entry : fs::directory_iterator(folder_, ec)) {
        if (entry.path().filename() != "lock.mdb") {
          return Status::InvalidInput(label_ + ": the folder is not empty and holds no store; "
                                      "give an empty or new folder");
        }
      }
      if (ec) return Status::IoError(label_ + ": " + ec.message());
    }

    int rc = mdb_env_create(&env_);
    if (rc != 0) return FromLmdb(label_, "creating the environment", rc);
    mdb_env_set_maxdbs(env_, 8);
    options_.max_map_bytes = std::max<uint64_t>(options_.max_map_bytes, kMiB);
    options_.initial_map_bytes = std::clamp<uint64_t>(options_.initial_map_bytes, kMiB, options_.max_map_bytes);
    // A fresh store starts at the initial size; an existing one keeps the map
    // size recorded in it (LMDB's default when none is set).
    if (!has_data) mdb_env_set_mapsize(env_, options_.initial_map_bytes);
    const unsigned sync = options_.durable ? MDB_NOMETASYNC : (MDB_NOSYNC | MDB_MAPASYNC);
    rc = mdb_env_open(env_, folder_.c_str(), MDB_WRITEMAP | sync | MDB_NORDAHEAD, 0644);
    if (rc == MDB_INVALID) return Status::Corrupt(label_ + ": data.mdb is not an LMDB store");
    if (rc != 0) return FromLmdb(label_, "opening", rc);

    // A process killed during a read leaves its reader slot behind, which
    // would pin old pages forever and make the file grow; clear dead ones.
    int dead = 0;
    mdb_reader_check(env_, &dead);

    MDB_stat st;
    mdb_env_stat(env_, &st);
    psize_ = st.ms_psize;
    mdb_filehandle_t fd;
    mdb_env_get_fd(env_, &fd);
    fd_ = fd;
    if (map_bytes() < options_.initial_map_bytes) HRAD_RETURN_IF_ERROR(SetMapSize(options_.initial_map_bytes));
    return OpenDatabases();
  }

  Status BeginWrite(uint64_t expected_bytes) override {
    if (txn_) return Status::Internal(label_ + ": BeginWrite with a write transaction open");
    const uint64_t used = bytes_used();
    // Grow the map now, while no transaction is open (the only time LMDB
    // allows it), so that map-full retries stay rare.
    const uint64_t need = used + 2 * expected_bytes + kSlackBytes;
    uint64_t size = map_bytes();
    if (need > size && size < options_.max_map_bytes) {
      while (size < need && size < options_.max_map_bytes) size *= 2;
      HRAD_RETURN_IF_ERROR(SetMapSize(std::min(size, options_.max_map_bytes)));
    }
    txn_base_ = used;
    txn_bound_ = 0;
    HRAD_RETURN_IF_ERROR(Reserve(used + expected_bytes + kSlackBytes));
    int rc = mdb_txn_begin(env_, nullptr, 0, &txn_);
    if (rc == MDB_MAP_RESIZED) {  // another process grew the map: adopt its size
      mdb_env_set_mapsize(env_, 0);
      rc = mdb_txn_begin(env_, nullptr, 0, &txn_);
    }
    if (rc != 0) {
      txn_ = nullptr;
      return FromLmdb(label_, "beginning a write transaction", rc);
    }
    return Status::Ok();
  }

  Status Put(PageKind kind, uint32_t id, std::span<const uint8_t> bytes) override {
    HRAD_RETURN_IF_ERROR(CheckWrite(kind, id, "Put"));
    // Every page this Put may add at the end of the file: its overflow pages
    // plus a copied leaf and branch.
    txn_bound_ += (bytes.size() + 64 + psize_ - 1) / psize_ * psize_ + 2 * psize_;
    if (Status s = Reserve(txn_base_ + txn_bound_ + kSlackBytes); !s.ok()) {
      AbortTxn();
      return s;
    }
    MDB_val key{sizeof(id), &id};
    MDB_val val{bytes.size(), nullptr};
    // MDB_RESERVE: LMDB returns the page's room in the map and we copy once.
    const int rc = mdb_put(txn_, dbi_[Slot(kind)], &key, &val, MDB_RESERVE);
    if (rc != 0) return TxnFailed(rc, "writing " + PageLabel(kind, id));
    if (!bytes.empty()) std::memcpy(val.mv_data, bytes.data(), bytes.size());
    ReleaseMapped(val.mv_data, val.mv_size);
    return Status::Ok();
  }

  Status Erase(PageKind kind, uint32_t id) override {
    HRAD_RETURN_IF_ERROR(CheckWrite(kind, id, "Erase"));
    txn_bound_ += 2 * psize_;
    MDB_val key{sizeof(id), &id};
    const int rc = mdb_del(txn_, dbi_[Slot(kind)], &key, nullptr);
    if (rc != 0 && rc != MDB_NOTFOUND) return TxnFailed(rc, "erasing " + PageLabel(kind, id));
    return Status::Ok();
  }

  Status Commit() override {
    if (!txn_) return Status::Internal(label_ + ": Commit outside a write transaction");
    MDB_txn* txn = txn_;
    txn_ = nullptr;
    const int rc = mdb_txn_commit(txn);  // frees the transaction, also on error
    if (rc == MDB_MAP_FULL) return MapFull();
    if (rc != 0) return FromLmdb(label_, "committing", rc);
    return Status::Ok();
  }

  void Abort() override { AbortTxn(); }

  Expected<std::optional<std::vector<uint8_t>>> Get(PageKind kind, uint32_t id) const override {
    if (!Valid(kind)) return BadKind(kind);
    std::optional<std::vector<uint8_t>> out;
    Status s = WithReadTxn([&](MDB_txn* txn) {
      MDB_val key{sizeof(id), &id};
      MDB_val val;
      const int rc = mdb_get(txn, dbi_[Slot(kind)], &key, &val);
      if (rc == MDB_NOTFOUND) return Status::Ok();
      if (rc != 0) return FromLmdb(label_, "reading " + PageLabel(kind, id), rc);
      const auto* p = static_cast<const uint8_t*>(val.mv_data);
      out.emplace(p, p + val.mv_size);
      ReleaseMapped(val.mv_data, val.mv_size);
      return Status::Ok();
    });
    if (!s.ok()) return s;
    return out;
  }

  Status ForEach(PageKind kind,
                 const std::function<Status(uint32_t id, std::span<const uint8_t> bytes)>& fn) const override {
    if (!Valid(kind)) return BadKind(kind);
    return WithReadTxn([&](MDB_txn* txn) {
      MDB_cursor* cursor = nullptr;
      int rc = mdb_cursor_open(txn, dbi_[Slot(kind)], &cursor);
      if (rc != 0) return FromLmdb(label_, std::string("listing ") + PageKindName(kind) + " pages", rc);
      Status s;
      MDB_val key, val;
      for (rc = mdb_cursor_get(cursor, &key, &val, MDB_FIRST); rc == 0 && s.ok();
           rc = mdb_cursor_get(cursor, &key, &val, MDB_NEXT)) {
        if (key.mv_size != sizeof(uint32_t)) {
          s = Status::Corrupt(label_ + ": " + PageKindName(kind) + " database: a key of " +
                              std::to_string(key.mv_size) + " bytes");
          break;
        }
        uint32_t id;
        std::memcpy(&id, key.mv_data, sizeof(id));  // native order, as MDB_INTEGERKEY stores it
        s = fn(id, {static_cast<const uint8_t*>(val.mv_data), val.mv_size});
        ReleaseMapped(val.mv_data, val.mv_size);
      }
      mdb_cursor_close(cursor);
      if (s.ok() && rc != MDB_NOTFOUND && rc != 0) {
        s = FromLmdb(label_, std::string("listing ") + PageKindName(kind) + " pages", rc);
      }
      return s;
    });
  }

  Expected<uint64_t> PageCount(PageKind kind) const override {
    if (!Valid(kind)) return BadKind(kind);
    uint64_t n = 0;
    Status s = WithReadTxn([&](MDB_txn* txn) {
      MDB_stat st;
      const int rc = mdb_stat(txn, dbi_[Slot(kind)], &st);
      if (rc != 0) return FromLmdb(label_, std::string("counting ") + PageKindName(kind) + " pages", rc);
      n = st.ms_entries;
      return Status::Ok();
    });
    if (!s.ok()) return s;
    return n;
  }

  uint64_t bytes_used() const override {
    MDB_envinfo info;
    mdb_env_info(env_, &info);
    return (uint64_t{info.me_last_pgno} + 1) * psize_;
  }

  std::string name() const override { return folder_; }

  // The whole map: a shared file mapping, so dirty pages stay in the page
  // cache (and a transaction's pointers fault them back in). LMDB does not
  // tell where its map is (mdb_env_info's me_mapaddr is only set with
  // MDB_FIXEDMAP), so it is found in /proc/self/maps by the data file's
  // path; the map may move when it grows.
  void ReleaseMemory() override {
    if (!env_) return;
    std::error_code ec;
    const std::string data = fs::weakly_canonical(fs::path(folder_) / "data.mdb", ec).string();
    if (ec) return;
    std::FILE* maps = std::fopen("/proc/self/maps", "r");
    if (!maps) return;
    char line[4096];
    while (std::fgets(line, sizeof line, maps)) {
      std::string_view text(line);
      while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.remove_suffix(1);
      if (text.size() < data.size() || text.substr(text.size() - data.size()) != data) continue;
      unsigned long long lo = 0, hi = 0;
      if (std::sscanf(line, "%llx-%llx", &lo, &hi) == 2 && hi > lo)
        madvise(reinterpret_cast<void*>(static_cast<uintptr_t>(lo)), static_cast<size_t>(hi - lo), MADV_DONTNEED);
    }
    std::fclose(maps);
  }

 private:
  uint64_t map_bytes() const {
    MDB_envinfo info;
    mdb_env_info(env_, &info);
    return info.me_mapsize;
  }

  Status NoSpaceOr(int err, const std::string& what) const {
    if (IsNoSpace(err)) return Status::NoSpace(label_ + ": " + what + ": no space left on the device");
    return Status::IoError(label_ + ": " + what);
  }

  Status BadKind(PageKind kind) const {
    return Status::InvalidInput(label_ + ": no page kind " + std::to_string(int{static_cast<uint8_t>(kind)}));
  }

  // One named database per kind. Opened in a read transaction when they all
  // exist, so that a store on a full disk still opens; created otherwise.
  Status OpenDatabases() {
    for (int pass = 0; pass < 2; ++pass) {
      const bool creating = pass == 1;
      MDB_txn* txn = nullptr;
      int rc = mdb_txn_begin(env_, nullptr, creating ? 0 : MDB_RDONLY, &txn);
      if (rc != 0) return FromLmdb(label_, "opening its databases", rc);
      bool missing = false;
      for (PageKind kind : kAllPageKinds) {
        rc = mdb_dbi_open(txn, PageKindName(kind), MDB_INTEGERKEY | (creating ? MDB_CREATE : 0u),
                          &dbi_[Slot(kind)]);
        if (rc == MDB_NOTFOUND && !creating) {
          missing = true;
          break;
        }
        if (rc == MDB_INCOMPATIBLE || rc == MDB_NOTFOUND) {
          mdb_txn_abort(txn);
          return Status::InvalidInput(label_ + ": not an hrad store (its LMDB databases are another program's)");
        }
        if (rc != 0) {
          mdb_txn_abort(txn);
          return FromLmdb(label_, std::string("opening the ") + PageKindName(kind) + " database", rc);
        }
      }
      if (missing) {
        mdb_txn_abort(txn);
        if (!options_.create) return Status::InvalidInput(label_ + ": holds LMDB data but no hrad page databases");
        continue;
      }
      rc = mdb_txn_commit(txn);  // the handles outlive only a committed transaction
      if (rc != 0) return FromLmdb(label_, "opening its databases", rc);
      return Status::Ok();
    }
    return Status::Internal(label_ + ": opening its databases");
  }

  Status SetMapSize(uint64_t bytes) {
    const int rc = mdb_env_set_mapsize(env_, bytes);
    if (rc != 0) return FromLmdb(label_, "growing the map to " + Mib(bytes), rc);
    return Status::Ok();
  }

  // Makes sure the data file's blocks up to `bytes` (at most the map) exist,
  // so a write through the map never meets a full disk.
  Status Reserve(uint64_t bytes) {
    const uint64_t map = map_bytes();
    if (!can_reserve_ || reserved_ >= std::min(bytes, map)) return Status::Ok();
    const uint64_t needed = std::min(bytes, map);
    uint64_t target = std::min(map, std::max(bytes, reserved_ + kReserveStep));
    int rc = Fallocate(target);
    if (IsNoSpace(rc) && target > needed) {  // the step did not fit; what is needed may
      target = needed;
      rc = Fallocate(target);
    }
    if (rc == EOPNOTSUPP || rc == ENOSYS) {
      can_reserve_ = false;  // documented: such a file system may SIGBUS on a full disk
      return Status::Ok();
    }
    if (rc != 0) {
      if (IsNoSpace(rc)) {
        return Status::NoSpace(label_ + ": no space left on the device (reserving " + Mib(target) +
                               " for the data file)");
      }
      return Status::IoError(label_ + ": reserving disk for the data file: " + std::strerror(rc));
    }
    reserved_ = target;
    return Status::Ok();
  }

  // fallocate(2) of [reserved_, target): 0 or an errno.
  int Fallocate(uint64_t target) const {
    int rc;
    do {
      rc = fallocate(fd_, 0, static_cast<off_t>(reserved_), static_cast<off_t>(target - reserved_)) == 0 ? 0 : errno;
    } while (rc == EINTR);
    return rc;
  }

  Status CheckWrite(PageKind kind, uint32_t id, const char* what) {
    if (!txn_) return Status::Internal(label_ + ": " + what + " outside a write transaction");
    if (!Valid(kind)) {
      AbortTxn();
      return BadKind(kind);
    }
    (void)id;
    return Status::Ok();
  }

  void AbortTxn() {
    if (txn_) mdb_txn_abort(txn_);
    txn_ = nullptr;
  }

  // A failed Put or Erase: abort, then report (growing the map when full).
  Status TxnFailed(int rc, const std::string& what) {
    AbortTxn();
    if (rc == MDB_MAP_FULL) return MapFull();
    return FromLmdb(label_, what, rc);
  }

  // REQUIRES: no transaction open (the one that hit the full map is aborted).
  Status MapFull() {
    const uint64_t map = map_bytes();
    if (map >= options_.max_map_bytes) {
      return Status::NoSpace(label_ + ": the store is full: it reached its maximum size of " +
                             Mib(options_.max_map_bytes));
    }
    const uint64_t grown = std::min(map * 2, options_.max_map_bytes);
    HRAD_RETURN_IF_ERROR(SetMapSize(grown));
    return Status::Retry(label_ + ": the store's map was full and has grown to " + Mib(grown) +
                         "; redo the transaction");
  }

  // Runs fn in the open write transaction (reads see its writes) or in a
  // short read transaction of its own.
  template <typename Fn>
  Status WithReadTxn(Fn&& fn) const {
    if (txn_) return fn(txn_);
    MDB_txn* txn = nullptr;
    int rc = mdb_txn_begin(env_, nullptr, MDB_RDONLY, &txn);
    if (rc == MDB_MAP_RESIZED) {
      mdb_env_set_mapsize(env_, 0);
      rc = mdb_txn_begin(env_, nullptr, MDB_RDONLY, &txn);
    }
    if (rc != 0) return FromLmdb(label_, "beginning a read transaction", rc);
    Status s = fn(txn);
    mdb_txn_abort(txn);
    return s;
  }

  std::string folder_;
  std::string label_;  // "store <folder>", the start of every message
  LmdbOptions options_;
  MDB_env* env_ = nullptr;
  std::array<MDB_dbi, 5> dbi_{};
  MDB_txn* txn_ = nullptr;
  uint64_t psize_ = 4096;
  int fd_ = -1;
  uint64_t reserved_ = 0;     // the data file's bytes known to have disk blocks
  bool can_reserve_ = true;
  uint64_t txn_base_ = 0;     // bytes_used() when the transaction began
  uint64_t txn_bound_ = 0;    // an upper bound of the bytes it added to the file so far
};

}  // namespace

Expected<std::unique_ptr<PageStore>> OpenLmdbPageStore(const std::string& folder, const LmdbOptions& options) {
  auto store = std::make_unique<LmdbPageStore>(folder, options);
  HRAD_RETURN_IF_ERROR(store->Open());
  return std::unique_ptr<PageStore>(std::move(store));
}

}  // namespace hrad::storage
