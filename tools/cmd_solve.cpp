// hrad solve: radiosity of a scene, with its statistics, image and lit scene.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <initializer_list>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "util/byte_size.h"
#include "util/memory.h"
#include "util/memory_limit.h"
#include "util/path.h"
#include "hierarchy/hierarchy.h"
#include "hrad/solver.h"
#include "output/direct_light.h"
#include "output/lit_scene_writer.h"
#include "render/lit_shader.h"
#include "render/raycast.h"
#include "solver/memory_plan.h"
#include "util/progress.h"
#include "visibility/visibility.h"

namespace hrad::cli {

namespace {

struct SolveArgs {
  std::string scene;
  std::string algorithm = "hrc";
  CLI::Option* algorithm_option = nullptr;  // given on the command line, or the default
  std::string gather = "jacobi";
  std::optional<std::string> memory;        // SIZE, "none" or "auto" (absent: auto)
  std::optional<std::string> memory_limit;  // what auto plans against, instead of what the process may use
  std::optional<std::string> view, boxes_path, iteration_log;
  std::optional<std::string> stats_path, image_path, camera, output_path;
  std::optional<std::string> store, resume;
  double checkpoint_share = 0.1;
  SolverOptions options;
  RenderOptions render;
  float exposure = 1.f;
  int direct_rays = DirectLightOptions{}.rays;  // 0: vertices are their leaves' means
  bool far_shadows = DirectLightOptions{}.far_shadows;
};

nlohmann::ordered_json StatsJson(const SolveStats& s) {
  nlohmann::ordered_json j;
  j["input_polygons"] = s.input_polygons;
  j["mem_init_bytes"] = s.mem_init_bytes;
  j["mem_clusters_bytes"] = s.mem_clusters_bytes;
  j["links"] = s.links;
  j["elements"] = s.elements;
  j["mem_hierarchy_bytes"] = s.mem_hierarchy_bytes;
  j["mem_polygons_bytes"] = s.mem_polygons_bytes;
  j["mem_links_bytes"] = s.mem_links_bytes;
  j["mem_visibility_bytes"] = s.mem_visibility_bytes;
  j["mem_visibility_shared_bytes"] = s.mem_visibility_shared_bytes;
  j["time_s"] = s.time_s;
  j["mem_total_bytes"] = s.mem_total_bytes;
  j["mem_near_field_bytes"] = s.mem_near_field_bytes;
  j["near_field_s"] = s.near_field_s;
  j["texture_nodes"] = s.texture_nodes;
  j["mem_textures_bytes"] = s.mem_textures_bytes;
  j["mem_budget_bytes"] = s.mem_budget_bytes;
  j["mem_resident_peak_bytes"] = s.mem_resident_peak_bytes;
  j["cutoff_depth"] = s.cutoff_depth;
  j["simplified_clusters"] = s.simplified_clusters;
  j["simplified_polygons"] = s.simplified_polygons;
  j["mem_refine_peak_bytes"] = s.mem_refine_peak_bytes;
  j["peak_rss_bytes"] = s.peak_rss_bytes;
  j["load_peak_rss_bytes"] = s.load_peak_rss_bytes;
  j["iterations"] = s.iterations;
  j["rays"] = s.rays;
  j["epsilon"] = s.epsilon;
  j["residual"] = s.residual;
  j["converged"] = s.converged;
  j["diverged"] = s.diverged;
  j["energy_gain"] = s.energy_gain;
  j["absorbed_fraction"] = s.absorbed_fraction;
  j["least_delivery_scale"] = s.least_delivery_scale;
  j["checkpoints"] = s.checkpoints;
  j["resumed_from_iteration"] = s.resumed_from_iteration;
  j["store_pages_written"] = s.store_pages_written;
  j["store_pages_read"] = s.store_pages_read;
  j["store_raw_bytes_written"] = s.store_raw_bytes_written;
  j["store_stored_bytes_written"] = s.store_stored_bytes_written;
  j["store_raw_bytes_read"] = s.store_raw_bytes_read;
  j["store_stored_bytes_read"] = s.store_stored_bytes_read;
  j["store_compression_ratio"] =
      s.store_stored_bytes_written > 0
          ? static_cast<double>(s.store_raw_bytes_written) / static_cast<double>(s.store_stored_bytes_written)
          : 0.0;
  j["store_io_s"] = s.store_io_s;
  j["store_bytes"] = s.store_bytes;
  j["paged_branch_lookups"] = s.paged_branch_lookups;
  j["paged_branch_hits"] = s.paged_branch_hits;
  j["paged_transfers_read"] = s.paged_transfers_read;
  j["paged_branches_written"] = s.paged_branches_written;
  j["paged_full_shots"] = s.paged_full_shots;
  j["paged_log_peak_bytes"] = s.paged_log_peak_bytes;
  j["paged_log_reserve_bytes"] = s.paged_log_reserve_bytes;
  j["paged_textures"] = s.paged_textures;
  j["texture_resident_peak_bytes"] = s.texture_resident_peak_bytes;
  j["texture_chunks_read"] = s.texture_chunks_read;
  j["texture_shot_cache_hits"] = s.texture_shot_cache_hits;
  j["texture_chunks_written"] = s.texture_chunks_written;
  return j;
}

// The time a solve has left, from its residual: each iteration divides it
// by about 1 / r (r, the ratio of the last two residuals) until it is below
// the tolerance, and an iteration takes about the last one's time. Unknown
// (-1) until two residuals have fallen; the standard solver may also wait
// for its refinement to settle, which this does not see.
class SolveEta {
 public:
  explicit SolveEta(double tolerance) : tolerance_(tolerance) {}
  double Update(double residual, double elapsed_s) {
    const double ratio = previous_ > 0.0 && std::isfinite(previous_) ? residual / previous_ : HUGE_VAL;
    const double step = elapsed_s - elapsed_;
    previous_ = residual, elapsed_ = elapsed_s;
    if (!(residual > tolerance_)) return 0.0;
    if (!(ratio > 0.0 && ratio < 1.0) || !std::isfinite(residual)) return -1.0;
    return std::ceil(std::log(tolerance_ / residual) / std::log(ratio)) * step;
  }

