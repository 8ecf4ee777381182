#!/bin/sh
# The sensitivity table of docs/foundation-3d.md: one calibration a line, each with one
# key of the 3D model changed from the default (the paper's tunnel, paper-case3).
# Usage: sh docs/scripts/foundation-3d.sh [trackdyn binary]   (about two minutes)
set -e
bin=${1:-target/release/trackdyn}
out=${TMPDIR:-/tmp}/trackdyn-foundation-3d
echo "| variant | k, half model (N/m^2) | k, whole section (MPa) | 3D tunnel settlement (mm) | 3D rail settlement (mm) |"
echo "|---|---|---|---|---|"
run() {
  label=$1; shift
  "$bin" calibrate-foundation --force --out "$out" --set output.vtk=false "$@" > /dev/null
  python3 - "$out/calibration.json" "$label" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
print(f"| {sys.argv[2]} | {d['stiffness_n_per_m2']:.4e} | {d['stiffness_whole_section_mpa']:.2f} | "
      f"{d['settlement_3d_mm']:.4f} | {d['rail_settlement_3d_mm']:.3f} |")
PY
}
run "default"
run "block halved (20 m wide, 15 m below)" --set soil.block_half_width_m=20 --set soil.depth_below_invert_m=15
run "block doubled (80 m wide, 60 m below)" --set soil.block_half_width_m=80 --set soil.depth_below_invert_m=60
run "block 160 m wide, 120 m below" --set soil.block_half_width_m=160 --set soil.depth_below_invert_m=120 --set mesh.soil_radial_elements=14
run "only the base: 60 m below" --set soil.depth_below_invert_m=60
run "only the side: 80 m wide" --set soil.block_half_width_m=80
for nu in 0.25 0.30 0.40 0.45; do run "Poisson ratio $nu" --set soil.poisson_ratio=$nu; done
for c in 5.0 20.0; do run "cover $c m" --set soil.cover_m=$c; done
for e in 20.0 120.0; do run "soil modulus $e MPa" --set soil.youngs_modulus_mpa=$e; done
for f in 0.5 2.0; do run "fill $f m thick" --set fill.thickness_m=$f; done
for l in 200.0 450.0; do run "model length $l m" --set model.length_m=$l; done
run "measure: section mean" --set model.tunnel_measure='"section-mean"'
run "mat thickness 0.06 m (same stiffness)" --set mat.thickness_m=0.06
run "pad 0.30 m long" --set model.pad_length_m=0.30
run "scenario paper-case7 (CA mortar)" --scenario paper-case7
