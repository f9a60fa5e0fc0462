# Sourced by figure4.sh and activation_areas.sh (not run on its own):
# checks ImageMagick and the build, makes a scratch folder, and draws a
# scenario's model picture on the built model.
#   . "$(dirname "$0")/pictures.sh"; pictures_setup NAME [build folder]
#   built_picture SCENARIO [--set ...]   ->  $work/SCENARIO.png, trimmed
pictures_setup() {  # the calling script's name, the build folder (default: build)
  script=$1
  root=$(cd "$(dirname "$0")/../.." && pwd)
  myodem=${2:-$root/build}/bin/myodem
  for tool in convert montage; do
    command -v "$tool" >/dev/null || { echo "$script: needs ImageMagick's $tool (apt-get install imagemagick)" >&2; exit 1; }
  done
  [ -x "$myodem" ] || { echo "$script: $myodem not built (scripts/build.sh)" >&2; exit 1; }
  work=$(mktemp -d)
  trap 'rm -rf "$work"' EXIT
}

built_picture() {  # scenario, then --set options; the picture is drawn at the start, the steps a few time steps long
  scenario=$1
  shift
  "$myodem" run "$root/xml_scenarios/$scenario.xml" --quiet --out "$work/$scenario" \
    --set strain=0 --set stretch_duration=1e-6 --set settle=0 --set ramp_duration=1e-6 --set vtk_every=1000000000 "$@"
  # the plot without its white margins
  convert "$work/$scenario/model.png" -trim +repage "$work/$scenario.png"
}
