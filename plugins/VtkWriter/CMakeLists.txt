# VtkWriter: VTK XML PolyData snapshots and a .pvd time series for ParaView.
myodem_add_plugin(VtkWriter SOURCES vtk_writer.cc)
