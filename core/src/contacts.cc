// ODE nested-space contact detection with a Verlet skin.
#include "contacts.h"

#include <ode/ode.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "integrator.h"
#include "myodem/plugin.h"
#include "ode_bridge.h"

namespace myodem {

namespace {
Index geom_index(dGeomID g) {
  return static_cast<Index>(reinterpret_cast<std::uintptr_t>(dGeomGetData(g)));
}

void near_pair(void* data, dGeomID a, dGeomID b) { static_cast<OdeContacts*>(data)->on_pair(a, b); }
void near_block(void* data, dGeomID a, dGeomID b) { static_cast<OdeContacts*>(data)->on_block_pair(a, b); }
void near_local_block(void* data, dGeomID a, dGeomID b) { static_cast<OdeContacts*>(data)->on_local_block(a, b); }
void near_group(void* data, dGeomID a, dGeomID b) { static_cast<OdeContacts*>(data)->on_group_pair(a, b); }

// a group of blocks is a simple space of sublevel 1 in the top space; a
// block, of sublevel 0 in its group, holds the geoms
constexpr int kGroupSublevel = 1;

bool boxes_overlap(const dReal* a, const dReal* b) {
  return a[0] <= b[1] && b[0] <= a[1] && a[2] <= b[3] && b[2] <= a[3] && a[4] <= b[5] && b[4] <= a[5];
}
}  // namespace

OdeContacts::OdeContacts(std::size_t block_size) : block_size_(std::max<std::size_t>(block_size, 1)) {
  ensure_ode_initialised();
}

OdeContacts::~OdeContacts() { destroy(); }

void OdeContacts::destroy() {
  if (top_) dSpaceDestroy(top_);  // cleanup mode destroys blocks and geoms
  top_ = nullptr;
  if (probe_) dGeomDestroy(probe_);
  probe_ = nullptr;
  blocks_.clear();
  groups_.clear();
  geoms_.clear();
}

void OdeContacts::require(double skin_m) {
  if (skin_m > skin_) skin_ = skin_m;
  all_elements_ = true;
  stale_ = true;  // the spaces are rebuilt at the next refresh
}

void OdeContacts::require(double skin_m, std::span<const Index> members) {
  if (skin_m > skin_) skin_ = skin_m;
  requested_.insert(requested_.end(), members.begin(), members.end());
  stale_ = true;
}

void OdeContacts::build(const Model& model) {
  destroy();
  model_ = &model;
  const State& s = model.state();
  const std::size_t n = s.size();
  // the elements ODE sees: all, or the union of the requested sets
  members_.clear();
  if (all_elements_ || requested_.empty()) {
    members_.resize(n);
    for (std::size_t i = 0; i < n; ++i) members_[i] = static_cast<Index>(i);
  } else {
    members_ = requested_;
    std::sort(members_.begin(), members_.end());
    members_.erase(std::unique(members_.begin(), members_.end()), members_.end());
  }
  // bonded pairs are never contact candidates
  // (each element's bonded neighbours, sorted: one cache line or two a
  // lookup, where a hash set of a million pairs missed the cache every time)
  bond_offset_.assign(n + 1, 0);
  for (const auto& name : model.bond_family_names()) {
    const BondFamily& f = model.find_bond_family(name);
    for (std::size_t b = 0; b < f.size(); ++b) {
      ++bond_offset_[f.first[b] + 1];
      ++bond_offset_[f.second[b] + 1];
    }
  }
  for (std::size_t i = 0; i < n; ++i) bond_offset_[i + 1] += bond_offset_[i];
  bond_neighbor_.resize(bond_offset_[n]);
  {
    std::vector<std::size_t> fill(bond_offset_.begin(), bond_offset_.end() - 1);
    for (const auto& name : model.bond_family_names()) {
      const BondFamily& f = model.find_bond_family(name);
      for (std::size_t b = 0; b < f.size(); ++b) {
        bond_neighbor_[fill[f.first[b]]++] = f.second[b];
        bond_neighbor_[fill[f.second[b]]++] = f.first[b];
      }
    }
  }
  for (std::size_t i = 0; i < n; ++i)
    std::sort(bond_neighbor_.begin() + static_cast<std::ptrdiff_t>(bond_offset_[i]),
              bond_neighbor_.begin() + static_cast<std::ptrdiff_t>(bond_offset_[i + 1]));
  // blocks: a grid of cells over the bounding box, about block_size
  // elements a cell on average
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (Index i : members_) {
    const double p[3] = {s.px[i], s.py[i], s.pz[i]};
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], p[k]);
      hi[k] = std::max(hi[k], p[k]);
    }
  }
  double max_radius = 0.0;
  for (Index i : members_) max_radius = std::max(max_radius, s.radius[i]);
  const double wanted_blocks = std::max(1.0, static_cast<double>(members_.size()) / static_cast<double>(block_size_));
  double extent[3];
  double volume = 1.0;
  for (int k = 0; k < 3; ++k) {
    extent[k] = std::max(hi[k] - lo[k], 2.0 * max_radius + skin_);  // > 0: a flat or one-point set too
    volume *= extent[k];
  }
  // cubic cells of about block_size members each: the cell is shrunk
  // until about wanted_blocks of them hold members (a slanted or thin
  // model leaves most of its bounding box empty)
  int cells[3];
  auto cell_of = [&](Index i, double size, int* c) {
    const double p[3] = {s.px[i], s.py[i], s.pz[i]};
    for (int k = 0; k < 3; ++k) {  // clamped before the cast (a NaN position: cell 0)
      const double v = (p[k] - lo[k]) / size;
      c[k] = v > 0.0 ? static_cast<int>(std::min(v, static_cast<double>(cells[k] - 1))) : 0;
    }
  };
  auto occupied = [&](double size, int group) {  // cells (of group^3 cells) holding members
    int dims[3];
    for (int k = 0; k < 3; ++k) dims[k] = (cells[k] + group - 1) / group;
    std::vector<std::uint8_t> used(static_cast<std::size_t>(dims[0]) * dims[1] * dims[2], 0);
    std::size_t count = 0;
    for (Index i : members_) {
      int c[3];
      cell_of(i, size, c);
      const std::size_t id =
          (static_cast<std::size_t>(c[2] / group) * dims[1] + c[1] / group) * dims[0] + c[0] / group;
      count += used[id] == 0;
      used[id] = 1;
    }
    return count;
  };
  auto set_cells = [&](double size) {
    for (int k = 0; k < 3; ++k) cells[k] = std::max(1, static_cast<int>(std::ceil(extent[k] / size)));
  };
  double cell = std::cbrt(volume / wanted_blocks);
  set_cells(cell);
  for (int round = 0; round < 4; ++round) {
    const double used = static_cast<double>(occupied(cell, 1));
    if (used > 0.8 * wanted_blocks) break;  // within 20%
    const double finer = cell * std::cbrt(used / wanted_blocks);
    double count = 1.0;  // the finer grid's cells: at most 8 a member
    for (int k = 0; k < 3; ++k) count *= std::max(1.0, std::ceil(extent[k] / finer));
    if (count > 8.0 * static_cast<double>(members_.size())) break;
    cell = finer;
    set_cells(cell);
  }
  // groups of blocks: per_group^3 cells of blocks each, about
  // sqrt(blocks) groups holding blocks (ODE's collide2 against a space
  // tests each of its geoms: a query then tests the groups, the blocks of
  // the groups it meets, the geoms of the blocks it meets)
  const double blocks_used = static_cast<double>(occupied(cell, 1));
  int per_group = 1;
  while (per_group < 16 && static_cast<double>(occupied(cell, per_group)) > std::sqrt(blocks_used)) ++per_group;
  int group_cells[3];
  for (int k = 0; k < 3; ++k) group_cells[k] = (cells[k] + per_group - 1) / per_group;
  top_ = dHashSpaceCreate(nullptr);
  dSpaceSetCleanup(top_, 1);
  probe_ = dCreateSphere(nullptr, max_radius + 0.5 * skin_);
  // hash levels from the group size (2^level cells)
  const int level = static_cast<int>(std::ceil(std::log2(std::max(per_group * cell, 1e-12))));
  dHashSpaceSetLevels(top_, level - 1, level + 2);
  std::vector<int> block_of_cell(static_cast<std::size_t>(cells[0]) * cells[1] * cells[2], -1);
  std::vector<int> group_of_cell(static_cast<std::size_t>(group_cells[0]) * group_cells[1] * group_cells[2], -1);
  geoms_.assign(n, nullptr);
  for (Index i : members_) {
    int c[3];
    cell_of(i, cell, c);
    const std::size_t id = (static_cast<std::size_t>(c[2]) * cells[1] + c[1]) * cells[0] + c[0];
    if (block_of_cell[id] < 0) {
      const std::size_t gid =
          (static_cast<std::size_t>(c[2] / per_group) * group_cells[1] + c[1] / per_group) * group_cells[0] +
          c[0] / per_group;
      if (group_of_cell[gid] < 0) {
        dSpaceID group = dSimpleSpaceCreate(top_);
        dSpaceSetCleanup(group, 1);
        dSpaceSetSublevel(group, kGroupSublevel);
        group_of_cell[gid] = static_cast<int>(groups_.size());
        groups_.push_back(group);
      }
      dSpaceID block = dSimpleSpaceCreate(groups_[group_of_cell[gid]]);
      dSpaceSetCleanup(block, 1);
      block_of_cell[id] = static_cast<int>(blocks_.size());
      blocks_.push_back(block);
    }
    dGeomID g = dCreateSphere(blocks_[block_of_cell[id]], s.radius[i] + 0.5 * skin_);
    dGeomSetData(g, reinterpret_cast<void*>(static_cast<std::uintptr_t>(i)));
    geoms_[i] = g;
  }
}

