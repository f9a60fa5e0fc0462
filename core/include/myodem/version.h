// myodem SDK: version numbers.
//
// MYODEM_SDK_ABI_VERSION changes whenever a header of the SDK changes a type a
// plugin sees (State, Model, Params, Plugin, Context, Registry). The loader
// refuses a plugin built against another ABI version, naming both.
#pragma once

#define MYODEM_VERSION_MAJOR 0
#define MYODEM_VERSION_MINOR 1
#define MYODEM_VERSION_PATCH 0
#define MYODEM_VERSION_STRING "0.1.0"

#define MYODEM_SDK_ABI_VERSION 4

namespace myodem {
inline constexpr int kSdkAbiVersion = MYODEM_SDK_ABI_VERSION;
inline constexpr const char* kVersion = MYODEM_VERSION_STRING;
}  // namespace myodem
