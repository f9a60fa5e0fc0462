# Built-in plugins: one folder each, each a shared object loaded like a
# user's plugin. Each links only the SDK (myodem_sdk).
add_subdirectory(BuildFiber)
add_subdirectory(BuildLattice)
add_subdirectory(BondSpring)
add_subdirectory(ActiveFiberLaw)
add_subdirectory(AlphaRamp)
add_subdirectory(IsometricHold)
add_subdirectory(ForceSensor)
add_subdirectory(SphereContact)
add_subdirectory(BuildPennateMTC)
add_subdirectory(BuildEquivalentMTC)
