// The MTC architectures of Figure 4 at a coarse resolution: each scenario
// builds, activates at 0% strain (alpha = 1) to equilibrium (the protocol
// of scripts/max_isometric_force.py: masses scaled to 3 us, 100 ms ramp and
// settles, net forces below 10 mN at the end), and gives a maximal
// isometric force within 2% of the fraction of the ideal bound fibers x
// Fmax it gave when measured, and not above the bound. Figure 8a's ordering, with 16 fibers in each
// equivalent MTC: 1 fiber < cylinder < angled parallelepiped < aligned
// parallelepiped < 16 x Fmax; the upright angled parallelepiped is weaker
// than the oblique one; the pennate MTC's force falls from 20 to 30 to 40
// degrees. The ordering that does not hold yet (10 > 20 degrees) and the
// paper's values are not asserted (xml_scenarios/README.md).
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "test_support.h"

namespace myodem {
namespace {

constexpr double kFmax = 0.3;

// `measured`: the fraction of the ideal bound the coarse model reached when
// measured (xml_scenarios/README.md; the runs are deterministic, the same
// bits with and without AVX2); within 2% of it, so that a regression of a
// few percent shows and a change of the protocol or the compiler's rounding
// does not. `finals`: quantities to read at the end of the activation (each
// key's value is filled in)
double max_isometric(const std::string& scenario, std::map<std::string, std::string> overrides, int fibers,
                     double measured, const test::TempDir& dir, int threads = 1,
                     std::map<std::string, double>* finals = nullptr) {
  overrides["strain"] = "0";
  overrides["stretch_duration"] = "0.01";
  overrides["settle"] = "0.1";
  overrides["ramp_duration"] = "0.1";
  overrides["mass_scaling"] = "3e-6";
  overrides["max_residual_force"] = "1e-2";
  auto run = test::run_experiment(test::scenario(scenario), overrides, dir / scenario, threads);
  EXPECT_EQ(run.record().status, "completed") << scenario << ": " << run.record().message;
  const double force = run.final("activate", "hold.reaction");
  EXPECT_NEAR(force / (fibers * kFmax), measured, 0.02 * measured) << scenario;
  EXPECT_LE(force, fibers * kFmax * (1 + 1e-9)) << scenario;
  // at 0% strain the held MTC is at its built length: no passive force
  // before the activation
  EXPECT_NEAR(run.final("stretch", "hold.reaction"), 0.0, 1e-9) << scenario;
  if (finals)
    for (auto& [quantity, value] : *finals) value = run.final("activate", quantity);
  return force;
}

// measured fractions of the bound (xml_scenarios/README.md): 1 fiber 1.000,
// cylinder (upright) 0.724, angled parallelepiped (oblique) 0.930, aligned
// 0.979
TEST(Architectures, Figure8aOrderingHolds) {
  test::TempDir dir{"arch"};
  const double one = max_isometric("single_fiber_isometric.xml", {}, 1, 1.0, dir);
  const double cylinder = max_isometric("mtc_cylinder_angled.xml", {{"fibers", "16"}}, 16, 0.724, dir);
  const double angled = max_isometric("mtc_parallelepiped_angled.xml", {{"fibers", "16"}}, 16, 0.930, dir);
  const double aligned = max_isometric("mtc_parallelepiped_aligned.xml", {{"fibers", "16"}}, 16, 0.979, dir);
  EXPECT_LT(one, cylinder);
  EXPECT_LT(cylinder, angled);
  EXPECT_LT(angled, aligned);
  EXPECT_LT(aligned, 16 * kFmax);
  // not only ordered: the cylinder loses a clear part of the angled box's force
  EXPECT_LT(cylinder, 0.85 * angled);
}

// The parallelepipeds lose force with their tendon (6.7 mm) narrower than
// the muscle (12.1 mm): the fibers outside its footprint are held by long
// junction bonds to its edge, and at the paper's resolution the fibers' end
// zones localise (xml_scenarios/README.md, "Why at the ends"). With a tendon
// as wide as the muscle every fiber ends on it and the closed form holds:
// F = fibers x Fmax x cos(angle), less the tendons' compliance. Measured at
// 16 fibers (deterministic runs, net forces below 10 mN): 4.799 N aligned
// (0.9998 of 16 x Fmax), 4.507 N at 20 degrees (0.9992 of 16 x Fmax x cos 20);
// with the default tendon 4.701 / 4.463 N (0.9793 of 16 x Fmax, 0.9895 of the
// cos 20 bound). The margins (at most 0.5% below the bound, measured 0.02%;
// the narrow tendon at least 1% weaker, measured 2%; the angled box within
// 0.5% of its bound, measured 0.08%) leave room for rounding and protocol
// changes, and still fail if tendon_width does not reach the builder (the
// wide runs would then give 0.979 of 16 x Fmax and 0.9895 of the cos 20
// bound). max_isometric's upper bound, 16 x Fmax (1 + 1e-9), holds here with
// 0.02% to spare: the fast protocol ends with net forces far below 1e-8 N
// (at the paper's resolution the relaxation's 1e-4 N tolerance, left over
// the tendons' free elements, gave 120.04 N for 120 N).
TEST(Architectures, TendonAsWideAsTheMuscleGivesTheParallelBound) {
  test::TempDir wide_dir{"arch_wide_tendon"}, narrow_dir{"arch_narrow_tendon"}, angled_dir{"arch_wide_angled"};
  const std::map<std::string, std::string> wide = {{"fibers", "16"}, {"tendon_width", "12.1e-3"}};
  const double aligned = max_isometric("mtc_parallelepiped_aligned.xml", wide, 16, 0.9998, wide_dir);
  EXPECT_GT(aligned, 0.995 * 16 * kFmax);
  const double narrow = max_isometric("mtc_parallelepiped_aligned.xml", {{"fibers", "16"}}, 16, 0.979, narrow_dir);
  EXPECT_LT(narrow, 0.99 * aligned);
  const double angled =
      max_isometric("mtc_parallelepiped_angled.xml", wide, 16, 0.9992 * std::cos(20.0 * M_PI / 180.0), angled_dir);
  EXPECT_NEAR(angled / (std::cos(20.0 * M_PI / 180.0) * 16 * kFmax), 1.0, 0.005);
}

// The upright construction (fibers clipped by the box's sides, most ending
// on the epimysium) loses force against the oblique one: measured 0.592 of
// the bound at 16 fibers, against 0.930 (BuildEquivalentMTC README).
TEST(Architectures, UprightAngledParallelepipedWeakerThanOblique) {
  test::TempDir dir{"arch_upright"};
  const double upright = max_isometric("mtc_parallelepiped_angled.xml", {{"fibers", "16"}, {"construction", "upright"}},
                                       16, 0.592, dir);
  // (implied by the 2% window; the oblique box's 0.930 is checked by
  // Figure8aOrderingHolds)
  EXPECT_LT(upright, 0.7 * 0.930 * 16 * kFmax);
}

// the cylinder's other reading, oblique (a cylinder along the fibers, every
// fiber from tendon to tendon): as strong per fiber as the oblique box at
// this resolution (measured 0.930 of the bound at 32 fibers, the box 0.930
// at 16; each within 2%, and the two per fiber within 2% of each other)
TEST(Architectures, ObliqueCylinderAsStrongAsTheObliqueBox) {
  test::TempDir dir{"cylinder"};
  const double oblique = max_isometric("mtc_cylinder_angled.xml", {{"fibers", "32"}, {"construction", "oblique"}}, 32,
                                       0.930, dir);
  const double box = max_isometric("mtc_parallelepiped_angled.xml", {{"fibers", "16"}}, 16, 0.930, dir);
  EXPECT_NEAR(oblique / 32, box / 16, 0.02 * box / 16);
}

// The coarse pennate MTCs at 10-40 degrees. The force falls from 20 to 30
// to 40 degrees; 10 > 20 does not hold (measured 5.100 N against 5.432 N) and
// is not asserted (xml_scenarios/README.md). Why the 10-degree MTC is the
// odd one: held at 0% strain between stiff tendons, a fiber shortens as it
// turns towards the axis, so the 10-degree fibers keep their length end to end
// (measured -1.5%, the most shortened -3.8%) while the steeper ones shorten
// more and more (-11.9 / -19.9 / -43.8% at 20 / 30 / 40 degrees;
// PennationSensor's mean_fiber_strain). At the paper's resolution the same
// (-0.1% at 10 degrees, -7.0% at 20: the README), and there the 10-degree
// fibers localise most.
TEST(Architectures, PennateForceFallsFrom20To40DegreesAndSteeperFibersShortenMore) {
  const std::map<std::string, std::string> coarse = {
      {"fibers", "24"}, {"element_radius", "1e-3"}, {"aponeurosis_layers", "1"}, {"finger_length", "1"}};
  // measured fractions of the bound (xml_scenarios/README.md)
  const std::map<std::string, double> measured = {{"10", 0.708}, {"20", 0.754}, {"30", 0.613}, {"40", 0.107}};
  std::map<std::string, double> force, shortening;
  for (const auto& [angle, fraction] : measured) {
    test::TempDir dir{"pennate" + angle};
    auto overrides = coarse;
    overrides["angle"] = angle;
    std::map<std::string, double> finals = {{"pennation.mean_fiber_strain", 0.0}};
    force[angle] = max_isometric("pennate_mtc.xml", overrides, 24, fraction, dir, 1, &finals);
    shortening[angle] = -finals["pennation.mean_fiber_strain"];
  }
  EXPECT_GT(force["20"], force["30"]);
  EXPECT_GT(force["30"], force["40"]);
  // the 10-degree fibers nearly isometric end to end; the steeper, the shorter
  EXPECT_LT(shortening["10"], 0.03);
  EXPECT_GT(shortening["20"], 0.08);
  EXPECT_GT(shortening["30"], shortening["20"]);
  EXPECT_GT(shortening["40"], shortening["30"]);
}

// Activation areas (pennate_mtc.xml's active_region: SelectRegion's whole
// fibers, ActiveFiberLaw on their set): the coarse 20-degree MTC with only
// the fibers whose centre is above (proximal) or below (distal) the middle
// activated. The model is symmetric under the half turn that swaps its
// tendons, so each half's reaction at the moving grip is the other's at the
// fixed one (measured 2.748953114 and 2.748953114 N, 2e-10 apart), and each
// gives about half the whole MTC's force (measured 0.506 of 5.432 N; the
// two halves together 1.2% more than the whole: the passive half is not
// shortened by its neighbours'). Every fiber active (the default, "1") is
// the model of the other tests (measured: the same force.csv, to the bits,
// as the scenario before it had active_region).
TEST(Architectures, PennateActivationAreasEachGiveHalfTheForce) {
  const std::map<std::string, std::string> coarse = {{"fibers", "24"},      {"element_radius", "1e-3"},
                                                     {"aponeurosis_layers", "1"}, {"finger_length", "1"},
                                                     {"angle", "20"}};
  std::map<std::string, double> reaction, fixed_reaction;
  const std::map<std::string, std::string> regions = {
      {"whole", "1"}, {"proximal", "z > (zmin + zmax) / 2"}, {"distal", "z < (zmin + zmax) / 2"}};
  const std::map<std::string, double> measured = {{"whole", 0.754}, {"proximal", 0.382}, {"distal", 0.382}};
  for (const auto& [region, where] : regions) {
    test::TempDir dir{"area_" + region};
    auto overrides = coarse;
    overrides["active_region"] = where;
    std::map<std::string, double> finals = {{"hold.reaction_fixed", 0.0}};
    reaction[region] = max_isometric("pennate_mtc.xml", overrides, 24, measured.at(region), dir, 1, &finals);
    fixed_reaction[region] = finals["hold.reaction_fixed"];
  }
  EXPECT_NEAR(reaction["proximal"], fixed_reaction["distal"], 1e-6 * reaction["proximal"]);
  EXPECT_NEAR(reaction["distal"], fixed_reaction["proximal"], 1e-6 * reaction["distal"]);
  for (const char* half : {"proximal", "distal"}) {
    EXPECT_GT(reaction[half], 0.45 * reaction["whole"]) << half;
    EXPECT_LT(reaction[half], 0.55 * reaction["whole"]) << half;
  }
  EXPECT_NEAR(reaction["proximal"] + reaction["distal"], reaction["whole"], 0.03 * reaction["whole"]);
}

// Activation areas in the aligned parallelepiped (16 fibers, active_region
// of the equivalent MTC scenarios): half its fibers, side by side (x above
// the middle, whole fibers), in parallel with the passive others, give half
// the whole MTC's force (measured 2.3533 N against 4.7007 / 2 = 2.3504 N:
// within 1%); the upper half of every fiber (active_select=elements), in
// series with the passive lower half, 0.480 of the bound (measured 2.304
// N: the active springs' pull goes round the passive half through the ECM
// and the sheath; xml_scenarios/README.md, "Activation areas").
TEST(Architectures, AlignedBoxHalfItsFibersActiveGiveHalfTheForce) {
  std::map<std::string, double> force;
  const std::map<std::string, std::vector<std::string>> regions = {
      {"whole", {"1", "fibers", "0.979"}},
      {"side", {"x > (xmin + xmax) / 2", "fibers", "0.490"}},
      {"upper", {"z > (zmin + zmax) / 2", "elements", "0.480"}}};
  for (const auto& [region, setting] : regions) {
    test::TempDir dir{"box_area_" + region};
    force[region] = max_isometric("mtc_parallelepiped_aligned.xml",
                                  {{"fibers", "16"}, {"active_region", setting[0]}, {"active_select", setting[1]}},
                                  16, std::stod(setting[2]), dir);
  }
  EXPECT_NEAR(force["side"], 0.5 * force["whole"], 0.01 * 0.5 * force["whole"]);
  EXPECT_LT(force["upper"], force["side"]);
}

// The ECM springs' section (`ecm_radius_ratio`, the MTC scenarios' Param;
// 0.84 is the calibrated alternative of xml_scenarios/README.md) reaches
// both ECM families and only them, in every MTC scenario, and the model
// feels it: the coarse 20-degree pennate MTC gives 0.784 of its bound with
// 0.84 (measured 5.644 N, 2026-12-24) against 0.754 with the default 1, 4%
// apart, outside the 2% window of max_isometric.
TEST(Architectures, EcmRadiusRatioReachesBothEcmFamilies) {
  const std::map<std::string, std::string> pennate = {{"fibers", "24"},       {"element_radius", "1e-3"},
                                                      {"aponeurosis_layers", "1"}, {"finger_length", "1"},
                                                      {"angle", "20"},        {"ecm_radius_ratio", "0.84"}};
  test::TempDir dir{"ecm_ratio"};
  max_isometric("pennate_mtc.xml", pennate, 24, 0.784, dir);  // its run folder: dir / "pennate_mtc.xml"
  for (const std::string scenario : {"mtc_parallelepiped_aligned.xml", "mtc_parallelepiped_angled.xml",
                                     "mtc_cylinder_angled.xml"}) {
    // built and run for a few steps: only the experiment as run is read
    auto run = test::run_experiment(test::scenario(scenario),
                                    {{"fibers", "16"}, {"ecm_radius_ratio", "0.84"}, {"strain", "0"},
                                     {"stretch_duration", "1e-6"}, {"settle", "0"}, {"ramp_duration", "1e-6"}},
                                    dir / scenario);
    ASSERT_EQ(run.record().status, "completed") << scenario << ": " << run.record().message;
  }
  for (const std::string scenario : {"pennate_mtc.xml", "mtc_parallelepiped_aligned.xml",
                                     "mtc_parallelepiped_angled.xml", "mtc_cylinder_angled.xml"}) {
    SCOPED_TRACE(scenario);
    // the experiment as run (every ${...} resolved), one element a line
    std::istringstream xml(test::read_text(dir / scenario / "experiment.xml"));
    std::vector<std::string> with_ratio;
    for (std::string line; std::getline(xml, line);)
      if (line.find("<BondSpring") != std::string::npos && line.find("radius_ratio=") != std::string::npos)
        with_ratio.push_back(line);
    ASSERT_EQ(with_ratio.size(), 2u);
    EXPECT_NE(with_ratio[0].find("family=\"ecm\""), std::string::npos) << with_ratio[0];
    EXPECT_NE(with_ratio[1].find("family=\"ecm_axial\""), std::string::npos) << with_ratio[1];
    for (const auto& line : with_ratio) EXPECT_NE(line.find("radius_ratio=\"0.84\""), std::string::npos) << line;
  }
}

// The structured numbering (numbering="structured") builds the same model
// in another element order: the same maximal isometric force as the Morton
// numbering up to rounding (the coarse 20-degree model: 2e-10 relative;
// at the paper's resolution, relaxed in 2 levels, 2e-8 at 20 degrees but
// 1.1% at 30, another equilibrium: bench/README.md)
TEST(Architectures, PennateStructuredNumberingGivesTheSameForce) {
  std::map<std::string, std::string> overrides = {{"fibers", "24"},          {"element_radius", "1e-3"},
                                                  {"aponeurosis_layers", "1"}, {"finger_length", "1"},
                                                  {"angle", "20"}};
  test::TempDir morton_dir{"pennate_morton"}, structured_dir{"pennate_structured"};
  const double morton = max_isometric("pennate_mtc.xml", overrides, 24, 0.754, morton_dir);
  overrides["numbering"] = "structured";
  const double structured = max_isometric("pennate_mtc.xml", overrides, 24, 0.754, structured_dir);
  EXPECT_NEAR(structured, morton, 1e-6 * morton);
  // but not the same bits (measured 5.4323385447 against 5.4323385435 N):
  // the springs are summed in another order, so the option reached the builder
  EXPECT_NE(structured, morton);
  // and in two slabs of layers (numbering_slabs, for 2 threads), on 2 threads
  overrides["numbering_slabs"] = "2";
  test::TempDir slabs_dir{"pennate_slabs"};
  const double slabs = max_isometric("pennate_mtc.xml", overrides, 24, 0.754, slabs_dir, 2);
  EXPECT_NEAR(slabs, morton, 1e-6 * morton);
}

// pictures=0 leaves out each MTC scenario's model picture and VTK snapshots
// (a sweep's points: 45 MB and 0.8 s a point at the paper's resolution);
// the default writes both.
TEST(Architectures, PicturesZeroWritesNoPictureNorSnapshots) {
  test::TempDir dir{"pictures"};
  for (const char* scenario : {"mtc_cylinder_angled.xml", "mtc_parallelepiped_aligned.xml",
                               "mtc_parallelepiped_angled.xml", "pennate_mtc.xml"}) {
    for (const char* pictures : {"0", "1"}) {
      SCOPED_TRACE(std::string(scenario) + " pictures=" + pictures);
      std::map<std::string, std::string> overrides = {{"fibers", "4"},          {"stretch_duration", "1e-6"},
                                                      {"settle", "0"},          {"ramp_duration", "1e-6"},
                                                      {"mass_scaling", "1e-6"}, {"pictures", pictures}};
      if (std::string(scenario) == "pennate_mtc.xml") {
        overrides["element_radius"] = "1e-3";
        overrides["aponeurosis_layers"] = "1";
        overrides["finger_length"] = "1";
      }
      const auto out = dir / (std::string(scenario) + pictures);
      auto run = test::run_experiment(test::scenario(scenario), overrides, out);
      ASSERT_EQ(run.record().status, "completed") << run.record().message;
      const bool wanted = std::string(pictures) == "1";
      EXPECT_EQ(std::filesystem::exists(out / "model.png"), wanted);
      EXPECT_EQ(std::filesystem::exists(out / "vtk"), wanted);
    }
  }
}

// <Experiment force_paths>: the net force on a set, split by force plugin,
// at the end of each step (force_paths.csv). On the coarse 10-degree pennate
// MTC, relaxed at 0% strain: the rows of a set add up to its total; the
// total on the moving grip is the hold's reaction (the hold cancels exactly
// that); each whole tendon receives the reaction within the relaxation's
// tolerance (1e-4 N an element), nearly all of it through the MTJ
// (measured 2026-12-24: 5.156 N of 5.102 N; the tendon-epimysium links
// -0.055 N), nothing from the fibers' own springs; a static step writes
// its rows at every converged load level, the grip's total minus that
// level's reaction; and asking for the split changes no result (the same
// bits), with the dynamic solver too.
TEST(Architectures, ForcePathsSplitTheHoldsReactionByPlugin) {
  std::map<std::string, std::string> overrides = {
      {"fibers", "24"},       {"element_radius", "1e-3"},      {"aponeurosis_layers", "1"},
      {"finger_length", "1"}, {"angle", "10"},                  {"strain", "0"},
      {"solver", "relax"},    {"load_levels", "4"},             {"force_tolerance", "1e-4"},
      {"stretch_duration", "0.05"}, {"settle", "0.1"},          {"ramp_duration", "0.1"}};
  test::TempDir plain_dir{"force_paths_plain"}, split_dir{"force_paths_split"};
  auto plain = test::run_experiment(test::scenario("pennate_mtc.xml"), overrides, plain_dir / "run");
  ASSERT_EQ(plain.record().status, "completed") << plain.record().message;
  overrides["force_paths"] = "tendon_top, tendon_top_whole,tendon_bottom_whole";
  auto split = test::run_experiment(test::scenario("pennate_mtc.xml"), overrides, split_dir / "run");
  ASSERT_EQ(split.record().status, "completed") << split.record().message;
  const double reaction = split.final("activate", "hold.reaction");
  EXPECT_EQ(reaction, plain.final("activate", "hold.reaction"));
  EXPECT_FALSE(std::filesystem::exists(plain_dir / "run" / "force_paths.csv"));

  // (step, set) -> source -> (fx, fy, fz)
  std::map<std::pair<std::string, std::string>, std::map<std::string, std::vector<double>>> rows;
  std::map<double, double> grip_by_time;  // the grip's total z by the rows' time
  std::size_t data_lines = 0;
  std::istringstream in(test::read_text(split_dir / "run" / "force_paths.csv"));
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  EXPECT_EQ(line, "step_label,time [s],set,source,line,fx [N],fy [N],fz [N]");
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::istringstream fields(line);
    for (std::string cell; std::getline(fields, cell, ',');) cells.push_back(cell);
    ASSERT_EQ(cells.size(), 8u) << line;
    // a level's rows replace the level before's: the map keeps each step's last
    rows[{cells[0], cells[2]}][cells[3]] = {std::stod(cells[5]), std::stod(cells[6]), std::stod(cells[7])};
    if (cells[2] == "tendon_top" && cells[3] == "total") grip_by_time[std::stod(cells[1])] = std::stod(cells[7]);
    ++data_lines;
  }
  ASSERT_EQ(rows.size(), 6u) << "2 steps x 3 sets";
  // a row for each converged load level (4 a step), as ForceSensor samples
  // them: the grip's total is minus that level's reaction
  EXPECT_EQ(data_lines, 2u * 4u * 3u * 10u);
  {
    std::istringstream sensor(test::read_text(split_dir / "run" / "force.csv"));
    std::string row;
    std::getline(sensor, row);  // header: time [s],step,step_label,hold.reaction [N],...
    std::size_t levels = 0;
    while (std::getline(sensor, row)) {
      std::vector<std::string> cells;
      std::istringstream fields(row);
      for (std::string cell; std::getline(fields, cell, ',');) cells.push_back(cell);
      ASSERT_GE(cells.size(), 4u) << row;
      const double time = std::stod(cells[0]), level_reaction = std::stod(cells[3]);
      ASSERT_TRUE(grip_by_time.count(time)) << "no force_paths rows at t = " << time;
      EXPECT_NEAR(grip_by_time[time], -level_reaction, 1e-9 * std::abs(level_reaction) + 1e-12) << time;
      ++levels;
    }
    EXPECT_EQ(levels, grip_by_time.size());
  }
  for (const auto& [where, sources] : rows) {
    // the 9 force plugins of pennate_mtc.xml (7 BondSprings, SphereContact,
    // ActiveFiberLaw) and the total
    ASSERT_EQ(sources.size(), 10u) << where.first << " " << where.second;
    ASSERT_TRUE(sources.count("total"));
    for (int c = 0; c < 3; ++c) {
      double sum = 0.0, scale = 0.0;
      for (const auto& [source, f] : sources)
        if (source != "total") {
          sum += f[c];
          scale += std::abs(f[c]);
        }
      EXPECT_NEAR(sum, sources.at("total")[c], 1e-12 * (scale + 1e-30)) << where.second << " component " << c;
    }
  }
  const auto& grip = rows[{"activate", "tendon_top"}];
  EXPECT_NEAR(grip.at("total")[2], -reaction, 1e-9 * reaction);
  const auto& top = rows[{"activate", "tendon_top_whole"}];
  const auto& bottom = rows[{"activate", "tendon_bottom_whole"}];
  EXPECT_NEAR(top.at("total")[2], -reaction, 1e-3);
  EXPECT_NEAR(bottom.at("total")[2], reaction, 1e-3);
  EXPECT_NEAR(top.at("BondSpring family=mtj")[2], -reaction, 0.05 * reaction);
  EXPECT_EQ(top.at("BondSpring family=fiber")[2], 0.0);
  EXPECT_EQ(top.at("ActiveFiberLaw family=fiber")[2], 0.0);
  // at 0% strain nothing pulls before the activation
  for (const auto& [source, f] : rows[{"stretch", "tendon_top_whole"}]) EXPECT_NEAR(f[2], 0.0, 1e-9) << source;

