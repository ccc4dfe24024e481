#!/bin/bash
# Makes schmidt2004-gen3-lumen.ply, the example mesh anatomy: the built-in
# tree's generations 0-3 (15 branches), the exact SDF of their capsules'
# union at 0.5 mm, its zero level set by flying edges, then VTK's windowed
# sinc smoothing (20 iterations, pass band 0.05): a flying-edges surface
# has stair-stepped creases where two capsules meet and facets on the small
# bronchi, which the wet look's sharp highlight shows as jagged, lighter
# patches at branch entrances. The smoothing moves the trachea's wall by
# 0.02 mm (sd of its radius) and rounds the creases, as real carinas are.
#
# usage: make-gen3-lumen.sh ENDOGUIDE_BINARY OUT.ply
# needs: /usr/bin/python3 with VTK (Debian's python3-vtk9)
set -euo pipefail
if [ $# -ne 2 ]; then
  echo "usage: $0 ENDOGUIDE_BINARY OUT.ply" >&2
  exit 2
fi
endoguide=$1
out=$2
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
awk -F, 'NR == 1 || $4 <= 3' "$here/schmidt2004-human-bronchial-tree.csv" >"$work/gen3.csv"
echo '{"anatomy": {"tree": "gen3.csv", "sdf_spacing_mm": 0.5}}' >"$work/gen3.json"
"$endoguide" --no-cache inspect "$work/gen3.json" --mesh "$work/raw.ply" >/dev/null
/usr/bin/python3 - "$work/raw.ply" "$work/smooth.vtp" <<'EOF'
import sys
import vtk

reader = vtk.vtkPLYReader()
reader.SetFileName(sys.argv[1])
smooth = vtk.vtkWindowedSincPolyDataFilter()
smooth.SetInputConnection(reader.GetOutputPort())
smooth.SetNumberOfIterations(20)
smooth.SetPassBand(0.05)
smooth.NormalizeCoordinatesOn()
smooth.FeatureEdgeSmoothingOff()
smooth.BoundarySmoothingOff()
smooth.NonManifoldSmoothingOn()
writer = vtk.vtkXMLPolyDataWriter()
writer.SetFileName(sys.argv[2])
writer.SetInputConnection(smooth.GetOutputPort())
writer.SetDataModeToBinary()
if not writer.Write():
    sys.exit("smoothing failed: " + sys.argv[2])
EOF
# Written back through endoguide: its PLY (binary, mm), the mesh as it reads it.
"$endoguide" --no-cache inspect "$work/smooth.vtp" --mesh "$work/out.ply" >/dev/null
mv "$work/out.ply" "$out"
