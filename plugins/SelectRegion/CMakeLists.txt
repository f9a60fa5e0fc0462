# SelectRegion: a named set of the elements (or whole fibers) in a region.
myodem_add_plugin(SelectRegion SOURCES select_region.cc)
