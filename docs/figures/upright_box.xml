<!-- The picture of plugins/BuildEquivalentMTC/README.md ("Upright"): myodem run docs/figures/upright_box.xml -->
<Experiment format="1" name="upright_box">
  <Step label="build"><BuildEquivalentMTC shape="parallelepiped" construction="upright" fiber_angle="20" fibers="36" muscle_length="0.036" tendon_length="0.004"/></Step>
  <BondSpring family="fiber" young_modulus="37.44e3"/>
  <ModelPicture file="upright.png" hide="epimysium" bonds="true" bond_families="fiber,mtj" view_rot_x="90" view_rot_z="0" width="700" height="800" sphere_scale="0.3" title="Upright box, fibers at 20 deg (36 fibers, a 36 mm long muscle): fiber springs and junctions, seen along y"/>
  <Step label="step" duration="1e-9" time_step="1e-9"/>
</Experiment>
