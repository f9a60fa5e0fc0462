# SphereContact: linear penalty contact between overlapping unbonded spheres.
myodem_add_plugin(SphereContact SOURCES sphere_contact.cc)
