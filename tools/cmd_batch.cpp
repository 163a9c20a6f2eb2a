// hrad batch: solves the scenes of a manifest or a folder, one after the
// other or N at a time under one memory budget, each in its own process
// (batch_process.h). A farm runs the same command again after a kill or a
// failure: finished scenes are skipped, an interrupted one resumes from its
// store. Events go to standard output as JSON lines; a summary table and the
// scenes' warnings and errors go to standard error.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <deque>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

#include <nlohmann/json.hpp>

#include "batch_manifest.h"
#include "batch_process.h"
#include "commands.h"
#include "hrad/solver.h"
#include "util/byte_size.h"
#include "util/memory_limit.h"

namespace hrad::cli {

namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

volatile std::sig_atomic_t g_stop_signal = 0;
extern "C" void OnStopSignal(int signal) { g_stop_signal = signal; }

struct BatchArgs {
  std::string input, folder;
  unsigned jobs = 1;
  std::optional<std::string> memory;
  bool keep_stores = false;
};

// The files of one scene in the batch's folder.
struct SceneFiles {
  std::string output, stats, store, log, done, command;
};

SceneFiles FilesOf(const BatchEntry& e, const fs::path& folder) {
  const std::string base = (folder / e.name).string();
  return {e.output.empty() ? base + ".glb" : e.output, base + ".stats.json", base + ".store", base + ".log",
          base + ".done.json", base + ".command.json"};
}

enum class Outcome { kPending, kRunning, kFinished, kFailed, kSkipped, kInterrupted };

struct Job {
  BatchEntry entry;
  SceneFiles files;
  std::vector<std::string> argv;  // the solve, as run and as recorded in its done and command files
  uint64_t budget = 0;            // bytes of the batch's total this scene holds while it runs
  Outcome outcome = Outcome::kPending;
  std::string note;  // why it failed, or what it did
  std::optional<ChildProcess> process;
  std::ofstream log;
  std::string last_error;  // the child's last "hrad: error:" line, or its last line
  std::chrono::steady_clock::time_point started;
  double wall_s = 0.0;
  Json stats;  // the finished solve's statistics
};

std::string UtcNow() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

Json Event(const char* kind, const Job& job) {
  Json j;
  j["event"] = kind;
  j["scene"] = job.entry.name;
  j["time"] = UtcNow();
  return j;
}

void Emit(const Json& event) { std::cout << event.dump() << "\n" << std::flush; }

Json ReadJsonFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Json();
  std::stringstream text;
  text << in.rdbuf();
  Json j = Json::parse(text.str(), nullptr, false);
  return j.is_discarded() ? Json() : j;
}

// Writes whole or not at all: a kill mid-write leaves the old file.
Status WriteJsonFile(const std::string& path, const Json& j) {
  const std::string temporary = path + ".tmp";
  {
    std::ofstream out(temporary, std::ios::trunc);
    out << j.dump(2) << "\n";
    out.flush();
    if (!out) return Status::IoError(temporary + ": cannot write");
  }
  std::error_code ec;
  fs::rename(temporary, path, ec);
  if (ec) return Status::IoError(path + ": cannot write: " + ec.message());
  return Status::Ok();
}

// `memory`: the scene's budget (0: none, the child plans its own, against
// `memory_limit` where that is not 0: its share of what the batch may use).
std::vector<std::string> SolveArgv(const BatchEntry& e, const SceneFiles& files, uint64_t memory,
                                   uint64_t memory_limit, const GlobalOptions& global) {
  std::vector<std::string> a{"hrad", "--quiet"};
  if (global.no_merge_quads) a.push_back("--no-merge-quads");
  if (global.mgf_one_sided) a.push_back("--mgf-one-sided");
  if (global.clip_reflectance) a.push_back("--clip-reflectance");
  if (global.mgf_segments != GlobalOptions().mgf_segments)
    a.insert(a.end(), {"--mgf-segments", std::to_string(global.mgf_segments)});
  a.insert(a.end(), {"solve", e.scene});
  a.insert(a.end(), e.options.begin(), e.options.end());
  if (memory > 0) {
    bool algorithm = false;
    for (const std::string& o : e.options) algorithm |= o == "--algorithm" || o.rfind("--algorithm=", 0) == 0;
    if (!algorithm) a.insert(a.end(), {"--algorithm", "shoot"});  // a budget is the shooting solver's
    a.insert(a.end(), {"--memory", std::to_string(memory)});
  } else if (memory_limit > 0) {
    a.insert(a.end(), {"--memory-limit", std::to_string(memory_limit)});
  }
  // --resume with a store that has no checkpoint starts from the beginning.
  a.insert(a.end(), {"--resume", files.store, "-o", files.output, "--stats", files.stats, "--iteration-log", "-"});
  return a;
}

