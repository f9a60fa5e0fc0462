// How many cores this process may use.
#pragma once

namespace myodem {

// The CPUs of this process's affinity mask (taskset, a cluster job's
// cpuset), or the machine's cores if the mask cannot be read; at least 1.
int usable_cores();

}  // namespace myodem
