myodem_add_plugin(BuildFiber SOURCES build_fiber.cc)
