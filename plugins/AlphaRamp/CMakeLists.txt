myodem_add_plugin(AlphaRamp SOURCES alpha_ramp.cc)