void OdeContacts::on_pair(dxGeom* a, dxGeom* b) {
  const Index i = geom_index(a), j = geom_index(b);
  if (i == j) return;  // a local refresh's element meets itself in its block
  if (!references_within_reach(model_->state(), i, j)) return;
  if (std::binary_search(bond_neighbor_.begin() + static_cast<std::ptrdiff_t>(bond_offset_[i]),
                         bond_neighbor_.begin() + static_cast<std::ptrdiff_t>(bond_offset_[i + 1]), j))
    return;
  scratch_.emplace_back(std::min(i, j), std::max(i, j));
}

void OdeContacts::on_block_pair(dxGeom* a, dxGeom* b) {
  // two blocks whose boxes overlap: keep the geoms of each that reach into
  // the other's box, then let ODE test the survivors against the other block
  dSpaceID sa = reinterpret_cast<dSpaceID>(a), sb = reinterpret_cast<dSpaceID>(b);
  dReal box_a[6], box_b[6];
  dGeomGetAABB(a, box_a);
  dGeomGetAABB(b, box_b);
  const int na = dSpaceGetNumGeoms(sa), nb = dSpaceGetNumGeoms(sb);
  // iterate over the smaller side, test against the other block
  dSpaceID small = na <= nb ? sa : sb;
  dSpaceID other = na <= nb ? sb : sa;
  const dReal* other_box = na <= nb ? box_b : box_a;
  const int count = dSpaceGetNumGeoms(small);
  for (int k = 0; k < count; ++k) {
    dGeomID g = dSpaceGetGeom(small, k);
    dReal box[6];
    dGeomGetAABB(g, box);
    if (!boxes_overlap(box, other_box)) continue;
    ++collide_calls_;
    dSpaceCollide2(g, reinterpret_cast<dGeomID>(other), this, &near_pair);
  }
}

