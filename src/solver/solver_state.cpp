// The two solvers' state as a byte stream (util/state_archive.h), for
// checkpoints: each solver's Archive() lists every member that outlives an
// iteration, once, for writing and for reading. A member added to a solver
// and not listed here makes a resumed solve differ from an uninterrupted
// one; tests/solver/checkpoint_test.cpp compares them bit for bit.
#include <cstring>

#include "solver/hrc_solver.h"
#include "solver/shooting_solver.h"

namespace hrad {

namespace {

constexpr uint32_t kShootingMagic = 0x53484F54u;  // "SHOT"
constexpr uint32_t kHrcMagic = 0x48524353u;       // "HRCS"

// The record layouts both streams copy as they are.
uint64_t RecordLayout() {
  const uint64_t sizes[] = {sizeof(ElementNode), sizeof(HierLink), sizeof(Link), sizeof(glm::vec3),
                            sizeof(DirectionalIrradiance), sizeof(NodeId), sizeof(void*),
                            sizeof(RunProgress)};
  return LayoutFingerprint(sizes);
}

template <class Ar>
void ArchiveProgress(Ar& ar, RunProgress& p) {
  ar.Tag(0x52554E50u);  // "RUNP"
  ar(p.iterations);
  ar(p.converged);
  ar(p.finished);
  ar(p.previous);
  ar(p.previous_ratio);
  ar(p.rising);
  ar(p.total);
  ar(p.residual);
  // Not elapsed_s: a timing, not state (two runs to the same iteration
  // save the same bytes); the checkpoint's header records it.
}

// The stream's head: which solver, which record layout.
template <class Ar>
void ArchiveHead(Ar& ar, uint32_t magic) {
  uint32_t seen = magic;
  uint64_t layout = RecordLayout();
  ar(seen);
  ar(layout);
  if constexpr (Ar::kLoading) {
    if (ar.status().ok() && seen != magic) ar.Fail("the checkpoint is another solver's");
    if (ar.status().ok() && layout != RecordLayout()) ar.Fail("the checkpoint was written by a build with other record layouts");
  }
}

}  // namespace

// ---- shooting -------------------------------------------------------------

template <class Ar>
void ShootingSolver::Archive(Ar& ar) {
  ArchiveHead(ar, kShootingMagic);
  ArchiveProgress(ar, run_);
  hierarchy_.Archive(ar);
  textures_.Archive(ar);
  links_.Archive(ar);
  cache_.Archive(ar);
  ar.Tag(0x534F4C56u);  // "SOLV"
  uint32_t polygons = polygons_;
  ar(polygons);
  ar(root_link_);
  ar.Vector(visit_);
  ar.Vector(kept_);
  ar.Vector(cost_);
  ar.Vector(emitter_seen_);
  ar.Vector(element_texture_);
  ar.Vector(refs_);
  ar.Vector(cluster_b_);
  ar.Vector(cluster_u_);
  ar.Vector(self_transfer_);
  ar.Vector(simplified_);
  ar.Vector(outermost_simplified_);
  ar(simplified_polygons_);
  ar(iteration_);
  ar(max_delta_);
  ar(reflected_power_);
  ar(shot_before_);
  ar(shot_last_);
  ar(to_come_);
  ar(shot_ratio_);
  delivery_.Archive(ar);
  ar(cutoff_);
  ar(min_cutoff_);
  ar.Vector(demand_);
  ar.Vector(last_demand_);
  ar(live_peak_);
  ar(transient_links_);
  ar(rays_);
  ar(overlap_gathers_);
  ar(resident_peak_);
  // Scratch: only its capacities, which the budget counts.
  ar.Capacity(scratch_todo_);
  ar.Capacity(scratch_cost_);
  ar.Capacity(scratch_receiver_seen_);
  ar.Capacity(scratch_mirrored_);
  uint64_t buckets = scratch_batch_.slot_count();
  ar(buckets);
  ar.Tag(0x454E4453u);  // "ENDS"
  if constexpr (Ar::kLoading) {
    if (!ar.status().ok()) return;
    const size_t nc = hierarchy_.cluster_count();
    if (polygons != polygons_ || cluster_b_.size() != (options_.simplify_view ? nc : 0) || cluster_u_.size() != nc ||
        self_transfer_.size() != nc ||
        element_texture_.size() + polygons_ != hierarchy_.element_count() ||
        refs_.size() != element_texture_.size() || visit_.size() > links_.slot_count() ||
        kept_.size() != visit_.size() || cost_.size() > links_.slot_count() ||
        emitter_seen_.size() != cost_.size() || root_link_ >= links_.slot_count() ||
        buckets > (uint64_t{1} << 32) || (buckets & (buckets - 1)) != 0) {
      ar.Fail("the shooting solver's arrays do not match its scene");
      return;
    }
    scratch_batch_.Reserve(static_cast<size_t>(buckets));
  }
}

Status ShootingSolver::SaveState(ByteSink& sink) { return WriteState(*this, sink); }

Status ShootingSolver::LoadState(ByteSource& source) {
  HRAD_RETURN_IF_ERROR(ReadState(*this, source, "shooting solver's state"));
  if (std::string fault = CheckLinkHierarchy(); !fault.empty())
    return Status::Corrupt("solver state: the link hierarchy read back is inconsistent: " + fault);
  return Status::Ok();
}

// ---- standard -------------------------------------------------------------

template <class Ar>
void HrcSolver::Archive(Ar& ar) {
  ArchiveHead(ar, kHrcMagic);
  ArchiveProgress(ar, run_);
  hierarchy_.Archive(ar);
  ar.Tag(0x53544154u);  // "STAT"
  ar.Vector(state_.element_radiosity);
  ar.Vector(state_.element_irradiance);
  ar.Vector(state_.element_correction);
  ar.Vector(state_.cluster_radiosity);
  ar.Vector(state_.cluster_first);
  ar.Vector(state_.cluster_irradiance);
  ar.Vector(links_);
  ar.Vector(element_link_first_);
  ar.Vector(element_link_arrivals_);
  ar(rays_);
  ar(refine_peak_bytes_);
  ar(delivery_scale_);
  ar(least_delivery_scale_);
  if (options_.level_sums) {  // only then: the options' fingerprint tells a reader which layout it has
    ar.Tag(0x4C45564Cu);  // "LEVL"
    ar.Vector(coverage_);
    ar.Vector(leaf_scale_);
  }
  ar.Tag(0x454E4453u);  // "ENDS"
  if constexpr (Ar::kLoading) {
    if (!ar.status().ok()) return;
    const size_t ne = hierarchy_.element_count(), nc = hierarchy_.cluster_count();
    bool ok = state_.element_radiosity.size() == ne && state_.element_irradiance.size() == ne &&
              state_.element_correction.size() == ne && state_.cluster_radiosity.size() == nc;
    if (options_.level_sums) ok = ok && coverage_.size() == ne && leaf_scale_.size() == ne;
    for (const Link& l : links_) {
      auto valid = [&](NodeId n) { return n.is_cluster() ? n.index() < nc : n.index() < ne; };
      ok = ok && valid(l.a) && valid(l.b);
    }
    if (!ok) ar.Fail("the standard solver's arrays do not match its scene");
  }
}

Status HrcSolver::SaveState(ByteSink& sink) { return WriteState(*this, sink); }

Status HrcSolver::LoadState(ByteSource& source) { return ReadState(*this, source, "standard solver's state"); }

}  // namespace hrad
