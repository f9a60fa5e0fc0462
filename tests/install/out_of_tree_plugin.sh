#!/usr/bin/env bash
# The installed SDK, end to end, as a user sees it:
#   1. cmake --install <build> --prefix <work>/prefix   (no root: under the build tree)
#   2. configure and build examples/constant_pull against that prefix
#      (find_package(myodem) + myodem_add_plugin, same compiler and generator)
#   3. <prefix>/bin/myodem plugins: the installed built-in plugins are found in
#      <prefix>/lib/myodem/plugins, and the example through MYODEM_PLUGIN_PATH
#   4. <prefix>/bin/myodem run fiber_creep.xml: exit 0, and the quantities the
#      example plugin published are in creep.csv and run.json, with the
#      closed-form equilibrium and the load's ramp (check_fiber_creep.py)
#   5. the same plugin found through <Experiment plugin_path="...">
#
# usage: out_of_tree_plugin.sh BUILD_DIR SOURCE_DIR WORK_DIR CMAKE GENERATOR
#                              MAKE_PROGRAM CXX_COMPILER [PYTHON]
set -euo pipefail

if [[ $# -lt 7 ]]; then
  echo "usage: $0 BUILD_DIR SOURCE_DIR WORK_DIR CMAKE GENERATOR MAKE_PROGRAM CXX_COMPILER [PYTHON]" >&2
  exit 2
fi
build_dir=$1
source_dir=$2
work=$3
cmake=$4
generator=$5
make_program=$6
cxx=$7
python=${8:-python3}

example=$source_dir/examples/constant_pull
prefix=$work/prefix
plugin_build=$work/build-plugin
here=$(cd "$(dirname "$0")" && pwd)

fail() {
  echo "FAIL: $*" >&2
  exit 1
}
# run a command quietly; show its output only if it fails
quiet() {
  local log=$1
  shift
  if ! "$@" >"$log" 2>&1; then
    cat "$log" >&2
    fail "command failed: $*"
  fi
}

# the environment of the user, not of whoever runs ctest
unset MYODEM_PLUGIN_PATH LD_LIBRARY_PATH CMAKE_PREFIX_PATH myodem_DIR

# 0. the build must be complete (ctest runs after a full build)
[[ -x $build_dir/bin/myodem ]] ||
  fail "$build_dir/bin/myodem is missing: build first (ninja -C $build_dir)"
shopt -s nullglob
built_plugins=("$build_dir"/plugins/*.so)
shopt -u nullglob
[[ ${#built_plugins[@]} -gt 0 ]] ||
  fail "no built-in plugins in $build_dir/plugins: build first (ninja -C $build_dir)"

rm -rf "$work"
mkdir -p "$work"
cd "$work"

# 1. install
echo "-- cmake --install $build_dir --prefix $prefix"
quiet "$work/install.log" "$cmake" --install "$build_dir" --prefix "$prefix"
for f in bin/myodem include/myodem/plugin.h include/myodem/model.h \
         include/myodem/params.h include/myodem/error.h include/myodem/version.h \
         lib/cmake/myodem/myodemConfig.cmake lib/cmake/myodem/myodemConfigVersion.cmake \
         lib/cmake/myodem/myodemTargets.cmake lib/cmake/myodem/MyodemPlugin.cmake; do
  [[ -e $prefix/$f ]] || fail "not installed: $prefix/$f"
done
shopt -s nullglob
libs=("$prefix"/lib*/libmyodem.so)
installed_plugins=("$prefix"/lib*/myodem/plugins/*.so)
shopt -u nullglob
[[ ${#libs[@]} -eq 1 ]] || fail "not installed: $prefix/lib/libmyodem.so"
[[ ${#installed_plugins[@]} -eq ${#built_plugins[@]} ]] ||
  fail "${#built_plugins[@]} plugins built in $build_dir/plugins but ${#installed_plugins[@]} installed in $prefix/lib/myodem/plugins"
builtin_names=()
for p in "${installed_plugins[@]}"; do builtin_names+=("$(basename "$p" .so)"); done
echo "-- installed: ${#installed_plugins[@]} built-in plugins (${builtin_names[*]})"

# the installed binary must take libmyodem from the prefix (RPATH $ORIGIN/../lib)
if command -v ldd >/dev/null; then
  where=$(ldd "$prefix/bin/myodem" | awk '/libmyodem\.so/ {print $3}')
  [[ -n $where && $where != not ]] ||
    fail "$prefix/bin/myodem: libmyodem not found by the loader (RPATH \$ORIGIN/../lib?)"
  [[ $(realpath "$where") == "$(realpath "$prefix")"/* ]] ||
    fail "$prefix/bin/myodem loads libmyodem from $where, not from the prefix (RPATH?)"
fi

# 2. the example, against the installed package only
echo "-- configure and build examples/constant_pull against $prefix"
quiet "$work/configure.log" "$cmake" -S "$example" -B "$plugin_build" \
  -G "$generator" -DCMAKE_MAKE_PROGRAM="$make_program" \
  -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF
found=$(sed -n 's/^myodem_DIR:PATH=//p' "$plugin_build/CMakeCache.txt")
[[ $(realpath "$found") == "$(realpath "$prefix")"/* ]] ||
  fail "find_package(myodem) found $found, not the installed package in $prefix"
quiet "$work/build.log" "$cmake" --build "$plugin_build"
plugin=$plugin_build/plugins/ConstantPull.so
[[ -f $plugin ]] || fail "the example did not produce $plugin"

# 3. plugin discovery by the installed binary
echo "-- $prefix/bin/myodem plugins"
listing=$("$prefix/bin/myodem" plugins) || fail "myodem plugins: exit status $?"
for name in "${builtin_names[@]}"; do
  grep -q "^$name " <<<"$listing" || {
    echo "$listing" >&2
    fail "myodem plugins does not list the built-in plugin $name"
  }
done
grep -q '^ConstantPull ' <<<"$listing" &&
  fail "ConstantPull is listed without MYODEM_PLUGIN_PATH"
# the built-ins must come from the installed folder, not from the build tree
for name in "${builtin_names[@]}"; do
  from=$("$prefix/bin/myodem" describe "$name" | sed -n 's/^library: //p')
  [[ $(realpath "$from") == "$(realpath "$prefix")"/lib*/myodem/plugins/* ]] ||
    fail "the installed myodem loads $name from $from, not from $prefix/lib/myodem/plugins"
done

export MYODEM_PLUGIN_PATH=$plugin_build/plugins
listing=$("$prefix/bin/myodem" plugins) || fail "myodem plugins: exit status $?"
grep -q '^ConstantPull ' <<<"$listing" || {
  echo "$listing" >&2
  fail "MYODEM_PLUGIN_PATH=$MYODEM_PLUGIN_PATH myodem plugins does not list ConstantPull"
}
for name in "${builtin_names[@]}"; do
  grep -q "^$name " <<<"$listing" || fail "with MYODEM_PLUGIN_PATH set, $name is no longer listed"
done
from=$("$prefix/bin/myodem" describe ConstantPull | sed -n 's/^library: //p')
[[ $(realpath "$from") == "$(realpath "$plugin")" ]] ||
  fail "ConstantPull comes from $from, expected $plugin"

# 4. the example experiment
echo "-- $prefix/bin/myodem run fiber_creep.xml"
status=0
"$prefix/bin/myodem" run "$example/fiber_creep.xml" --out "$work/run" --quiet \
  >"$work/run.log" 2>&1 || status=$?
if [[ $status -ne 0 ]]; then
  cat "$work/run.log" >&2
  fail "myodem run fiber_creep.xml: exit status $status (expected 0)"
fi
"$python" "$here/check_fiber_creep.py" "$work/run" || fail "the results of fiber_creep.xml are wrong"

# 5. the other way to find it: <Experiment plugin_path="..."> relative to the
#    XML file, without MYODEM_PLUGIN_PATH (a short run: it only has to load)
echo "-- <Experiment plugin_path=\"../build-plugin/plugins\">, no MYODEM_PLUGIN_PATH"
unset MYODEM_PLUGIN_PATH
mkdir -p "$work/xml"
sed 's|<Experiment format="1"|<Experiment format="1" plugin_path="../build-plugin/plugins"|' \
  "$example/fiber_creep.xml" >"$work/xml/fiber_creep.xml"
grep -q 'plugin_path="../build-plugin/plugins"' "$work/xml/fiber_creep.xml" ||
  fail "could not add plugin_path to the copy of fiber_creep.xml"
status=0
"$prefix/bin/myodem" run "$work/xml/fiber_creep.xml" --set duration=1e-4 \
  --out "$work/run-plugin-path" --quiet >"$work/run-plugin-path.log" 2>&1 || status=$?
if [[ $status -ne 0 ]]; then
  cat "$work/run-plugin-path.log" >&2
  fail "myodem run with plugin_path: exit status $status (expected 0)"
fi
grep -q '"top.force"' "$work/run-plugin-path/run.json" ||
  fail "run with plugin_path: top.force missing from run.json"

echo "PASS: installed SDK, out-of-tree plugin, installed plugins, example run"
