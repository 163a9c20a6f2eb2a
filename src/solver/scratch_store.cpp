#include "solver/scratch_store.h"

#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace hrad {

namespace fs = std::filesystem;

namespace {

// Whether process `pid` is gone: no such process, or a zombie (killed and
// not yet reaped: in a container whose init does not reap, a run killed
// with -9 stays one).
bool ProcessGone(long pid) {
  if (kill(static_cast<pid_t>(pid), 0) != 0) return errno == ESRCH;
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  if (!std::getline(stat, line)) return false;
  const size_t close = line.rfind(')');  // the state follows the command name in parentheses
  return close != std::string::npos && close + 2 < line.size() && line[close + 2] == 'Z';
}

}  // namespace

int RemoveStaleScratch(const std::string& dir, const std::string& prefix) {
  int removed = 0;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    char* rest = nullptr;
    const long pid = std::strtol(name.c_str() + prefix.size(), &rest, 10);
    if (pid <= 0 || rest == nullptr || *rest != '-') continue;
    if (!ProcessGone(pid)) continue;  // alive, or not ours to know
    std::error_code rm;
    fs::remove_all(it->path(), rm);
    if (!rm) ++removed;
  }
  return removed;
}

std::unique_ptr<ScratchStore> ScratchStore::Make(const std::string& prefix) {
  std::error_code ec;
  const fs::path dir = fs::temp_directory_path(ec);
  if (ec) return nullptr;
  RemoveStaleScratch(dir.string(), prefix);
  std::string tmpl = (dir / (prefix + std::to_string(getpid()) + "-XXXXXX")).string();
  if (mkdtemp(tmpl.data()) == nullptr) return nullptr;
  return Open(tmpl, true);
}

std::unique_ptr<ScratchStore> ScratchStore::InRun(const std::string& run_store, const std::string& name) {
  const std::string folder = (fs::path(run_store) / name).string();
  if (auto kept = Open(folder, false)) return kept;
  std::error_code ec;
  fs::remove_all(folder, ec);
  return Open(folder, false);
}

std::unique_ptr<ScratchStore> ScratchStore::Open(const std::string& folder, bool remove) {
  storage::LmdbOptions options;
  options.durable = false;
  auto store = storage::OpenLmdbPageStore(folder, options);
  if (!store.ok()) {
    std::error_code ec;
    if (remove) fs::remove_all(folder, ec);
    return nullptr;
  }
  return std::unique_ptr<ScratchStore>(new ScratchStore(folder, std::move(*store), remove));
}

ScratchStore::ScratchStore(std::string folder, std::unique_ptr<storage::PageStore> store, bool remove)
    : folder_(std::move(folder)),
      store_(std::move(store)),
      paged_(std::make_unique<storage::PagedStore>(*store_)),
      remove_(remove) {}

ScratchStore::~ScratchStore() {
  paged_.reset();
  store_.reset();
  std::error_code ec;
  if (remove_) fs::remove_all(folder_, ec);
}

}  // namespace hrad