// The command that names a scene's run, to tell a finished or resumable one:
// without --memory-limit, the share of what the machine has free now, which
// moves between runs of the batch (the child records the budget it chose).
Json ArgvJson(const std::vector<std::string>& argv) {
  Json j = Json::array();
  for (size_t i = 0; i < argv.size(); ++i) {
    if (argv[i] == "--memory-limit") {
      ++i;
      continue;
    }
    j.push_back(argv[i]);
  }
  return j;
}

// Finished in an earlier run with the same command, its output still there.
bool FinishedBefore(const Job& job, Json& stats) {
  const Json done = ReadJsonFile(job.files.done);
  std::error_code ec;
  if (!done.is_object() || done.value("command", Json()) != ArgvJson(job.argv) || !fs::exists(job.files.output, ec))
    return false;
  stats = done.value("stats", Json::object());
  return true;
}

// Before a start: a store made for another command (the manifest changed)
// cannot be resumed, so it goes. Returns the iteration a resume starts from
// (0: from the beginning), and what happened in `note`.
int64_t PrepareStore(Job& job, std::string& note) {
  std::error_code ec;
  const Json recorded = ReadJsonFile(job.files.command);
  if (fs::exists(job.files.store, ec) && recorded != ArgvJson(job.argv)) {
    fs::remove_all(job.files.store, ec);
    note = "its options changed since its store was made: it starts again";
  }
  if (Status st = WriteJsonFile(job.files.command, ArgvJson(job.argv)); !st.ok()) note = st.message();
  if (!fs::exists(job.files.store, ec)) return 0;
  auto info = ReadStoreCheckpoint(job.files.store);
  return info.ok() && *info ? (**info).iteration : 0;
}

// A process's resident bytes (0 if it is gone).
uint64_t ResidentBytes(pid_t pid) {
  std::ifstream statm("/proc/" + std::to_string(pid) + "/statm");
  uint64_t size = 0, resident = 0;
  if (!(statm >> size >> resident)) return 0;
  return resident * static_cast<uint64_t>(::sysconf(_SC_PAGESIZE));
}

class Batch {
 public:
  Batch(const BatchArgs& args, const GlobalOptions& global) : args_(args), global_(global) {}

  int Run() {
    Expected<std::vector<BatchEntry>> entries = ReadBatchInput(args_.input);
    if (!entries.ok()) return ReportError(entries.status());
    uint64_t total = 0;
    if (args_.memory) {
      Expected<uint64_t> bytes = ParseByteSize(*args_.memory);
      if (!bytes.ok()) return ReportError(bytes.status());
      total = *bytes;
    }
    std::error_code ec;
    fs::create_directories(args_.folder, ec);
    if (!fs::is_directory(args_.folder, ec))
      return ReportError(Status::IoError(args_.folder + ": cannot make the batch's folder"));
    const fs::path folder = fs::absolute(args_.folder, ec);
    if (Status st = Lock(folder); !st.ok()) return ReportError(st);

    // Scenes without a budget plan their own (hrad solve --memory auto), each
    // against an equal share of what the batch may use: every one of them
    // would otherwise count the whole of it as its own.
    const uint64_t limit_share = total == 0 && args_.jobs > 1 ? FindMemoryLimit().bytes / args_.jobs : 0;
    for (BatchEntry& e : *entries) {
      Job& job = jobs_.emplace_back();
      job.entry = std::move(e);
      job.files = FilesOf(job.entry, folder);
      job.budget = job.entry.memory_bytes > 0 ? job.entry.memory_bytes : total / args_.jobs;
      job.argv = SolveArgv(job.entry, job.files, job.budget, limit_share, global_);
      if (total > 0 && job.budget > total) {
        Fail(job, "its memory (" + std::to_string(job.budget) + " bytes) is more than the batch's --memory");
      } else if (Json stats; FinishedBefore(job, stats)) {
        job.outcome = Outcome::kSkipped;
        job.stats = stats;
        job.note = "finished in an earlier run";
        Json ev = Event("skipped", job);
        ev["reason"] = job.note;
        ev["output"] = job.files.output;
        Emit(ev);
      }
    }
    std::signal(SIGINT, OnStopSignal);
    std::signal(SIGTERM, OnStopSignal);
    std::signal(SIGPIPE, SIG_IGN);
    Loop(total);
    return Summarise();
  }

