myodem_add_plugin(ForceSensor SOURCES force_sensor.cc)