  // The dynamic solver: the split is of the last time step's forces, before
  // the integration moves the elements, so the grip's total is minus the
  // reaction the hold took from the same forces, and every quantity of every
  // step (ActiveFiberLaw's mean force and SphereContact's pairs among them,
  // which the plugins publish from their last call) is the same bits with
  // and without it (a short stretch to +5% and a short ramp: 0.6 s each)
  overrides = {{"fibers", "24"},      {"element_radius", "1e-3"},      {"aponeurosis_layers", "1"},
               {"finger_length", "1"}, {"strain", "0.05"},              {"stretch_duration", "0.004"},
               {"settle", "0.002"},    {"ramp_duration", "0.004"},      {"solver", "dynamic"}};
  test::TempDir dynamic_plain{"force_paths_dynamic_plain"}, dynamic_split{"force_paths_dynamic_split"};
  auto a = test::run_experiment(test::scenario("pennate_mtc.xml"), overrides, dynamic_plain / "run");
  overrides["force_paths"] = "tendon_top";
  auto b = test::run_experiment(test::scenario("pennate_mtc.xml"), overrides, dynamic_split / "run");
  ASSERT_EQ(b.record().status, "completed") << b.record().message;
  ASSERT_EQ(a.record().steps.size(), b.record().steps.size());
  for (std::size_t k = 0; k < a.record().steps.size(); ++k)
    EXPECT_EQ(a.record().steps[k].quantities, b.record().steps[k].quantities) << a.record().steps[k].label;
  std::istringstream dynamic_in(test::read_text(dynamic_split / "run" / "force_paths.csv"));
  std::map<std::string, double> grip_total;
  while (std::getline(dynamic_in, line)) {
    std::vector<std::string> cells;
    std::istringstream fields(line);
    for (std::string cell; std::getline(fields, cell, ',');) cells.push_back(cell);
    if (cells.size() == 8 && cells[3] == "total") grip_total[cells[0]] = std::stod(cells[7]);
  }
  for (const char* step : {"stretch", "activate"}) {
    const double r = b.final(step, "hold.reaction");
    EXPECT_GT(r, 1.0) << step;
    EXPECT_NEAR(grip_total[step], -r, 1e-12 * r) << step;
  }
}

}  // namespace
}  // namespace myodem