 private:
  Status Lock(const fs::path& folder) {
    const std::string path = (folder / ".hrad-batch.lock").string();
    lock_fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (lock_fd_ < 0) return Status::IoError(path + ": cannot open the batch's lock");
    if (::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0)
      return Status::InvalidInput(folder.string() + ": another hrad batch is running in this folder");
    return Status::Ok();
  }

  void Fail(Job& job, const std::string& why) {
    job.outcome = Outcome::kFailed;
    job.note = why;
    Json ev = Event("failed", job);
    ev["error"] = why;
    ev["log"] = job.files.log;
    Emit(ev);
    Say(job.entry.name + " failed: " + why);
  }

  void Say(const std::string& line) const {
    if (!global_.quiet) std::fprintf(stderr, "hrad batch: %s\n", line.c_str());
  }

  void Start(Job& job) {
    std::string note;
    const int64_t from = PrepareStore(job, note);
    job.log.open(job.files.log, std::ios::app);
    job.log << "# " << UtcNow() << (from > 0 ? " resumed from iteration " + std::to_string(from) : " started")
            << "\n";
    Expected<ChildProcess> p = ChildProcess::Start(job.argv, fs::path(job.entry.scene).parent_path().string());
    if (!p.ok()) return Fail(job, p.status().message());
    job.process.emplace(std::move(*p));
    job.outcome = Outcome::kRunning;
    job.started = std::chrono::steady_clock::now();
    Json ev = Event("started", job);
    ev["file"] = job.entry.scene;
    ev["pid"] = job.process->pid();
    ev["resumed_from_iteration"] = from;
    if (job.budget > 0) ev["memory_bytes"] = job.budget;
    if (!note.empty()) ev["note"] = note;
    Emit(ev);
    Say(job.entry.name + (from > 0 ? " resumes from iteration " + std::to_string(from) : " started") +
        (note.empty() ? "" : " (" + note + ")"));
  }

  void OnOutput(Job& job, const std::string& line) {
    Json iteration = Json::parse(line, nullptr, false);
    if (!iteration.is_object()) {
      job.log << "stdout: " << line << "\n";
      return;
    }
    Json ev = Event("iteration", job);
    for (auto& [key, value] : iteration.items()) ev[key] = value;
    Emit(ev);
  }

  void OnError(Job& job, const std::string& line) {
    job.log << line << "\n";
    if (line.empty()) return;
    const std::string error = "hrad: error: ";
    if (line.rfind(error, 0) == 0) {
      job.last_error = line.substr(error.size());
    } else if (job.last_error.empty() || job.last_error.rfind("hrad", 0) != 0) {
      job.last_error = line;
    }
    if (line.rfind("hrad: ", 0) == 0 && !global_.quiet)
      std::fprintf(stderr, "[%s] %s\n", job.entry.name.c_str(), line.c_str());
  }

