# BuildPennateMTC: the pennate muscle-tendon complex (tendons, aponeuroses,
# finger-like MTJ, fibers at the pennation angle, epimysium).
myodem_add_plugin(BuildPennateMTC SOURCES build_pennate_mtc.cc)
