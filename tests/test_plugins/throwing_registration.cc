// A library whose registration function throws a std::exception.
#include <stdexcept>

#include "myodem/plugin.h"

MYODEM_PLUGIN_LIBRARY(throwing_registration) { throw std::runtime_error("deliberate failure in registration"); }