  void End(Job& job, const ChildProcess::Ending& ending) {
    job.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - job.started).count();
    job.process.reset();
    job.log.flush();
    job.log.close();
    if (ending.exit_code != 0) {
      // Stopped by the batch's own SIGTERM, or by the terminal's SIGINT
      // that reached the whole process group.
      if (g_stop_signal != 0 && ending.signal != 0) {
        job.outcome = Outcome::kInterrupted;
        job.note = "interrupted: it resumes from its store when the batch runs again";
        Json ev = Event("interrupted", job);
        Emit(ev);
        return;
      }
      std::string why = ending.signal != 0 ? "killed by signal " + std::to_string(ending.signal)
                                           : "exit " + std::to_string(ending.exit_code);
      if (!job.last_error.empty() && ending.signal == 0) why += ": " + job.last_error;
      if (ending.signal != 0) why += " (it resumes from its store when the batch runs again)";
      return Fail(job, why);
    }
    job.stats = ReadJsonFile(job.files.stats);
    Json done;
    done["command"] = ArgvJson(job.argv);
    done["finished"] = UtcNow();
    done["stats"] = job.stats;
    if (Status st = WriteJsonFile(job.files.done, done); !st.ok()) return Fail(job, st.message());
    std::error_code ec;
    if (!args_.keep_stores) fs::remove_all(job.files.store, ec);
    fs::remove(job.files.command, ec);
    job.outcome = Outcome::kFinished;
    Json ev = Event("finished", job);
    ev["output"] = job.files.output;
    ev["wall_s"] = job.wall_s;
    for (const char* key : {"iterations", "time_s", "residual", "converged", "diverged", "energy_gain",
                            "peak_rss_bytes", "resumed_from_iteration", "input_polygons", "links"})
      if (job.stats.is_object() && job.stats.contains(key)) ev[key] = job.stats[key];
    Emit(ev);
    char text[64];
    std::snprintf(text, sizeof text, " finished in %.1f s", job.wall_s);
    Say(job.entry.name + text);
  }

  // Starts what fits (jobs and memory), reads the running ones' output, and
  // reaps them, until nothing is left or a signal stops the batch.
  void Loop(uint64_t total) {
    for (;;) {
      std::vector<Job*> running;
      uint64_t held = 0;
      for (Job& j : jobs_)
        if (j.outcome == Outcome::kRunning) running.push_back(&j), held += j.budget;
      if (g_stop_signal == 0) {
        for (Job& j : jobs_) {
          if (j.outcome != Outcome::kPending || running.size() >= args_.jobs) continue;
          if (total > 0 && held + j.budget > total) continue;
          Start(j);
          if (j.outcome == Outcome::kRunning) running.push_back(&j), held += j.budget;
        }
      } else if (!stopping_) {
        stopping_ = true;
        for (Job* j : running) j->process->Signal(SIGTERM);
      }
      if (running.empty()) return;
      std::vector<pollfd> fds;
      for (Job* j : running)
        for (LineReader* r : {&j->process->out(), &j->process->err()})
          if (r->open()) fds.push_back({r->fd(), POLLIN, 0});
      if (!fds.empty()) ::poll(fds.data(), fds.size(), 200);
      else ::usleep(50'000);
      // What the running scenes hold together, as the kernel counts it
      // (their budgets cover links and elements, not every byte).
      uint64_t resident = 0;
      for (Job* j : running) resident += ResidentBytes(j->process->pid());
      peak_resident_ = std::max(peak_resident_, resident);
      for (Job* j : running) {
        std::vector<std::string> out, err;
        if (j->process->out().open()) j->process->out().Read(out);
        if (j->process->err().open()) j->process->err().Read(err);
        for (const std::string& l : out) OnOutput(*j, l);
        for (const std::string& l : err) OnError(*j, l);
        if (j->process->out().open() || j->process->err().open()) continue;
        if (auto ending = j->process->Poll()) End(*j, *ending);
      }
    }
  }

  int Summarise() {
    int finished = 0, failed = 0, skipped = 0, interrupted = 0;
    for (const Job& j : jobs_) {
      finished += j.outcome == Outcome::kFinished;
      failed += j.outcome == Outcome::kFailed;
      skipped += j.outcome == Outcome::kSkipped;
      interrupted += j.outcome == Outcome::kInterrupted || j.outcome == Outcome::kPending;
    }
    Json summary;
    summary["event"] = "summary";
    summary["time"] = UtcNow();
    summary["scenes"] = jobs_.size();
    summary["finished"] = finished;
    summary["skipped"] = skipped;
    summary["failed"] = failed;
    summary["not_run"] = interrupted;
  summary["peak_resident_bytes"] = peak_resident_;
    Json failures = Json::array();
    for (const Job& j : jobs_)
      if (j.outcome == Outcome::kFailed) failures.push_back(Json{{"scene", j.entry.name}, {"error", j.note}});
    summary["failures"] = failures;
    Emit(summary);

    std::fprintf(stderr, "\n%-24s %-11s %10s %10s %13s  %s\n", "scene", "status", "iterations", "time s",
                 "peak RSS MiB", "note");
    static const char* const kNames[] = {"pending", "running", "finished", "failed", "skipped", "interrupted"};
    for (const Job& j : jobs_) {
      const bool figures = j.stats.is_object() && j.stats.contains("iterations");
      char iterations[16] = "-", time[16] = "-", rss[16] = "-";
      if (figures) {
        std::snprintf(iterations, sizeof iterations, "%d", j.stats.value("iterations", 0));
        std::snprintf(time, sizeof time, "%.2f", j.stats.value("time_s", 0.0));
        std::snprintf(rss, sizeof rss, "%.1f", j.stats.value("peak_rss_bytes", 0.0) / 1048576.0);
      }
      std::fprintf(stderr, "%-24s %-11s %10s %10s %13s  %s\n", j.entry.name.c_str(),
                   kNames[static_cast<int>(j.outcome)], iterations, time, rss, j.note.c_str());
    }
    std::fprintf(stderr,
                 "%zu scenes: %d finished, %d skipped (finished before), %d failed, %d not run; the running "
                 "scenes' resident memory peaked at %.1f MiB together\n",
                 jobs_.size(), finished, skipped, failed, interrupted, static_cast<double>(peak_resident_) / 1048576.0);
    for (const Job& j : jobs_)
      if (j.outcome == Outcome::kFailed) std::fprintf(stderr, "hrad: error: %s: %s\n", j.entry.name.c_str(), j.note.c_str());
    if (g_stop_signal != 0) return 128 + g_stop_signal;
    return failed > 0 ? kExitUsage : kExitOk;
  }

  const BatchArgs& args_;
  const GlobalOptions& global_;
  std::deque<Job> jobs_;  // stable addresses
  int lock_fd_ = -1;
  uint64_t peak_resident_ = 0;  // the running scenes' resident bytes together, sampled every poll
  bool stopping_ = false;
};

}  // namespace

