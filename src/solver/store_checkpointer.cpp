#include "solver/store_checkpointer.h"

#include "storage/lmdb_page_store.h"

namespace hrad {

namespace {

// The checkpoint writer as the solver's byte sink.
class WriterSink final : public ByteSink {
 public:
  explicit WriterSink(storage::CheckpointWriter& writer) : writer_(writer) {}
  Status Append(std::span<const uint8_t> bytes) override { return writer_.Append(bytes); }

 private:
  storage::CheckpointWriter& writer_;
};

class ReaderSource final : public ByteSource {
 public:
  explicit ReaderSource(storage::CheckpointReader& reader) : reader_(reader) {}
  Status Read(std::span<uint8_t> out) override { return reader_.Read(out); }
  uint64_t remaining() const override { return reader_.remaining(); }

 private:
  storage::CheckpointReader& reader_;
};

// A store grown mid-transaction asks for the transaction again; more than
// this many in a row is a fault, not growth.
constexpr int kMaxRetries = 4;

}  // namespace

StoreCheckpointer::StoreCheckpointer(std::string folder, std::unique_ptr<storage::PageStore> owned,
                                     storage::PageStore& base)
    : folder_(std::move(folder)),
      owned_(std::move(owned)),
      base_(&base),
      paged_(std::make_unique<storage::PagedStore>(base)) {}

Expected<std::unique_ptr<StoreCheckpointer>> StoreCheckpointer::Open(const std::string& folder) {
  auto store = storage::OpenLmdbPageStore(folder);
  if (!store.ok()) return store.status();
  storage::PageStore& base = **store;
  std::unique_ptr<StoreCheckpointer> c(new StoreCheckpointer(folder, std::move(*store), base));
  HRAD_RETURN_IF_ERROR(storage::OpenOrInitStore(*c->paged_));
  return c;
}

Expected<std::unique_ptr<StoreCheckpointer>> StoreCheckpointer::Over(storage::PageStore& store) {
  std::unique_ptr<StoreCheckpointer> c(new StoreCheckpointer(store.name(), nullptr, store));
  HRAD_RETURN_IF_ERROR(storage::OpenOrInitStore(*c->paged_));
  return c;
}

void StoreCheckpointer::SetIdentity(uint64_t scene_hash, uint64_t options_hash, std::string command,
                                    double max_time_share) {
  scene_hash_ = scene_hash;
  options_hash_ = options_hash;
  command_ = std::move(command);
  max_time_share_ = max_time_share;
}

Expected<std::optional<storage::CheckpointHeader>> StoreCheckpointer::Header() const {
  return storage::ReadCheckpointHeader(*paged_);
}

Status StoreCheckpointer::Resume(const storage::CheckpointHeader& header,
                                 const std::function<Status(ByteSource&)>& load) {
  const std::string where = "store " + folder_;
  if (header.scene_hash != scene_hash_)
    return Status::InvalidInput(where + ": its checkpoint is of another scene (or the scene file changed)");
  if (header.options_hash != options_hash_)
    return Status::InvalidInput(where + ": its checkpoint was made with other solver options");
  storage::CheckpointReader reader(*paged_, header);
  ReaderSource source(reader);
  Status st = load(source);
  if (st.ok()) st = reader.Finish();
  if (st.ok()) return st;
  // "store DIR: checkpoint of iteration N: what", the store named once
  // (the store's own errors already start with it).
  std::string what = st.message();
  if (what.rfind(where + ": ", 0) == 0) what = what.substr(where.size() + 2);
  const std::string message = where + ": checkpoint of iteration " + std::to_string(header.iteration) + ": " + what;
  return st.WithMessage(message);
}

Status StoreCheckpointer::AfterIteration(const RunProgress& progress, uint64_t expected_bytes,
                                         const std::function<Status(ByteSink&)>& write) {
  const auto now = std::chrono::steady_clock::now();
  if (!progress.finished && max_time_share_ > 0.0 && checkpoints_ > 0) {
    const double since = std::chrono::duration<double>(now - last_commit_end_).count();
    if (since < last_commit_s_ * (1.0 - max_time_share_) / max_time_share_) return Status::Ok();
  }
  HRAD_RETURN_IF_ERROR(Commit(progress, expected_bytes, write));
  last_commit_end_ = std::chrono::steady_clock::now();
  last_commit_s_ = std::chrono::duration<double>(last_commit_end_ - now).count();
  ++checkpoints_;
  return Status::Ok();
}

Status StoreCheckpointer::Commit(const RunProgress& progress, uint64_t expected_bytes,
                                 const std::function<Status(ByteSink&)>& write) {
  storage::CheckpointHeader header;
  header.scene_hash = scene_hash_;
  header.options_hash = options_hash_;
  header.iteration = progress.iterations;
  header.elapsed_s = progress.elapsed_s;
  header.command = command_;
  Status st;
  for (int attempt = 0; attempt <= kMaxRetries; ++attempt) {
    storage::CheckpointWriter writer(*paged_, header);
    st = writer.Begin(expected_bytes);
    if (st.ok()) {
      WriterSink sink(writer);
      st = write(sink);
      if (st.ok()) st = writer.Finish();
    }
    if (!st.ok()) writer.Abort();
    if (st.code() != StatusCode::kRetry) break;
  }
  base_->ReleaseMemory();  // the map's pages this checkpoint touched
  return st.WithPrefix("checkpoint of iteration " + std::to_string(progress.iterations));
}

void StoreCheckpointer::ReportIo(IterationReport& r) const {
  const storage::StorageStats& s = paged_->stats();
  r.store_pages_written = s.pages_written;
  r.store_pages_read = s.pages_read;
  r.store_raw_bytes_written = s.raw_bytes_written;
  r.store_stored_bytes_written = s.stored_bytes_written;
  r.store_io_s = s.io_seconds;
}

Expected<std::optional<StoreCheckpointInfo>> ReadStoreCheckpoint(const std::string& folder) {
  storage::LmdbOptions options;
  options.create = false;
  auto store = storage::OpenLmdbPageStore(folder, options);
  if (!store.ok()) return store.status();
  storage::PagedStore paged(**store);
  HRAD_RETURN_IF_ERROR(storage::OpenOrInitStore(paged));
  auto header = storage::ReadCheckpointHeader(paged);
  if (!header.ok()) return header.status();
  if (!*header) return std::optional<StoreCheckpointInfo>();
  StoreCheckpointInfo info;
  info.iteration = (*header)->iteration;
  info.command = (*header)->command;
  return std::optional<StoreCheckpointInfo>(std::move(info));
}

}  // namespace hrad
