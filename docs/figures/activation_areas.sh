#!/bin/sh
# docs/figures/activation_areas.png: activation areas as the MTC scenarios'
# pictures show them (the set `fibers_active` in yellow): the pennate MTC at 20 deg
# with the fibers of its proximal half active, and the aligned
# parallelepiped with half its fibers, side by side. The paper's resolution,
# built only (a few time steps); ImageMagick's convert and montage put the
# two pictures side by side. About 20 s.
#   docs/figures/activation_areas.sh [build folder]
set -eu
root=$(cd "$(dirname "$0")/../.." && pwd)
myodem=${1:-$root/build}/bin/myodem
for tool in convert montage; do
  command -v "$tool" >/dev/null || { echo "activation_areas.sh: needs ImageMagick's $tool (apt-get install imagemagick)" >&2; exit 1; }
done
[ -x "$myodem" ] || { echo "activation_areas.sh: $myodem not built (scripts/build.sh)" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
draw() {  # scenario, region, title
  "$myodem" run "$root/xml_scenarios/$1.xml" --quiet --out "$work/$1" --set strain=0 --set stretch_duration=1e-6 \
    --set settle=0 --set ramp_duration=1e-6 --set vtk_every=1000000000 --set "active_region=$2" \
    --set picture_highlight=fibers_active --set "title=$3"
  convert "$work/$1/model.png" -trim +repage "$work/$1.png"
}
draw pennate_mtc "z > (zmin + zmax) / 2" "Pennate MTC, 20 deg: proximal half active"
draw mtc_parallelepiped_aligned "x > (xmin + xmax) / 2" "Aligned box: half the fibers active"
montage "$work/pennate_mtc.png" "$work/mtc_parallelepiped_aligned.png" -tile 2x1 -geometry x900+30+15 -depth 8 \
  "$root/docs/figures/activation_areas.png"
echo "wrote $root/docs/figures/activation_areas.png"