void OdeContacts::on_local_block(dxGeom* a, dxGeom* b) {
  // the probe against a group of the top space (then its blocks) or a
  // block of a group (then its geoms)
  dxGeom* space = dGeomIsSpace(a) ? a : b;
  dxGeom* geom = dGeomIsSpace(a) ? b : a;
  ++collide_calls_;
  const bool group = dSpaceGetSublevel(reinterpret_cast<dSpaceID>(space)) == kGroupSublevel;
  dSpaceCollide2(geom, space, this, group ? &near_local_block : &near_pair);
}

void OdeContacts::on_group_pair(dxGeom* a, dxGeom* b) {
  // two groups whose boxes overlap: their blocks whose boxes overlap
  ++collide_calls_;
  dSpaceCollide2(a, b, this, &near_block);
}

std::size_t OdeContacts::find_pair(Index i, Index j) const {
  // the first listed pair not below (i, j): i's run of first_, then j in it
  std::size_t k = static_cast<std::size_t>(std::lower_bound(first_.begin(), first_.end(), i) - first_.begin());
  while (k < first_.size() && first_[k] == i && second_[k] < j) ++k;
  return k;
}

void OdeContacts::local_refresh(const Model& model, const std::vector<Index>& moved) {
  const State& s = model.state();
  // every moved element's reference (and geom) at its present position
  // first, then each asked of ODE through the probe, a sphere of its geom's
  // size in no space: the geoms that overlap it, filtered by on_pair to the
  // pairs within r_i + r_j + skin at the references. (The probe keeps the
  // spaces clean: resizing a geom of theirs for each query made ODE
  // recompute the top space's box every time.)
  for (Index i : moved) {
    ref_x_[i] = s.px[i];
    ref_y_[i] = s.py[i];
    ref_z_[i] = s.pz[i];
    dGeomSetPosition(geoms_[i], s.px[i], s.py[i], s.pz[i]);
  }
  scratch_.clear();
  for (Index i : moved) {
    dGeomSetData(probe_, reinterpret_cast<void*>(static_cast<std::uintptr_t>(i)));
    dGeomSphereSetRadius(probe_, s.radius[i] + 0.5 * skin_);
    dGeomSetPosition(probe_, s.px[i], s.py[i], s.pz[i]);
    ++collide_calls_;
    dSpaceCollide2(probe_, reinterpret_cast<dGeomID>(top_), this, &near_local_block);
  }
  std::sort(scratch_.begin(), scratch_.end());
  scratch_.erase(std::unique(scratch_.begin(), scratch_.end()), scratch_.end());
  // the pairs found that are not listed yet (a moved element's old pairs
  // stay: a pair listed too many only costs the force loop a test, and
  // finding them would cost a pass over the whole list each time)
  added_.clear();
  added_at_.clear();
  for (const auto& [i, j] : scratch_) {
    const std::size_t k = find_pair(i, j);
    if (k == first_.size() || first_[k] != i || second_[k] != j) {
      added_.emplace_back(i, j);
      added_at_.push_back(k);  // non-decreasing: scratch_ is sorted
    }
  }
  if (!added_.empty()) {
    // inserted from the back, the pairs between two insertion points moved
    // as one block: only those after the first new one move
    std::size_t end = first_.size();
    first_.resize(end + added_.size());
    second_.resize(end + added_.size());
    for (std::size_t a = added_.size(); a-- > 0;) {
      const std::size_t at = added_at_[a];
      std::copy_backward(first_.begin() + at, first_.begin() + end, first_.begin() + end + a + 1);
      std::copy_backward(second_.begin() + at, second_.begin() + end, second_.begin() + end + a + 1);
      first_[at + a] = added_[a].first;
      second_[at + a] = added_[a].second;
      end = at;
    }
  }
  ++local_refreshes_;
  requeried_ += moved.size();
  if (first_.size() > prune_above_) prune(model);
}

