#!/bin/sh
# docs/figures/figure4_architectures.png: the paper's Figure 4 as the project
# draws it. Builds each architecture at the paper's resolution (400 fibers)
# with its scenario's defaults, as the scenario's ModelPicture draws it
# (epimysium hidden), and puts the five pictures side by side, trimmed
# (ImageMagick's convert and montage, Debian package imagemagick). About a minute.
#   docs/figures/figure4.sh [build folder]
set -eu
. "$(dirname "$0")/pictures.sh"
pictures_setup figure4.sh "${1:-}"
pictures=""
for scenario in single_fiber_isometric mtc_parallelepiped_aligned mtc_parallelepiped_angled mtc_cylinder_angled pennate_mtc; do
  # the single fiber draws its picture only when asked (pictures=1)
  if [ "$scenario" = single_fiber_isometric ]; then
    built_picture "$scenario" --set pictures=1
  else
    built_picture "$scenario"
  fi
  pictures="$pictures $work/$scenario.png"
done
# shellcheck disable=SC2086
montage $pictures -tile 5x1 -geometry x900+30+15 -depth 8 "$root/docs/figures/figure4_architectures.png"
echo "wrote $root/docs/figures/figure4_architectures.png"