 private:
  double tolerance_;
  double previous_ = 0.0, elapsed_ = 0.0;
};

void PrintTable(const SolveStats& s) {
  auto mb = [](uint64_t b) { return static_cast<double>(b) / (1024.0 * 1024.0); };
  std::fprintf(stderr,
               "input polys %llu | meminit %.1f MB | memclust %.1f MB | links %llu | polysub %llu | memhier %.1f MB | "
               "memlink %.1f MB | time %.2f s | memtot %.1f MB | peak RSS %.1f MB | iterations %d | rays %llu\n",
               static_cast<unsigned long long>(s.input_polygons), mb(s.mem_init_bytes), mb(s.mem_clusters_bytes),
               static_cast<unsigned long long>(s.links), static_cast<unsigned long long>(s.elements),
               mb(s.mem_hierarchy_bytes), mb(s.mem_links_bytes), s.time_s, mb(s.mem_total_bytes), mb(s.peak_rss_bytes),
               s.iterations, static_cast<unsigned long long>(s.rays));
}

// Refuses outputs that could only fail after the solve (which may take
// hours): a missing folder, an extension no writer knows.
Status CheckOutputs(const SolveArgs& args) {
  auto check = [](const std::optional<std::string>& path, std::initializer_list<const char*> extensions) {
    if (!path) return Status::Ok();
    bool known = extensions.size() == 0;
    for (const char* e : extensions) known |= HasExtension(*path, e);
    if (!known) return Status::InvalidInput(*path + ": unknown output format");
    std::filesystem::path folder = std::filesystem::path(*path).parent_path();
    if (folder.empty()) folder = ".";
    std::error_code ec;
    if (!std::filesystem::is_directory(folder, ec))
      return Status::InvalidInput(*path + ": the folder " + folder.string() + " does not exist");
    return Status::Ok();
  };
  HRAD_RETURN_IF_ERROR(check(args.output_path, {".glb", ".gltf"}));
  HRAD_RETURN_IF_ERROR(check(args.image_path, {".png", ".pfm"}));
  HRAD_RETURN_IF_ERROR(check(args.boxes_path, {".glb", ".gltf"}));
  if (args.boxes_path && !args.view) return Status::InvalidInput("--boxes needs --view (the clusters it simplifies)");
  HRAD_RETURN_IF_ERROR(check(args.stats_path, {}));
  if (args.iteration_log != "-") HRAD_RETURN_IF_ERROR(check(args.iteration_log, {}));
  return Status::Ok();
}

// The command line without the store's options: what --resume runs again
// (with --resume added), recorded in the store with the folder it ran in.
// `memory`: the budget the run resolved --memory to (bytes, or "none"),
// in place of what the command said: an automatic budget depends on the
// machine, and a resume elsewhere must solve under the same one.
std::string RecordedCommand(const std::vector<std::string>& argv, const std::string& memory) {
  nlohmann::ordered_json argv_json = nlohmann::json::array();
  for (size_t i = 0; i < argv.size(); ++i) {
    const std::string& a = argv[i];
    if (a == "--store" || a == "--resume" || a == "--memory") {
      ++i;  // and its value
      continue;
    }
    if (a.rfind("--store=", 0) == 0 || a.rfind("--resume=", 0) == 0 || a.rfind("--memory=", 0) == 0) continue;
    argv_json.push_back(a);
  }
  argv_json.push_back("--memory");
  argv_json.push_back(memory);
  std::error_code ec;
  nlohmann::ordered_json j;
  j["cwd"] = std::filesystem::current_path(ec).string();
  j["argv"] = argv_json;
  return j.dump();
}

// hrad solve --resume DIR without a scene: runs the command the store
// recorded again, in the folder it ran in, with --resume DIR. Returns only
// on error.
int ResumeRecorded(const std::string& folder) {
  auto info = ReadStoreCheckpoint(folder);
  if (!info.ok()) return ReportError(info.status());
  if (!*info) return ReportError(Status::InvalidInput("store " + folder + ": it holds no checkpoint to resume"));
  const std::string bad = "store " + folder + ": its recorded command cannot be read";
  const nlohmann::json j = nlohmann::json::parse((*info)->command, nullptr, false);
  if (!j.is_object() || !j.contains("cwd") || !j["cwd"].is_string() || !j.contains("argv") || !j["argv"].is_array())
    return ReportError(Status::Corrupt(bad));
  std::error_code ec;
  const std::string absolute = std::filesystem::absolute(folder, ec).string();
  std::vector<std::string> argv{"hrad"};
  for (const auto& a : j["argv"]) {
    if (!a.is_string()) return ReportError(Status::Corrupt(bad));
    argv.push_back(a.get<std::string>());
  }
  argv.insert(argv.end(), {"--resume", absolute});
  if (chdir(j["cwd"].get<std::string>().c_str()) != 0)
    return ReportError(Status::IoError("store " + folder + ": cannot enter the folder the run was started in, " +
                                       j["cwd"].get<std::string>()));
  std::vector<char*> cargv;
  for (std::string& a : argv) cargv.push_back(a.data());
  cargv.push_back(nullptr);
  execv("/proc/self/exe", cargv.data());
  return ReportError(Status::Internal("cannot run hrad again to resume (execv failed)"));
}

// "1.50 GiB", "1.25 MiB" or "3.9 KiB", for messages.
std::string MemorySize(uint64_t bytes) {
  char text[32];
  const double b = static_cast<double>(bytes);
  if (b >= 1073741824.0) {
    std::snprintf(text, sizeof text, "%.2f GiB", b / 1073741824.0);
  } else if (b >= 1048576.0) {
    std::snprintf(text, sizeof text, "%.2f MiB", b / 1048576.0);
  } else {
    std::snprintf(text, sizeof text, "%.1f KiB", b / 1024.0);
  }
  return std::string(text);
}

// What --memory resolved to (solver/memory_plan.h), for the statistics and
// for the command a store records.
struct MemoryChoice {
  std::string plan;      // "given", "none", "auto: in core", "auto: out of core"
  std::string recorded;  // the budget in bytes, or "none"
  MemoryLimit limit;     // what auto planned against (0: none known, or not auto)
  uint64_t in_core_estimate_bytes = 0;
};

// Sets args.options' algorithm and budget from --memory, --memory-limit and
// --algorithm: a size is a budget (the shooting solver's, which an explicit
// --algorithm hrc refuses); none is in core; auto plans (PlanMemory) and
// says so when it leaves core, or refuses a scene that fits nowhere.
Expected<MemoryChoice> ChooseMemory(SolveArgs& args, uint64_t polygons) {
  MemoryChoice choice;
  const bool hrc_given = args.algorithm_option && args.algorithm_option->count() > 0 && args.algorithm == "hrc";
  const std::string memory = args.memory.value_or("auto");
  if (memory == "none") {
    choice.plan = "none";
    choice.recorded = "none";
    return choice;
  }
  if (memory != "auto") {
    if (hrc_given)
      return Status::InvalidInput("--memory needs the shooting solver (the standard solver stores every link): "
                                  "leave out --algorithm hrc, or give --memory none");
    Expected<uint64_t> bytes = ParseByteSize(memory);
    if (!bytes.ok()) return bytes.status();
    args.options.algorithm = Algorithm::kShoot;
    args.options.memory_budget_bytes = *bytes;
    choice.plan = "given";
    choice.recorded = std::to_string(*bytes);
    return choice;
  }
  if (args.resume) {
    // A resume solves under the budget its run chose, whatever this machine
    // has: the store's identity holds it, and another would be refused.
    auto info = ReadStoreCheckpoint(*args.resume);
    if (info.ok() && *info) {
      const nlohmann::json j = nlohmann::json::parse((*info)->command, nullptr, false);
      const nlohmann::json argv = j.is_object() ? j.value("argv", nlohmann::json()) : nlohmann::json();
      for (size_t i = 0; argv.is_array() && i + 1 < argv.size(); ++i) {
        if (argv[i] != "--memory" || !argv[i + 1].is_string() || argv[i + 1] == "auto") continue;
        args.memory = argv[i + 1].get<std::string>();
        Expected<MemoryChoice> recorded = ChooseMemory(args, polygons);
        if (recorded.ok()) recorded->plan = "resumed: " + recorded->plan;
        return recorded;
      }
    }
  }
  if (args.memory_limit) {
    Expected<uint64_t> bytes = ParseByteSize(*args.memory_limit);
    if (!bytes.ok()) return bytes.status();
    choice.limit = {*bytes, "--memory-limit"};
  } else {
    choice.limit = FindMemoryLimit();
  }
  const MemoryPlan plan = PlanMemory(polygons, args.options.epsilon, args.options.algorithm, choice.limit.bytes);
  choice.in_core_estimate_bytes = plan.in_core_bytes;
  const std::string limit_text = MemorySize(choice.limit.bytes) + " (" + choice.limit.source + ")";
  const std::string need_text = std::to_string(polygons) + " polygons solved in core need about " +
                                MemorySize(plan.in_core_bytes) + ", more than the " + limit_text +
                                " this process may use";
  choice.plan = "auto: in core";
  choice.recorded = "none";
  switch (plan.kind) {
    case MemoryPlan::Kind::kInCore:
      break;
    case MemoryPlan::Kind::kTooLarge:
      if (hrc_given) {
        Warn(args.scene + ": " + need_text + "; the solve may be killed");
        break;
      }
      return Status::InvalidInput(args.scene + ": " + need_text + ", and out of core they need at least " +
                                  MemorySize(plan.least_limit_bytes) +
                                  " (the visibility structure and what a solve holds before any link); "
                                  "give it more memory, or --memory none to try in core");
    case MemoryPlan::Kind::kOutOfCore:
      if (hrc_given) {
        Warn(args.scene + ": " + need_text + "; the solve may be killed (without --algorithm hrc it is solved "
                          "out of core)");
        break;
      }
      args.options.algorithm = Algorithm::kShoot;
      args.options.memory_budget_bytes = plan.budget_bytes;
      choice.plan = "auto: out of core";
      choice.recorded = std::to_string(plan.budget_bytes);
      std::fprintf(stderr, "hrad: note: %s: %s: solving out of core, --memory %s (--memory none solves in core)\n",
                   args.scene.c_str(), need_text.c_str(), MemorySize(plan.budget_bytes).c_str());
      break;
  }
  return choice;
}

int RunSolve(SolveArgs& args, const GlobalOptions& global) {
  if (args.resume && args.scene.empty()) return ResumeRecorded(*args.resume);
  if (args.scene.empty()) return ReportError(Status::InvalidInput("solve: a scene is required (or --resume DIR)"));
  if (args.store && args.resume)
    return ReportError(Status::InvalidInput("--store and --resume name the store twice: give one"));
  if (Status st = CheckOutputs(args); !st.ok()) return ReportError(st);
  Expected<Scene> scene = LoadSceneWithPolygons(args.scene, global);
  if (!scene.ok()) return ReportError(scene.status());
  args.options.gather = args.gather == "gauss-seidel" ? GatherMethod::kGaussSeidel : GatherMethod::kJacobi;
  args.options.algorithm = args.algorithm == "shoot" ? Algorithm::kShoot : Algorithm::kHrc;
  Expected<MemoryChoice> memory = ChooseMemory(args, scene->polygon_count());
  if (!memory.ok()) return ReportError(memory.status());

  if (args.view) {
    if (args.options.algorithm != Algorithm::kShoot)
      return ReportError(Status::InvalidInput("--view needs --algorithm shoot (cluster simplification, doc/shooting.md)"));
    const std::optional<std::string> spec = *args.view == "scene" ? std::nullopt : args.view;
    Expected<Camera> view = ChooseCamera(*scene, args.scene, spec, "--view");
    if (!view.ok()) return ReportError(view.status());
    args.options.simplify_view = *view;
    args.options.simplify_height = args.render.height;
  }

  // The number of iterations is not known in advance: a counter with the
  // iteration's links and residual, not a percentage.
  Progress progress("solving", 0, global.ProgressEnabled());
  SolveCallbacks callbacks;
  std::ofstream log_file;
  std::ostream* log = nullptr;  // "-": standard output, for farm tooling (the table goes to stderr)
  if (args.iteration_log == "-") {
    log = &std::cout;
  } else if (args.iteration_log) {
    // A resumed run adds to the log of the runs before it.
    log_file.open(*args.iteration_log, args.resume ? std::ios::app : std::ios::trunc);
    if (!log_file) return ReportError(Status::IoError(*args.iteration_log + ": cannot write the iteration log"));
    log = &log_file;
  }
  SolveEta eta(args.options.tolerance);
  callbacks.on_iteration = [&](const IterationReport& r) {
    if (log) {
      nlohmann::ordered_json j;
      j["iteration"] = r.iteration;
      j["links"] = r.links;
      j["links_refined"] = r.links_refined;
      j["rays"] = r.rays;
      j["residual"] = r.residual;
      j["elapsed_s"] = r.elapsed_s;
      j["resident_bytes"] = r.resident_bytes;
      // A store's figures: the checkpoints' (--store), or the radiosity
      // textures' when they page (--memory).
      if (args.store || args.resume || r.store_pages_written + r.store_pages_read > 0) {
        j["store_bytes"] = r.store_bytes;
        j["store_pages_written"] = r.store_pages_written;
        j["store_pages_read"] = r.store_pages_read;
        j["store_raw_bytes_written"] = r.store_raw_bytes_written;
        j["store_stored_bytes_written"] = r.store_stored_bytes_written;
        j["store_compression_ratio"] = r.store_stored_bytes_written > 0
                                           ? static_cast<double>(r.store_raw_bytes_written) /
                                                 static_cast<double>(r.store_stored_bytes_written)
                                           : 0.0;
        j["store_io_s"] = r.store_io_s;
      }
      *log << j.dump() << "\n" << std::flush;
    }
    char detail[160];
    int n = std::snprintf(detail, sizeof detail, "it %d links %llu (+%llu refined) residual %.2e", r.iteration,
                          static_cast<unsigned long long>(r.links), static_cast<unsigned long long>(r.links_refined),
                          r.residual);
    if (r.resident_bytes > 0 && n > 0 && static_cast<size_t>(n) < sizeof detail)
      n += std::snprintf(detail + n, sizeof detail - static_cast<size_t>(n), " resident %.1f MiB",
                         static_cast<double>(r.resident_bytes) / 1048576.0);
    if ((args.store || args.resume) && n > 0 && static_cast<size_t>(n) < sizeof detail)
      n += std::snprintf(detail + n, sizeof detail - static_cast<size_t>(n), " store %.1f MiB",
                         static_cast<double>(r.store_bytes) / 1048576.0);
    const double left = eta.Update(r.residual, r.elapsed_s);
    if (left >= 0.0 && n > 0 && static_cast<size_t>(n) < sizeof detail)
      std::snprintf(detail + n, sizeof detail - static_cast<size_t>(n), " ETA %.0fs", left);
    progress.Update(static_cast<uint64_t>(r.iteration), detail);
  };
  CheckpointOptions checkpoint;
  if (args.store || args.resume) {
    checkpoint.store = args.resume ? *args.resume : *args.store;
    checkpoint.resume = args.resume.has_value();
    checkpoint.command = RecordedCommand(global.argv, memory->recorded);
    checkpoint.max_time_share = args.checkpoint_share;
  }
  // The near field serves the lit scene alone: without one, the links are
  // freed at the solve's end as before, and nothing is built for it.
  if (!args.output_path && !args.image_path) args.options.near_field = false;
  SolveStats stats;
  auto solution = Solve(*scene, args.options, &stats, callbacks, checkpoint);
  progress.Finish();
  if (!solution.ok()) return ReportError(solution.status());
  PrintTable(stats);
  // A farm reads exit codes and logs: a result that did not converge says so
  // (the lit scene is still written, as far as it got).
  const std::string remedy =
      args.options.algorithm == Algorithm::kShoot ? "--algorithm hrc --leaf-correction" : "--leaf-correction";
  if (stats.diverged) {
    Warn(args.scene + ": the solve diverged after " + std::to_string(stats.iterations) +
         " iterations (its change kept growing, or it held half again the light any scene can: transfers that "
         "gain energy in a closed scene of reflectance near 1); the result is too bright, try " +
         remedy);
  }
  if (stats.energy_gain > 0.02) {
    char gain[32];
    std::snprintf(gain, sizeof gain, "%.1f%%", 100.0 * stats.energy_gain);
    Warn(args.scene + ": the solution holds " + gain +
         " more light than the scene can (emitted power / (1 - largest reflectance)): its transfers gain energy, "
         "and the result is at least that much too bright; try " +
         remedy);
  }
  if (!stats.diverged && !stats.converged) {
    char residual[64];
    std::snprintf(residual, sizeof residual, "%.3g", stats.residual);
    Warn(args.scene + ": not converged after " + std::to_string(stats.iterations) +
         " iterations (--max-iterations): the remaining change is estimated at " + residual +
         " of the radiosity, above --tolerance");
  }
  if (!stats.paging_failure.empty())
    Warn("paging stopped after a store failure, what was to leave memory stayed (the result is the same): " +
         stats.paging_failure);
  if (stats.mem_budget_bytes > 0 &&
      static_cast<double>(stats.mem_resident_peak_bytes) > 1.1 * static_cast<double>(stats.mem_budget_bytes)) {
    // The hierarchy cannot shrink below its input polygons' records, and the
    // links used on the fly need room: a budget this close to the floor
    // cannot be held, and the textures it starves cost accuracy (SH at
    // 6 MiB: 1.18x the budget, RMS 0.542 against 0.443 at 8 MiB).
    std::fprintf(stderr,
                 "hrad: warning: --memory %s was exceeded: links, hierarchy and clusters reached %s (%.0f%% over), "
                 "and the subdivision it starved may cost accuracy; the input polygons' records alone are %s\n",
                 MemorySize(stats.mem_budget_bytes).c_str(), MemorySize(stats.mem_resident_peak_bytes).c_str(),
                 100.0 * (static_cast<double>(stats.mem_resident_peak_bytes) /
                              static_cast<double>(stats.mem_budget_bytes) -
                          1.0),
                 MemorySize(stats.mem_polygons_bytes).c_str());
  }
  if (stats.mem_budget_bytes > 0) {
    // What --memory does not cover: said, so that a run sized by its budget
    // is not surprised by its peak (doc/storage.md, "What the budget covers").
    const uint64_t outside = stats.mem_visibility_bytes + stats.mem_visibility_shared_bytes;
    if (4 * outside > stats.mem_budget_bytes) {
      std::fprintf(stderr,
                   "hrad: note: --memory %s caps everything resident but the visibility structure: Embree's "
                   "BVH (%s) and the scene's positions and indices that it reads in place (%s), %s more; peak "
                   "RSS %s\n",
                   MemorySize(stats.mem_budget_bytes).c_str(), MemorySize(stats.mem_visibility_bytes).c_str(),
                   MemorySize(stats.mem_visibility_shared_bytes).c_str(), MemorySize(outside).c_str(),
                   MemorySize(stats.peak_rss_bytes).c_str());
    }
  }

  // The lit scene's vertices get their own direct light (output/direct_light.h),
  // against a visibility structure of their own: the solve's is gone.
  std::unique_ptr<Visibility> output_visibility;
  std::unique_ptr<Hierarchy> occluders;
  std::unique_ptr<DirectLight> direct;
  if (args.direct_rays > 0 && (args.output_path || args.image_path)) {
    ReturnFreeMemory();  // the solve's links and clusters, before Embree maps its build
    auto visibility = Visibility::Build(*scene);
    if (!visibility.ok()) return ReportError(visibility.status());
    output_visibility = std::move(*visibility);
    DirectLightOptions o;
    o.rays = args.direct_rays;
    o.far_shadows = args.far_shadows;
    o.seed = args.options.seed;
    // In core, clusters over the polygons prove some emitters' shafts
    // empty, and their rays are not cast (DirectLight::ClearMask; about 30
    // bytes a polygon). Under --memory the output keeps to the budget.
    if (args.options.memory_budget_bytes == 0) {
      occluders = std::make_unique<Hierarchy>(*scene);
      o.occluders = occluders.get();
    }
    direct = std::make_unique<DirectLight>(*scene, *output_visibility, o);
  }
  nlohmann::ordered_json stats_json = StatsJson(stats);
  stats_json["memory_plan"] = memory->plan;
  stats_json["memory_limit_bytes"] = memory->limit.bytes;
  stats_json["memory_limit_source"] = memory->limit.source;
  stats_json["memory_in_core_estimate_bytes"] = memory->in_core_estimate_bytes;
  // The picture is of the lit scene as written (below), so --image alone
  // writes it too, to a temporary file beside the image; output_s is the
  // lit scene's writing, with or without -o.
  std::optional<std::string> lit_path = args.output_path;
  if (!lit_path && args.image_path) lit_path = *args.image_path + ".lit.tmp.glb";
  // The temporary one goes on every way out, an error's included.
  struct RemoveTemporary {
    std::string path;
    ~RemoveTemporary() {
      std::error_code ignored;
      if (!path.empty()) std::filesystem::remove(path, ignored);
    }
  } temporary{args.output_path || !lit_path ? std::string() : *lit_path};
  if (lit_path) {
    const auto start = std::chrono::steady_clock::now();
    if (Status st = WriteLitScene(*scene, **solution, *lit_path, LitChunkPolygons(args.options.memory_budget_bytes),
                                  direct.get());
        !st.ok())
      return ReportError(st);
    stats_json["output_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    stats_json["output_direct_rays"] = direct ? direct->rays() : 0;
    // peak_rss_bytes is the solve's (at its end); this one is the
    // process's with the output written: more only where the output
    // raised it.
    stats_json["output_peak_rss_bytes"] = PeakRssBytes();
  }
  if (args.stats_path) {
    std::ofstream out(*args.stats_path);
    out << stats_json.dump(2) << "\n";
    if (!out) return ReportError(Status::IoError(*args.stats_path + ": cannot write statistics"));
  }
  if (args.boxes_path) {
    if (Status st = WriteSimplifiedClusters(*scene, **solution, *args.boxes_path); !st.ok()) return ReportError(st);
  }
  if (args.image_path) {
    Expected<Camera> camera = ChooseCamera(*scene, args.scene, args.camera);
    if (!camera.ok()) return ReportError(camera.status());
    // The lit scene's vertex radiosity interpolated across each polygon:
    // what hrad render shows and hrad compare scores, not one flat block an
    // element.
    direct.reset();
    output_visibility.reset();
    solution->reset();  // its memory, before the lit scene is read
    std::vector<glm::vec3> radiosity;
    Expected<Scene> lit = LoadSceneForCommand(*lit_path, global, &radiosity);
    if (!lit.ok()) return ReportError(lit.status());
    auto visibility = Visibility::Build(*lit);
    if (!visibility.ok()) return ReportError(visibility.status());
    Image image = RenderView(**visibility, *camera, args.render, LitShader(*lit, radiosity, camera->eye));
    if (Status st = WriteImage(image, *args.image_path, args.exposure); !st.ok()) return ReportError(st);
  }
  return kExitOk;
}

}  // namespace

void AddSolveCommand(CLI::App& app, const GlobalOptions& global, CommandList& commands) {
  auto args = std::make_shared<SolveArgs>();
  CLI::App* sub = app.add_subcommand("solve", "compute the radiosity of a scene");
  sub->add_option("scene", args->scene, "scene file (.glb, .gltf or .mgf); not needed with --resume");
  args->algorithm_option = sub->add_option("--algorithm", args->algorithm,
                  "hrc: standard hierarchical radiosity with clustering; shoot: memory-controlled shooting with a "
                  "link hierarchy and radiosity textures (doc/shooting.md)")
      ->check(CLI::IsMember({"hrc", "shoot"}))
      ->capture_default_str();
  sub->add_option("--memory", args->memory,
                  "SIZE (e.g. 512MiB, 2GiB): solve out of core under this budget, which caps everything resident "
                  "but the visibility structure (the shooting solver; doc/storage.md); none: in core whatever "
                  "the scene takes; auto (the default): in core where the scene's in-core solve fits the memory "
                  "this process may use (its cgroup's limit, its address-space limit, the machine's available "
                  "memory), else out of core under the budget that memory leaves");
  sub->add_option("--memory-limit", args->memory_limit,
                  "--memory auto: plan against this much memory (e.g. 8GiB) instead of what the process may use");
  sub->add_flag("--no-page-branches", [args](int64_t) { args->options.page_branches = false; },
                "shoot --memory: evaluate the links below the cut-off again every shot instead of reading back "
                "the last shot's transfers from a log on disk (the log takes 1/32 of the budget; doc/storage.md, "
                "\"Link branches\")");
  sub->add_flag("--page-branches", args->options.page_branches, "shoot --memory: the default (see --no-page-branches)");
  sub->add_flag("--no-page-textures", [args](int64_t) { args->options.page_textures = false; },
                "shoot --memory: keep every polygon's radiosity texture in memory (and in the budget) instead of "
                "paging chunks of them to a store (doc/storage.md, \"Radiosity textures\")");
  sub->add_flag("--keep-subdivision", [args](int64_t) { args->options.texture_replacement = false; },
                "shoot: keep polygons' subdivision instead of replacing it by radiosity textures");
  sub->add_option("--view", args->view,
                  "shoot: simplify clusters smaller than --view-pixels in this view (a camera as for --camera, or "
                  "'scene' for the scene's first camera; pixels of --height)");
  sub->add_option("--view-pixels", args->options.simplify_pixels,
                  "shoot --view: clusters projecting to fewer pixels than this become volumetric points")
      ->capture_default_str()
      ->check(FinitePositive());
  sub->add_option("--boxes", args->boxes_path,
                  "shoot --view: write the simplified clusters as shaded bounding boxes (.glb or .gltf)");
  sub->add_option("--epsilon", args->options.epsilon,
                  "BFA refinement threshold, relative to the emitted power")
      ->capture_default_str()
      ->check(FinitePositive());
  sub->add_flag("--global-epsilon", [args](int64_t) { args->options.local_epsilon = false; },
                "one refinement threshold for the whole scene (the paper's BFA: epsilon x the emitted power), "
                "instead of epsilon x the power of the smallest cluster holding both ends of a link, which refines "
                "a room the same however large the hall around it (doc/solver.md)");
  sub->add_option("--variation-tolerance", args->options.variation_tolerance,
                  "receiver-relative refinement on the spread of F (0: pure BFA)")
      ->capture_default_str()
      ->check(FiniteNonNegative());
  sub->add_option("--partial-visibility", args->options.partial_visibility_weight,
                  "standard solver: how many times a link split from one whose occlusion rays were partly blocked "
                  "counts in the refinement's power test, a shadow's edge across it (1: plain BFA; doc/solver.md)")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 1e6));
  sub->add_flag("--leaf-correction", args->options.leaf_correction,
               "correct inherited irradiance by each leaf's own kernel: energy-conserving in bright closed "
               "scenes, 3-5x slower (doc/solver.md)");
  sub->add_flag("--level-sums", args->options.level_sums,
               "standard solver: level the coefficient sums of each polygon's closed leaves to the polygon's mean "
               "(exact in a closed furnace at about the plain solve's time; darker than plain in bright rooms with "
               "objects, doc/solver.md)");
  sub->add_flag("--no-conserve-delivery", [args](int64_t) { args->options.conserve_delivery = false; },
                "deliver what the transfers estimate even where an iteration delivers more light than it sent "
                "(closed bright scenes then gain energy; doc/solver.md)");
  sub->add_flag("--no-near-field", [args](int64_t) { args->options.near_field = false; },
                "standard solver: the lit scene's vertices take their leaves' means of what near surfaces send, "
                "and the solve's links are freed before the output (solver/near_field.h, doc/gltf.md)");
  sub->add_option("--min-area", args->options.min_element_area,
                  "smallest element area in m^2, beside 1e-4 x the squared size of the cluster holding a link's two ends "
                  "(0: the visibility offset squared, what an occlusion ray resolves)")
      ->capture_default_str()
      ->check(FiniteNonNegative());
  sub->add_option("--max-depth", args->options.max_subdivision_depth,
                  "no element below its polygon's area x 4^-depth (0: no limit)")
      ->capture_default_str()
      ->check(CLI::Range(0, 30));
  sub->add_option("--visibility-samples", args->options.visibility_samples, "occlusion rays per link")
      ->capture_default_str()
      ->check(CLI::Range(0, 64));
  sub->add_option("--gather", args->gather, "jacobi or gauss-seidel")
      ->check(CLI::IsMember({"jacobi", "gauss-seidel"}))
      ->capture_default_str();
  sub->add_option("--tolerance", args->options.tolerance,
                  "stop when the light still to come (estimated from the fall of each iteration's change) is "
                  "below this fraction of the radiosity's power (doc/solver.md, Stopping)")
      ->capture_default_str()
      ->check(FiniteNonNegative());
  sub->add_option("--max-iterations", args->options.max_iterations, "iteration limit")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000000));
  sub->add_option("--seed", args->options.seed, "seed of the visibility samples")->capture_default_str();
  sub->add_option("--store", args->store,
                  "keep checkpoints in this folder (an LMDB store, made if missing): the solver state is committed "
                  "after iterations, so that a killed run continues with --resume (doc/storage.md)");
  sub->add_option("--resume", args->resume,
                  "continue the run whose store is this folder from its last checkpoint; without a scene, the "
                  "command the store recorded is run again in the folder it was started in");
  sub->add_option("--checkpoint-share", args->checkpoint_share,
                  "the most of the solve's time that checkpoints may take (0: after every iteration)")
      ->capture_default_str()
      ->check(FiniteIn(0.0, 0.9, "a number in [0, 0.9]"));
  sub->add_option("--direct-rays", args->direct_rays,
                  "the lit scene's vertices (-o, --image) get their own direct light, gathered again there with "
                  "this many shadow rays an emitter, in place of their leaves' mean of it; 0: the leaves' mean")
      ->capture_default_str()
      ->check(CLI::Range(0, 4096));
  sub->add_flag("--no-far-shadows", [args](int64_t) { args->far_shadows = false; },
                "the lit scene's vertices keep their leaves' light from far surfaces where something nearer than "
                "a leaf shadows them (a shelf's board over the floor; default: darkened by their openness, with "
                "the standard solver's near field)");
  sub->add_option("--stats", args->stats_path, "write the statistics as JSON");
  sub->add_option("--iteration-log", args->iteration_log,
                  "write one JSON line per iteration (links, rays, residual, elapsed time, resident bytes); - for "
                  "standard output");
  sub->add_option("-o,--output", args->output_path,
                  "write the lit scene (.glb or .gltf; per-vertex _RADIOSITY and COLOR_0, doc/gltf.md)");
  sub->add_option("--image", args->image_path,
                  "render the solution (.png tone-mapped, .pfm linear): the lit scene as -o writes it, its vertex "
                  "radiosity interpolated across each polygon");
  sub->add_option("--camera", args->camera, "camera for --image (see hrad render --help)");
  sub->add_option("--width", args->render.width, "image width")->capture_default_str()->check(CLI::Range(1, 16384));
  sub->add_option("--height", args->render.height, "image height")->capture_default_str()->check(CLI::Range(1, 16384));
  sub->add_option("--exposure", args->exposure, "scale before tone mapping (PNG)")
      ->capture_default_str()
      ->check(FinitePositive());
  commands.push_back({sub, [args, &global] { return RunSolve(*args, global); }});
}

}  // namespace hrad::cli