void OdeContacts::prune(const Model& model) {
  // Drops the pairs whose references are r_i + r_j + skin apart or more:
  // each element stays within skin/2 of its reference until it is asked of
  // ODE again, so such a pair cannot touch before one of its elements is
  // asked again (a full or a local refresh, which lists it anew if their
  // references come within reach).
  const State& s = model.state();
  std::size_t w = 0;
  for (std::size_t k = 0; k < first_.size(); ++k) {
    const Index i = first_[k], j = second_[k];
    first_[w] = i;
    second_[w] = j;
    w += references_within_reach(s, i, j);
  }
  first_.resize(w);
  second_.resize(w);
  ++prunes_;
  set_prune_limit();
}

void OdeContacts::set_prune_limit() {
  // the list may grow by a quarter (local refreshes only add pairs) before
  // the pairs gone out of reach are dropped
  prune_above_ = first_.size() + std::max<std::size_t>(first_.size() / 4, 1024);
}

void OdeContacts::refresh(const Model& model) {
  if (!enabled()) return;
  if (!top_ || stale_ || model_ != &model || geoms_.size() != model.element_count()) build(model);
  stale_ = false;
  const State& s = model.state();
  // the references are the present positions; pushed into ODE only now,
  // just before a detection
  ref_x_ = s.px;
  ref_y_ = s.py;
  ref_z_ = s.pz;
  for (Index i : members_) dGeomSetPosition(geoms_[i], s.px[i], s.py[i], s.pz[i]);
  scratch_.clear();
  ++collide_calls_;
  dSpaceCollide(top_, this, &near_group);
  for (dSpaceID group : groups_) {
    ++collide_calls_;
    dSpaceCollide(group, this, &near_block);
  }
  for (dSpaceID block : blocks_) {
    ++collide_calls_;
    dSpaceCollide(block, this, &near_pair);
  }
  std::sort(scratch_.begin(), scratch_.end());
  scratch_.erase(std::unique(scratch_.begin(), scratch_.end()), scratch_.end());
  first_.resize(scratch_.size());
  second_.resize(scratch_.size());
  for (std::size_t k = 0; k < scratch_.size(); ++k) {
    first_[k] = scratch_[k].first;
    second_[k] = scratch_[k].second;
  }
  ++refreshes_;
  set_prune_limit();
}