void AddBatchCommand(CLI::App& app, const GlobalOptions& global, CommandList& commands) {
  auto args = std::make_shared<BatchArgs>();
  CLI::App* sub = app.add_subcommand(
      "batch",
      "solve the scenes of a manifest (.json or .csv) or a folder, each in its own process; run it again to skip "
      "what finished and resume what was interrupted");
  sub->add_option("input", args->input,
                  "a folder of scenes, or a manifest: JSON [{\"scene\", \"name\", \"output\", \"options\", "
                  "\"memory\"}, ...] or CSV with a header naming those columns (paths relative to the manifest)")
      ->required();
  sub->add_option("-o,--out", args->folder,
                  "the batch's folder: each scene's lit scene NAME.glb (unless its output says otherwise), "
                  "statistics, log and, while it runs, its store")
      ->required();
  sub->add_option("-j,--jobs", args->jobs, "scenes solved at once")->capture_default_str()->check(CLI::Range(1, 256));
  sub->add_option("--memory", args->memory,
                  "the budget that the running scenes share: a scene with no memory of its own gets this / --jobs, "
                  "and a scene starts only when its budget fits (budgets are the shooting solver's --memory)");
  sub->add_flag("--keep-stores", args->keep_stores, "keep each finished scene's store (its checkpoints)");
  commands.push_back({sub, [args, &global] { return Batch(*args, global).Run(); }});
}

}  // namespace hrad::cli
