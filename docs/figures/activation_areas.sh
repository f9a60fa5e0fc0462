#!/bin/sh
# docs/figures/activation_areas.png: activation areas as the MTC scenarios'
# pictures show them (the set `fibers_active` in yellow): the pennate MTC at 20 deg
# with the fibers of its proximal half active, and the aligned
# parallelepiped with half its fibers, side by side. The paper's resolution,
# built only (a few time steps); ImageMagick's convert and montage put the
# two pictures side by side. About 20 s.
#   docs/figures/activation_areas.sh [build folder]
set -eu
. "$(dirname "$0")/pictures.sh"
pictures_setup activation_areas.sh "${1:-}"
built_picture pennate_mtc --set "active_region=z > (zmin + zmax) / 2" --set picture_highlight=fibers_active \
  --set "title=Pennate MTC, 20 deg: proximal half active"
built_picture mtc_parallelepiped_aligned --set "active_region=x > (xmin + xmax) / 2" \
  --set picture_highlight=fibers_active --set "title=Aligned box: half the fibers active"
montage "$work/pennate_mtc.png" "$work/mtc_parallelepiped_aligned.png" -tile 2x1 -geometry x900+30+15 -depth 8 \
  "$root/docs/figures/activation_areas.png"
echo "wrote $root/docs/figures/activation_areas.png"
