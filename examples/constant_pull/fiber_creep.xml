<?xml version="1.0" encoding="UTF-8"?>
<!--
  Creep of a passive fiber under a dead load: the single-fiber MTC of
  xml_scenarios/single_fiber_isometric.xml (one fiber spring of 134 mm, a
  stiff tendon spring at each end), free in space, pulled apart by two
  opposite ConstantPull loads of the same magnitude on its two tendon
  extremities. The load rises over 'ramp', the global damping settles the
  fiber, and at equilibrium the fiber spring carries the load:

    fiber.strain = load / (E A),   A = pi r^2   (BondSpring: k = E A / l0)

  = 1e-3 / (37.44e3 * pi * (0.3e-3)^2) = 0.0945 with the values below.

  Needs the ConstantPull plugin of this folder:
    MYODEM_PLUGIN_PATH=build-plugin/plugins myodem run fiber_creep.xml
  (or add plugin_path="../../build-plugin/plugins" to <Experiment>).
-->
<Experiment format="1" name="fiber_creep" out_dir="runs" damping="${damping}">
  <Param name="load" value="1e-3" unit="N" doc="dead load on each tendon extremity"/>
  <Param name="ramp" value="2e-3" unit="s" doc="time for the load to reach its value"/>
  <Param name="element_radius" value="0.3e-3" unit="m" doc="sphere radius"/>
  <Param name="fiber_length" value="0.134" unit="m" doc="rest length of the fiber"/>
  <Param name="damping" value="1600" unit="1/s" doc="global viscous damping (about critical for the fiber mode)"/>
  <Param name="duration" value="0.025" unit="s" doc="simulated time"/>

  <Step label="build">
    <BuildFiber element_radius="${element_radius}" fiber_length="${fiber_length}" fiber_springs="1"/>
  </Step>

  <BondSpring family="fiber" young_modulus="37.44e3" compression_ratio="1e-3"/>
  <BondSpring family="tendon" young_modulus="800e6"/>
  <!-- the top extremity is pulled up (+z), the bottom one down (-z) -->
  <ConstantPull name="top" set="tendon_top" force="${load}" axis="z" ramp="${ramp}"/>
  <ConstantPull name="bottom" set="tendon_bottom" force="-${load}" axis="z" ramp="${ramp}"/>
  <ForceSensor file="creep.csv" every="1000"
               quantities="top.force,top.displacement,bottom.displacement,fiber.strain,fiber.length,elastic_energy,kinetic_energy"/>

  <Step label="creep" duration="${duration}"/>
</Experiment>
