# BuildLattice: a cubic lattice of spheres bonded to face and edge neighbours.
myodem_add_plugin(BuildLattice SOURCES build_lattice.cc)
