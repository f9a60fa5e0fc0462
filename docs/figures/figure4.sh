#!/bin/sh
# docs/figures/figure4_architectures.png: the paper's Figure 4 as the project
# draws it. Builds each architecture at the paper's resolution (400 fibers)
# with its scenario's defaults, as the scenario's ModelPicture draws it
# (epimysium hidden), and puts the five pictures side by side, trimmed
# (ImageMagick's convert and montage, Debian package imagemagick). About a minute.
#   docs/figures/figure4.sh [build folder]
set -eu
root=$(cd "$(dirname "$0")/../.." && pwd)
myodem=${1:-$root/build}/bin/myodem
for tool in convert montage; do
  command -v "$tool" >/dev/null || { echo "figure4.sh: needs ImageMagick's $tool (apt-get install imagemagick)" >&2; exit 1; }
done
[ -x "$myodem" ] || { echo "figure4.sh: $myodem not built (scripts/build.sh)" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
pictures=""
for scenario in single_fiber_isometric mtc_parallelepiped_aligned mtc_parallelepiped_angled mtc_cylinder_angled pennate_mtc; do
  # the picture is drawn at the start; the steps are made a few time steps long
  # the single fiber draws its picture only when asked (pictures=1)
  extra=""
  [ "$scenario" = single_fiber_isometric ] && extra="--set pictures=1"
  # shellcheck disable=SC2086
  "$myodem" run "$root/xml_scenarios/$scenario.xml" --quiet --out "$work/$scenario" $extra \
    --set strain=0 --set stretch_duration=1e-6 --set settle=0 --set ramp_duration=1e-6 --set vtk_every=1000000000
  # the plot without its white margins
  convert "$work/$scenario/model.png" -trim +repage "$work/$scenario.png"
  pictures="$pictures $work/$scenario.png"
done
# shellcheck disable=SC2086
montage $pictures -tile 5x1 -geometry x900+30+15 -depth 8 "$root/docs/figures/figure4_architectures.png"
echo "wrote $root/docs/figures/figure4_architectures.png"