void OdeContacts::update(const Model& model, int threads) {
  if (!enabled()) return;
  if (!top_ || stale_ || ref_x_.size() != model.element_count()) {
    refresh(model);
    return;
  }
  const State& s = model.state();
  const double limit = 0.25 * skin_ * skin_;  // (skin/2)^2
  const double* px = s.px.data();
  const double* py = s.py.data();
  const double* pz = s.pz.data();
  const bool everyone = members_.size() == s.size();
  const std::size_t local_limit = local_limit_set_ ? local_limit_ : members_.size() / 32;
  // each thread's part of the members (the integrator's split, integrator.h;
  // one thread: the plain loop): how many moved more than skin/2, and the
  // first local_limit + 1 of them
  auto scan = [&](std::size_t t, std::size_t begin, std::size_t end) {
    std::vector<Index>& moved = moved_part_[t];
    moved.clear();
    std::size_t count = 0;
    auto look = [&](std::size_t i) {
      const double dx = px[i] - ref_x_[i], dy = py[i] - ref_y_[i], dz = pz[i] - ref_z_[i];
      if (dx * dx + dy * dy + dz * dz > limit) {  // rare: a branch
        if (moved.size() <= local_limit) moved.push_back(static_cast<Index>(i));
        ++count;
      }
    };
    if (everyone) {
      for (std::size_t i = begin; i < end; ++i) look(i);
    } else {  // members_ is sorted
      const auto first = std::lower_bound(members_.begin(), members_.end(), static_cast<Index>(begin));
      const auto last = std::lower_bound(first, members_.end(), static_cast<Index>(end));
      for (auto it = first; it != last; ++it) look(static_cast<std::size_t>(*it));
    }
    moved_count_[t] = count;
  };
  const std::size_t n = s.size(), parts = static_cast<std::size_t>(std::max(1, threads));
  moved_part_.resize(parts);
  moved_count_.assign(parts, 0);
  run_tasks(threads, parts, [&](std::size_t t) {
    scan(t, thread_range_start(t, parts, n), thread_range_start(t + 1, parts, n));
  });
  std::size_t count = 0;
  for (std::size_t c : moved_count_) count += c;
  if (count == 0) return;
  // a few moved are asked of ODE again (in element order: the parts are in
  // order), many (or any, with local refreshes off) refresh the whole list
  if (count > local_limit) {
    refresh(model);
    return;
  }
  moved_.clear();
  for (const auto& part : moved_part_) moved_.insert(moved_.end(), part.begin(), part.end());
  local_refresh(model, moved_);
}

std::size_t OdeContacts::memory_bytes() const {
  // geoms (ODE sphere ~ 200 B), our arrays, the bonded-pair set
  return members_.size() * 200 + geoms_.size() * sizeof(void*) + (blocks_.size() + groups_.size()) * 300 + ref_x_.size() * 3 * sizeof(double) +
         (first_.capacity() + second_.capacity() + bond_neighbor_.capacity()) * sizeof(Index) +
         bond_offset_.capacity() * sizeof(std::size_t);
}

}  // namespace myodem
