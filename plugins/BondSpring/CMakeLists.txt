myodem_add_plugin(BondSpring SOURCES bond_spring.cc)
