<?xml version="1.0" encoding="UTF-8"?>
<!--
  The benchmark model as an ordinary experiment: a cubic lattice of spheres
  (default 25 x 20 x 20 = 10,000 elements, 83,130 springs to the 6 face and
  12 edge neighbours), its bottom layer fixed and its top layer pulled to a
  small strain, with viscous damping. `myodem run FILE with the profile option` prints the
  time of each phase; bench/README.md compares the spring kernel with LAMMPS.
-->
<Experiment format="1" name="bench_lattice" out_dir="runs" damping="${damping}">
  <Param name="nx" value="25" unit="1" doc="elements along x"/>
  <Param name="ny" value="20" unit="1" doc="elements along y"/>
  <Param name="nz" value="20" unit="1" doc="elements along z"/>
  <Param name="renumber" value="none" doc="element order: none (natural, BuildLattice's default) or morton"/>
  <Param name="steps" value="2000" unit="1" doc="time steps to run"/>
  <Param name="damping" value="100" unit="1/s" doc="global viscous damping"/>

  <Step label="build">
    <BuildLattice nx="${nx}" ny="${ny}" nz="${nz}" spacing="1e-3" density="1000" renumber="${renumber}"/>
  </Step>
  <BondSpring family="lattice" young_modulus="1e6"/>
  <IsometricHold fixed="bottom" moving="top" strain="0.01" stretch_duration="${steps}*2e-6"/>
  <ForceSensor file="force.csv" every="100" quantities="hold.reaction,kinetic_energy,elastic_energy"/>
  <Step label="pull" duration="${steps}*1e-6" time_step="1e-6"/>
</Experiment>
