// Contact candidates through ODE (nested spaces + Verlet skin) against
// brute force, and the SphereContact penalty force against k * overlap.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <vector>

#include "contacts.h"
#include "test_support.h"

namespace myodem {
namespace {

// the unbonded pairs closer than r_i + r_j + skin with the elements at x, y, z
std::set<std::pair<Index, Index>> brute_force_at(const Model& model, const std::vector<double>& x,
                                                 const std::vector<double>& y, const std::vector<double>& z,
                                                 double skin) {
  std::set<std::uint64_t> bonded;
  for (const auto& name : model.bond_family_names()) {
    const auto& f = model.find_bond_family(name);
    for (std::size_t b = 0; b < f.size(); ++b)
      bonded.insert((std::uint64_t(std::min(f.first[b], f.second[b])) << 32) | std::max(f.first[b], f.second[b]));
  }
  const State& s = model.state();
  std::set<std::pair<Index, Index>> pairs;
  for (Index i = 0; i < s.size(); ++i)
    for (Index j = i + 1; j < s.size(); ++j) {
      const double dx = x[j] - x[i], dy = y[j] - y[i], dz = z[j] - z[i];
      const double reach = s.radius[i] + s.radius[j] + skin;
      if (dx * dx + dy * dy + dz * dz < reach * reach && !bonded.count((std::uint64_t(i) << 32) | j))
        pairs.insert({i, j});
    }
  return pairs;
}

std::set<std::pair<Index, Index>> brute_force(const Model& model, double skin) {
  const State& s = model.state();
  return brute_force_at(model, s.px, s.py, s.pz, skin);
}

std::set<std::pair<Index, Index>> listed(const OdeContacts& c) {
  std::set<std::pair<Index, Index>> pairs;
  for (std::size_t k = 0; k < c.size(); ++k) pairs.insert({c.first()[k], c.second()[k]});
  return pairs;
}

// the list is sorted by (first, second), each pair once, first < second
bool strictly_sorted(const OdeContacts& c) {
  for (std::size_t k = 0; k < c.size(); ++k) {
    if (c.first()[k] >= c.second()[k]) return false;
    if (k > 0 && std::make_pair(c.first()[k - 1], c.second()[k - 1]) >= std::make_pair(c.first()[k], c.second()[k]))
      return false;
  }
  return true;
}

// 3000 spheres at random in a box, some bonded
void random_model(Model& model, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> pos(0.0, 0.02), rad(0.3e-3, 0.5e-3);
  const auto mat = model.material("m", 1000.0);
  for (int i = 0; i < 3000; ++i) model.add_sphere(pos(rng), pos(rng), pos(rng), rad(rng), mat);
  for (Index i = 0; i + 1 < 3000; i += 7) model.add_bond("b", i, i + 1);
}

// Every block size (one element a block to all in one) gives the same
// list: blocks in groups, groups in the top space.
TEST(OdeContacts, CandidatesEqualBruteForceAndExcludeBonds) {
  std::mt19937_64 rng(42);
  Model model;
  random_model(model, rng);
  const double skin = 0.2e-3;
  const auto expected = brute_force(model, skin);
  ASSERT_GT(expected.size(), 100u);
  for (std::size_t block_size : {1, 4, 16, 32, 200, 5000}) {
    SCOPED_TRACE("block size " + std::to_string(block_size));
    OdeContacts contacts(block_size);
    contacts.require(skin);
    contacts.refresh(model);
    EXPECT_EQ(listed(contacts), expected);
    EXPECT_TRUE(strictly_sorted(contacts));
    EXPECT_GT(contacts.collide_calls(), 0u);
    EXPECT_GE(contacts.group_count(), 1u);
    EXPECT_LE(contacts.group_count(), contacts.block_count());
  }
}

// A thin slab at 20 degrees to its long axis, as a pennate muscle's fibers
// (most of its bounding box empty): the grid is refined until the blocks
// hold about block_size elements each (a grid over the bounding box gave a
// fifth of the blocks, up to 237 elements each in the pennate MTC), and
// about sqrt(blocks) groups hold them. The list is still the brute force's.
TEST(OdeContacts, BlocksHoldAboutBlockSizeElementsInASlantedSlab) {
  std::mt19937_64 rng(3);
  Model model;
  const auto mat = model.material("m", 1000.0);
  std::uniform_real_distribution<double> along(0.0, 0.06), across(0.0, 0.006), thick(0.0, 0.001);
  const double c = std::cos(20.0 * M_PI / 180.0), sn = std::sin(20.0 * M_PI / 180.0);
  for (int k = 0; k < 4000; ++k) {
    const double u = along(rng), w = thick(rng);
    model.add_sphere(u * c - w * sn, across(rng), u * sn + w * c, 0.25e-3, mat);
  }
  const double skin = 0.1e-3;
  OdeContacts contacts(16);
  contacts.require(skin);
  contacts.refresh(model);
  EXPECT_EQ(listed(contacts), brute_force(model, skin));
  const double wanted = 4000.0 / 16.0;
  EXPECT_GT(static_cast<double>(contacts.block_count()), 0.6 * wanted);
  EXPECT_LT(static_cast<double>(contacts.block_count()), 1.6 * wanted);
  const double groups = static_cast<double>(contacts.group_count());
  EXPECT_GT(groups, 0.4 * std::sqrt(static_cast<double>(contacts.block_count())));
  EXPECT_LT(groups, 2.5 * std::sqrt(static_cast<double>(contacts.block_count())));
}

// Degenerate sets: no element, one, two at the same point (a bounding
// box of no volume): the spaces are built and the lists are right.
TEST(OdeContacts, NoneOneOrCoincidentElementsGiveAValidList) {
  const double skin = 0.1e-3;
  {
    Model model;
    OdeContacts contacts;
    contacts.require(skin);
    contacts.update(model);
    EXPECT_EQ(contacts.size(), 0u);
  }
  Model model;
  const auto mat = model.material("m", 1000.0);
  model.add_sphere(0.0, 0.0, 0.0, 0.5e-3, mat);
  {
    OdeContacts contacts;
    contacts.require(skin);
    contacts.update(model);
    EXPECT_EQ(contacts.size(), 0u);
    EXPECT_EQ(contacts.block_count(), 1u);
  }
  model.add_sphere(0.0, 0.0, 0.0, 0.5e-3, mat);
  OdeContacts contacts;
  contacts.require(skin);
  contacts.update(model);
  ASSERT_EQ(contacts.size(), 1u);
  EXPECT_EQ(contacts.first()[0], 0);
  EXPECT_EQ(contacts.second()[0], 1);
}

TEST(OdeContacts, ARequestedSetGivesOnlyItsPairs) {
  std::mt19937_64 rng(11);
  Model model;
  random_model(model, rng);
  std::vector<Index> members;
  for (Index i = 0; i < model.element_count(); i += 2) members.push_back(i);  // every other element
  OdeContacts contacts(32);
  const double skin = 0.2e-3;
  contacts.require(skin, members);
  contacts.refresh(model);
  std::set<std::pair<Index, Index>> expected;
  for (const auto& pair : brute_force(model, skin))
    if (pair.first % 2 == 0 && pair.second % 2 == 0) expected.insert(pair);
  ASSERT_GT(expected.size(), 20u);
  EXPECT_EQ(listed(contacts), expected);
  // a later request for every element widens the list at the next refresh
  contacts.require(skin);
  contacts.refresh(model);
  EXPECT_EQ(listed(contacts), brute_force(model, skin));
}

// The Verlet skin's bound, on both sides: every element moved by 0.49 of
// the skin (so that two neighbours may close by up to 0.98 of it) gives no
// refresh and a list that still holds every pair in contact; one element
// then at 0.51 of the skin from where the list was made gives a refresh.
TEST(OdeContacts, RefreshesOnlyAfterHalfTheSkinAndStaysComplete) {
  std::mt19937_64 rng(7);
  Model model;
  random_model(model, rng);
  OdeContacts contacts(32);
  const double skin = 0.2e-3;
  contacts.require(skin);
  contacts.update(model);
  EXPECT_EQ(contacts.refreshes(), 1u);
  State& s = model.state();
  const std::vector<double> x0 = s.px, y0 = s.py, z0 = s.pz;  // where the list was made
  // every element moved by 0.49 skin in a random direction
  std::normal_distribution<double> gauss;
  std::vector<double> ux(s.size()), uy(s.size()), uz(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    double x = gauss(rng), y = gauss(rng), z = gauss(rng);
    const double norm = std::sqrt(x * x + y * y + z * z);
    ux[i] = x / norm;
    uy[i] = y / norm;
    uz[i] = z / norm;
    s.px[i] = x0[i] + 0.49 * skin * ux[i];
    s.py[i] = y0[i] + 0.49 * skin * uy[i];
    s.pz[i] = z0[i] + 0.49 * skin * uz[i];
  }
  contacts.update(model);
  EXPECT_EQ(contacts.refreshes(), 1u);
  const auto listed_now = listed(contacts);
  const auto touching = brute_force(model, 0.0);
  // pairs in contact now that were more than 0.56 skin apart when the list
  // was made (beyond what moves of 0.28 skin each can close): the moves use
  // most of the skin, so a list made with a thinner one misses pairs (15 of
  // the 1,195 pairs in contact, measured)
  std::size_t far_before = 0;
  for (const auto& [i, j] : touching) {
    EXPECT_TRUE(listed_now.count({i, j})) << i << "-" << j;
    const double gap = std::hypot(x0[j] - x0[i], y0[j] - y0[i], z0[j] - z0[i]) - s.radius[i] - s.radius[j];
    far_before += gap > 0.56 * skin;
  }
  EXPECT_GT(far_before, 0u);
  // element 0 at 0.51 skin from where the list was made: a local refresh
  // (one element of 3,000 moved): its reference is now where it is, the
  // others' where the list was made; its pairs within r_i + r_j + skin at the
  // references are added to those it had, the others' kept
  s.px[0] = x0[0] + 0.51 * skin * ux[0];
  s.py[0] = y0[0] + 0.51 * skin * uy[0];
  s.pz[0] = z0[0] + 0.51 * skin * uz[0];
  const auto before_local = listed(contacts);
  contacts.update(model);
  EXPECT_EQ(contacts.refreshes(), 1u);
  EXPECT_EQ(contacts.local_refreshes(), 1u);
  EXPECT_EQ(contacts.requeried(), 1u);
  {
    const auto now = listed(contacts);
    std::vector<double> rx = x0, ry = y0, rz = z0;  // the references
    rx[0] = s.px[0];
    ry[0] = s.py[0];
    rz[0] = s.pz[0];
    std::set<std::pair<Index, Index>> of_0_wide, others_before, others_now;
    for (const auto& p : brute_force_at(model, rx, ry, rz, skin))
      if (p.first == 0) of_0_wide.insert(p);
    ASSERT_FALSE(of_0_wide.empty());
    for (const auto& p : before_local)
      if (p.first != 0) others_before.insert(p);
    std::set<std::pair<Index, Index>> of_0_now, of_0_both = of_0_wide;
    for (const auto& p : now) (p.first == 0 ? of_0_now : others_now).insert(p);
    for (const auto& p : before_local)
      if (p.first == 0) of_0_both.insert(p);
    EXPECT_TRUE(std::includes(of_0_now.begin(), of_0_now.end(), of_0_wide.begin(), of_0_wide.end()));
    EXPECT_EQ(of_0_now, of_0_both);
    EXPECT_EQ(others_now, others_before);
    for (const auto& p : brute_force(model, 0.0)) EXPECT_TRUE(now.count(p)) << p.first << "-" << p.second;
  }
  // with local refreshes off, the same move refreshes the whole list
  {
    OdeContacts full(32);
    full.set_local_limit(0);
    full.require(skin);
    const std::vector<double> x = s.px, y = s.py, z = s.pz;
    s.px = x0;
    s.py = y0;
    s.pz = z0;
    full.update(model);  // made where the first list was made
    s.px = x;
    s.py = y;
    s.pz = z;
    EXPECT_EQ(full.refreshes(), 1u);
    full.update(model);
    EXPECT_EQ(full.refreshes(), 2u);
    EXPECT_EQ(full.local_refreshes(), 0u);
    EXPECT_EQ(listed(full), brute_force(model, skin));
  }
  // the check on 2 and 3 threads (each its part of the elements, the
  // integrator's split): a move of 0.51 skin is seen in the last member of
  // every thread's part (all elements members, and the odd ones only)
  for (bool every_other : {false, true}) {
    std::vector<Index> members;
    for (std::size_t i = every_other ? 1 : 0; i < s.size(); i += every_other ? 2 : 1)
      members.push_back(static_cast<Index>(i));
    OdeContacts list(32);  // a new list: requests add up (one for all stays all)
    list.require(skin, members);
    list.refresh(model);
    ASSERT_EQ(list.member_count(), members.size());
    for (int threads : {2, 3}) {
      for (int part = 0; part < threads; ++part) {
        SCOPED_TRACE(std::to_string(threads) + " threads, part " + std::to_string(part));
        const std::size_t before = list.refreshes() + list.local_refreshes();
        list.update(model, threads);
        EXPECT_EQ(list.refreshes() + list.local_refreshes(), before);  // nothing moved since the refresh
        // the last member of this thread's part moves 0.51 skin
        const std::size_t end = (static_cast<std::size_t>(part) + 1) * s.size() / static_cast<std::size_t>(threads);
        std::size_t i = end - 1;
        if (every_other && i % 2 == 0) --i;
        s.px[i] += 0.51 * skin;
        list.update(model, threads);
        EXPECT_EQ(list.refreshes() + list.local_refreshes(), before + 1) << "element " << i;
      }
    }
  }
}

// Rattlers: a few elements jumping about (0.2 skin a move) among others
// that drift slowly, as the loose elements of a popped fiber spring do. Local
// refreshes follow the rattlers, a full one comes when many have drifted
// half the skin; after every update each touching pair is listed.
TEST(OdeContacts, LocalRefreshesKeepEveryTouchingPair) {
  std::mt19937_64 rng(11);
  Model model;
  {
    // 3000 spheres packed densely (about 8 neighbours within 1.5 skin)
    std::uniform_real_distribution<double> pos(0.0, 0.011), rad(0.3e-3, 0.5e-3);
    const auto mat = model.material("m", 1000.0);
    for (int i = 0; i < 3000; ++i) model.add_sphere(pos(rng), pos(rng), pos(rng), rad(rng), mat);
  }
  OdeContacts contacts(32);
  const double skin = 0.2e-3;
  contacts.require(skin);
  contacts.update(model);
  State& s = model.state();
  std::uniform_int_distribution<Index> pick(0, static_cast<Index>(s.size() - 1));
  std::vector<Index> rattlers;
  for (int k = 0; k < 30; ++k) rattlers.push_back(pick(rng));
  std::normal_distribution<double> gauss;
  for (int move = 0; move < 100; ++move) {
    for (std::size_t i = 0; i < s.size(); ++i) {
      s.px[i] += 0.03 * skin * gauss(rng);
      s.py[i] += 0.03 * skin * gauss(rng);
      s.pz[i] += 0.03 * skin * gauss(rng);
    }
    for (Index i : rattlers) {
      s.px[i] += 0.25 * skin * gauss(rng);
      s.py[i] += 0.25 * skin * gauss(rng);
      s.pz[i] += 0.25 * skin * gauss(rng);
    }
    contacts.update(model);
    const auto now = listed(contacts);
    std::size_t missing = 0;
    for (const auto& p : brute_force(model, 0.0)) missing += !now.count(p);
    ASSERT_EQ(missing, 0u) << "after move " << move;
    ASSERT_TRUE(strictly_sorted(contacts)) << "after move " << move;
  }
  EXPECT_GT(contacts.local_refreshes(), 20u);
  EXPECT_GE(contacts.refreshes(), 1u);
}

// Wanderers: 300 of 3000 elements in a random walk of 0.6 skin a move
// among others that drift (each move a local refresh), so that they keep meeting new
// neighbours and their old pairs pile up in the list until a prune drops
// those whose references are out of reach. The list stays complete, sorted and
// free of bonded pairs throughout, and right after each prune holds no pair
// farther apart than r_i + r_j + 2 skin (each element within skin/2 of its
// reference, the references within r_i + r_j + skin).
TEST(OdeContacts, PrunesThePairsGoneOutOfReachAndStaysComplete) {
  std::mt19937_64 rng(5);
  Model model;
  random_model(model, rng);
  OdeContacts contacts(32);
  contacts.set_local_limit(3000);  // always local
  const double skin = 0.2e-3;
  contacts.require(skin);
  contacts.update(model);
  State& s = model.state();
  std::normal_distribution<double> gauss;
  std::size_t checked_prunes = 0;
  for (int move = 0; move < 150; ++move) {
    for (std::size_t i = 0; i < s.size(); ++i) {  // every element drifts
      s.px[i] += 0.05 * skin * gauss(rng);
      s.py[i] += 0.05 * skin * gauss(rng);
      s.pz[i] += 0.05 * skin * gauss(rng);
    }
    for (Index i = 0; i < 3000; i += 10) {
      double x = gauss(rng), y = gauss(rng), z = gauss(rng);
      const double scale = 0.6 * skin / std::sqrt(x * x + y * y + z * z);
      s.px[i] += scale * x;
      s.py[i] += scale * y;
      s.pz[i] += scale * z;
    }
    const std::uint64_t prunes = contacts.prunes();
    contacts.update(model);
    ASSERT_EQ(contacts.refreshes(), 1u);
    const auto now = listed(contacts);
    ASSERT_TRUE(strictly_sorted(contacts)) << "after move " << move;
    std::size_t missing = 0;
    for (const auto& p : brute_force(model, 0.0)) missing += !now.count(p);
    ASSERT_EQ(missing, 0u) << "after move " << move;
    const auto wide = brute_force(model, 2.0 * skin);  // never holds a bonded pair
    for (const auto& p : now)
      if (!wide.count(p)) {
        // out of reach: allowed only until the next prune, never bonded
        ASSERT_EQ(contacts.prunes(), prunes) << p.first << "-" << p.second << " after a prune, move " << move;
        ASSERT_FALSE(p.second == p.first + 1 && p.first % 7 == 0) << "a bonded pair listed";
      }
    checked_prunes += contacts.prunes() > prunes;
  }
  EXPECT_EQ(contacts.local_refreshes(), 150u);
  EXPECT_GE(checked_prunes, 1u);
}

// Why a local refresh measures at the references: element k, not asked
// again, may be half a skin from its reference on the far side when i is
// re-queried, and half a skin on the near side later (a skin closer), while
// i closes half a skin more. Two spheres, r = 0.4 mm, skin 0.2 mm, 1.63 skin
// apart: i moves towards k in two local refreshes while k backs off and
// comes back; at i's second refresh they are 1.1 skin apart, their
// references 0.61 skin, so the pair is listed, and then touches (a list
// made out to 1 skin at the present positions would have missed it).
TEST(OdeContacts, ALocalRefreshFindsPairsThatCloseAfterIt) {
  Model model;
  const auto mat = model.material("m", 1000.0);
  const double r = 0.4e-3, skin = 0.2e-3;
  const Index i = model.add_sphere(0.0, 0.0, 0.0, r, mat);
  const Index k = model.add_sphere(2 * r + 1.63 * skin, 0.0, 0.0, r, mat);
  OdeContacts contacts(32);
  contacts.set_local_limit(1);
  contacts.require(skin);
  contacts.update(model);
  EXPECT_EQ(contacts.size(), 0u);
  State& s = model.state();
  s.px[k] += 0.49 * skin;  // k backs off (below half the skin: no refresh)
  contacts.update(model);
  s.px[i] += 0.51 * skin;  // i's first local refresh: 1.61 skin apart
  contacts.update(model);
  EXPECT_EQ(contacts.size(), 0u);
  s.px[i] += 0.51 * skin;  // the second: 1.1 skin apart
  contacts.update(model);
  EXPECT_EQ(contacts.refreshes(), 1u);
  EXPECT_EQ(contacts.local_refreshes(), 2u);
  s.px[k] -= 0.98 * skin;  // k comes back, 0.49 skin from its reference
  s.px[i] += 0.49 * skin;  // and i 0.49 skin from its new one
  contacts.update(model);
  EXPECT_EQ(contacts.refreshes() + contacts.local_refreshes(), 3u);  // nothing asked of ODE
  ASSERT_LT(s.px[k] - s.px[i], 2 * r);                              // they touch
  ASSERT_EQ(contacts.size(), 1u);
  EXPECT_EQ(contacts.first()[0], i);
  EXPECT_EQ(contacts.second()[0], k);
}

TEST(SphereContact, PenaltyForceIsStiffnessTimesOverlap) {
  // validate the plugin through an experiment, then drive it on two spheres
  test::TempDir dir{"contact"};
  const auto file = dir / "contact.xml";
  test::write_text(file, R"(<Experiment format="1">
  <Step label="build"><BuildLattice nx="2" ny="1" nz="1" spacing="1e-3"/></Step>
  <SphereContact stiffness="500" skin="1e-4"/>
  <Step label="run" duration="1e-6" time_step="1e-7"/>
</Experiment>)");
  auto experiment = load_experiment(file, {}, test::registry());
  PluginInstance* contact = nullptr;
  for (auto& inst : experiment->instances)
    if (inst->name() == "SphereContact") contact = inst.get();
  ASSERT_NE(contact, nullptr);
  Model model;
  const auto mat = model.material("m", 1000.0);
  const double r = 0.5e-3, overlap = 0.05e-3;
  model.add_sphere(0, 0, 0, r, mat);
  model.add_sphere(2 * r - overlap, 0, 0, r, mat);
  model.add_sphere(0, 0, 5 * r, r, mat);  // touches nothing
  OdeContacts contacts;
  Context ctx{model, contacts};
  contact->plugin->init(ctx);
  contacts.refresh(model);
  contact->plugin->force(ctx);
  const State& s = model.state();
  EXPECT_NEAR(s.fx[0], -500 * overlap, 1e-12);
  EXPECT_NEAR(s.fx[1], 500 * overlap, 1e-12);
  EXPECT_EQ(s.fx[2], 0.0);
  EXPECT_NEAR(model.quantity("contact.elastic_energy").value(), 0.5 * 500 * overlap * overlap, 1e-15);
}

// With threads each task computes the pairs with an
// end in its element range and writes only those ends: every element's
// force is the very bits of one thread, and the overlapping pairs are
// counted once. 6,000 spheres at random in a box, thousands overlapping.
TEST(SphereContact, ThreadsGiveTheOneThreadBits) {
  test::TempDir dir{"contact_threads"};
  const auto file = dir / "contact.xml";
  test::write_text(file, R"(<Experiment format="1">
  <Step label="build"><BuildLattice nx="2" ny="1" nz="1" spacing="1e-3"/></Step>
  <SphereContact stiffness="500" skin="1e-4"/>
  <Step label="run" duration="1e-6" time_step="1e-7"/>
</Experiment>)");
  std::vector<double> fx1, fy1, fz1;
  double pairs1 = 0.0;
  for (int threads : {1, 3}) {
    SCOPED_TRACE(threads);
    // the same spheres in a model of their own (a plugin publishes into its model)
    std::mt19937_64 rng(7);
    Model model;
    std::uniform_real_distribution<double> pos(0.0, 0.02), rad(0.3e-3, 0.5e-3);
    const auto mat = model.material("m", 1000.0);
    for (int i = 0; i < 6000; ++i) model.add_sphere(pos(rng), pos(rng), pos(rng), rad(rng), mat);
    State& s = model.state();
    OdeContacts contacts;
    auto experiment = load_experiment(file, {}, test::registry());
    PluginInstance* contact = nullptr;
    for (auto& inst : experiment->instances)
      if (inst->name() == "SphereContact") contact = inst.get();
    ASSERT_NE(contact, nullptr);
    Context ctx{model, contacts};
    ctx.threads = threads;
    ctx.parallel_grain = 0;  // every loop on the 3 threads
    contact->plugin->init(ctx);
    contacts.refresh(model);
    std::fill(s.fx.begin(), s.fx.end(), 0.0);
    std::fill(s.fy.begin(), s.fy.end(), 0.0);
    std::fill(s.fz.begin(), s.fz.end(), 0.0);
    contact->plugin->force(ctx);
    const double pairs = model.quantity("contact.active_pairs").value();
    if (threads == 1) {
      fx1 = s.fx;
      fy1 = s.fy;
      fz1 = s.fz;
      pairs1 = pairs;
      EXPECT_GT(pairs, 1000.0);
      // the plugin (two passes, a block of pairs' forces computed at once)
      // against one pair at a time in list order: the same bits
      std::vector<double> rx(s.size(), 0.0), ry(s.size(), 0.0), rz(s.size(), 0.0);
      std::size_t touching = 0;
      for (std::size_t c = 0; c < contacts.size(); ++c) {
        const Index i = contacts.first()[c], j = contacts.second()[c];
        const double dx = s.px[j] - s.px[i], dy = s.py[j] - s.py[i], dz = s.pz[j] - s.pz[i];
        const double reach = s.radius[i] + s.radius[j];
        const double d2 = dx * dx + dy * dy + dz * dz;
        if (d2 >= reach * reach || d2 == 0.0) continue;
        ++touching;
        const double d = std::sqrt(d2);
        const double scale = 500.0 * (reach - d) / d;
        rx[i] -= scale * dx;
        ry[i] -= scale * dy;
        rz[i] -= scale * dz;
        rx[j] += scale * dx;
        ry[j] += scale * dy;
        rz[j] += scale * dz;
      }
      EXPECT_EQ(pairs, static_cast<double>(touching));
      std::size_t differ = 0;
      for (std::size_t e = 0; e < s.size(); ++e) differ += s.fx[e] != rx[e] || s.fy[e] != ry[e] || s.fz[e] != rz[e];
      EXPECT_EQ(differ, 0u);
      continue;
    }
    EXPECT_EQ(pairs, pairs1);
    std::size_t differ = 0;
    for (std::size_t e = 0; e < s.size(); ++e) differ += s.fx[e] != fx1[e] || s.fy[e] != fy1[e] || s.fz[e] != fz1[e];
    EXPECT_EQ(differ, 0u);
  }
}

}  // namespace
}  // namespace myodem
