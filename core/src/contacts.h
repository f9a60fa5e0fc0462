// Contact candidates through ODE: nested spaces and a Verlet list.
//
// Each element is an ODE sphere geom inflated by half the skin, at its
// reference position (where it was when ODE was last asked about it).
// Geoms are grouped in blocks of about `block_size` spatially close
// elements (the cells of a grid, refined until about members / block_size
// cells hold members: a slanted muscle leaves most of its bounding box
// empty), each block a dSimpleSpace; the blocks in groups of about
// sqrt(blocks) blocks, each group a dSimpleSpace inside one top-level
// dHashSpace. One flat hash space would allocate an n x n bit matrix on
// every dSpaceCollide (README.md, "How it works"), and ODE's collide2 of a
// geom against a space tests each of the space's geoms in turn: asked
// about one element, ODE tests the groups, the blocks of the groups its
// geom meets and the geoms of the blocks it meets. For a pair of
// overlapping blocks only the geoms whose box overlaps the other block's
// box are passed to dSpaceCollide2.
//
// The candidate list holds every unbonded pair whose references are closer
// than r_i + r_j + skin. It stays valid (every touching pair is in it)
// while every element is within skin/2 of its reference: two elements then
// are at most a skin closer than their references. Only then is ODE called
// again.
//
// When only a few elements have moved that far (loose elements rattling
// among their neighbours, a fiber's elements sliding past the next fiber's
// while the rest stay put), only those are asked of ODE again ("local
// refresh"): each one's reference becomes its present position, and its
// pairs within r_i + r_j + skin at the references are found anew and added
// to the list where missing, which keeps it valid. Its old pairs stay
// listed (removing them would cost a pass over the list each time); once
// local refreshes have grown the list by a quarter, a pass drops the pairs
// whose references are out of that reach ("prune"). A pair listed by a
// local refresh or kept until a prune and not by a full refresh does not
// touch, so the forces are the same (SphereContact sums the list in its
// sorted order and skips the pairs that do not touch). Each listed pair is
// closer than r_i + r_j + 2 skin at present positions.
#pragma once

#include <cstdint>
#include <vector>

#include "myodem/plugin.h"

struct dxSpace;
struct dxGeom;

namespace myodem {

class OdeContacts : public ContactList {
 public:
  explicit OdeContacts(std::size_t block_size = 16);
  ~OdeContacts() override;
  OdeContacts(const OdeContacts&) = delete;
  OdeContacts& operator=(const OdeContacts&) = delete;

  // ContactList
  void require(double skin_m) override;
  void require(double skin_m, std::span<const Index> members) override;
  std::span<const Index> first() const override { return first_; }
  std::span<const Index> second() const override { return second_; }

  bool enabled() const { return skin_ > 0.0; }
  std::size_t member_count() const { return members_.size(); }  // elements ODE sees (after a refresh)
  std::size_t block_count() const { return blocks_.size(); }    // simple spaces of geoms
  std::size_t group_count() const { return groups_.size(); }    // simple spaces of blocks
  double skin() const { return skin_; }

  // Refreshes the candidates if needed (first call: builds the spaces).
  // The check (has a member moved half the skin?) runs on `threads`
  // threads, over the integration's element ranges (each thread reads the
  // positions its core wrote; a serial pass would fetch every line of the
  // other core's half each step).
  void update(const Model& model, int threads = 1);
  // Forces a refresh now.
  void refresh(const Model& model);

  std::uint64_t collide_calls() const { return collide_calls_; }  // dSpaceCollide + dSpaceCollide2
  std::uint64_t refreshes() const { return refreshes_; }
  std::uint64_t local_refreshes() const { return local_refreshes_; }  // refreshes of a few elements
  std::uint64_t requeried() const { return requeried_; }              // elements they asked ODE again
  std::uint64_t prunes() const { return prunes_; }  // passes that dropped the pairs gone out of reach
  // local refresh when at most this many members have moved skin/2 (0:
  // always a full refresh); default members / 32
  void set_local_limit(std::size_t limit) { local_limit_ = limit; local_limit_set_ = true; }
  std::size_t memory_bytes() const;

  // for the callbacks
  void on_pair(dxGeom* a, dxGeom* b);
  void on_block_pair(dxGeom* a, dxGeom* b);
  void on_local_block(dxGeom* a, dxGeom* b);
  void on_group_pair(dxGeom* a, dxGeom* b);

 private:
  void build(const Model& model);
  void destroy();
  void local_refresh(const Model& model, const std::vector<Index>& moved);
  void prune(const Model& model);
  void set_prune_limit();
  std::size_t find_pair(Index i, Index j) const;  // position of (i, j) in the list, or where it would go
  // the pair's references closer than r_i + r_j + skin: a candidate
  bool references_within_reach(const State& s, Index i, Index j) const {
    const double dx = ref_x_[j] - ref_x_[i], dy = ref_y_[j] - ref_y_[i], dz = ref_z_[j] - ref_z_[i];
    const double reach = s.radius[i] + s.radius[j] + skin_;
    return dx * dx + dy * dy + dz * dz < reach * reach;
  }

  std::size_t block_size_;
  double skin_ = 0.0;
  bool all_elements_ = false;          // some plugin asked for every element
  bool stale_ = true;                  // a request came after the last build
  std::vector<Index> requested_;       // else: the union of the requested sets
  std::vector<Index> members_;         // the elements given to ODE (sorted)
  const Model* model_ = nullptr;
  dxSpace* top_ = nullptr;
  dxGeom* probe_ = nullptr;  // local_refresh(): the sphere asked of ODE for a moved element
  std::vector<dxSpace*> blocks_;
  std::vector<dxSpace*> groups_;  // the top space's: simple spaces of blocks
  std::vector<dxGeom*> geoms_;
  // bonded pairs are never candidates: element i's bonded neighbours are
  // bond_neighbor_[bond_offset_[i] .. bond_offset_[i + 1]), sorted
  std::vector<std::size_t> bond_offset_;
  std::vector<Index> bond_neighbor_;
  std::vector<double> ref_x_, ref_y_, ref_z_;  // positions at the last refresh
  std::vector<std::vector<Index>> moved_part_;  // update(): each thread's moved members
  std::vector<std::size_t> moved_count_;        // update(): and how many
  std::vector<Index> first_, second_;
  std::vector<std::pair<Index, Index>> scratch_;
  std::uint64_t collide_calls_ = 0;
  std::uint64_t refreshes_ = 0;
  std::uint64_t local_refreshes_ = 0, requeried_ = 0;
  std::size_t local_limit_ = 0;
  bool local_limit_set_ = false;
  std::vector<Index> moved_;            // update(): the members moved skin/2
  std::vector<std::pair<Index, Index>> added_;  // local_refresh(): the pairs it adds
  std::vector<std::size_t> added_at_;           // and where they go in the list
  std::uint64_t prunes_ = 0;
  std::size_t prune_above_ = 0;  // prune() when the list grows past this
};

}  // namespace myodem
