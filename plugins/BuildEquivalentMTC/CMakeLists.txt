# BuildEquivalentMTC: the equivalent MTCs of the paper's Figure 4 (2-4).
myodem_add_plugin(BuildEquivalentMTC SOURCES build_equivalent_mtc.cc)
