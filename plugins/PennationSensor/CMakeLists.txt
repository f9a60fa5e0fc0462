# PennationSensor: fiber angles to the MTC axis, as quantities.
myodem_add_plugin(PennationSensor SOURCES pennation_sensor.cc)
