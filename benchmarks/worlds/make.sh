#!/usr/bin/env bash
# Rebuilds the meshes the scenario files in this directory point to, under meshes/ (gitignored):
# the generated worlds (`hoverplan scenario generate`) and the third-party meshes, installed from
# their Debian packages, converted to OBJ (assimp-utils for AC3D and IFC, meshtool.py for
# SuperTuxKart's SPM) and turned into z-up metres. Safe to run again: every output is rewritten
# from its source, and a package already installed is not installed again.
#
#   benchmarks/worlds/make.sh                 # builds hoverplan (release) if HOVERPLAN is unset
#   HOVERPLAN=/path/to/hoverplan benchmarks/worlds/make.sh
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
out=$here/meshes
tool="python3 $here/meshtool.py"
mkdir -p "$out/gen" "$out/tmp"

if [ -z "${HOVERPLAN:-}" ]; then
    (cd "$root" && cargo build --release -q -p hoverplan-cli)
    HOVERPLAN=${CARGO_TARGET_DIR:-$root/target}/release/hoverplan
fi

# Debian packages, installed when missing (as root, or with sudo).
need() {
    local missing=()
    for p in "$@"; do
        dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
    done
    [ ${#missing[@]} -eq 0 ] && return 0
    local sudo=""
    [ "$(id -u)" -eq 0 ] || sudo=sudo
    $sudo apt-get update -q
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
}

# --- Generated worlds: <kind> <triangles> <seed> -> meshes/gen/<kind>-<triangles>-s<seed>/ ----------
gen() {
    local dir="$out/gen/$1-$2-s$3"
    mkdir -p "$dir"
    "$HOVERPLAN" -q scenario generate --kind "$1" --triangles "$2" --seed "$3" "$dir"
}
gen cave 20000 3
gen cave 200000 7
gen city 20000 1
gen city 100000 4
gen rooms 5000 1
gen rooms 5000 2
gen forest 20000 1
gen forest 20000 5
gen stairs 10000 1
gen stairs 10000 2

# --- Third-party meshes (benchmarks/worlds/README.md lists package, version, path, licence) ----------
need assimp-utils assimp-testmodels supertuxkart-data flightgear-data-base
stk=/usr/share/games/supertuxkart/data/tracks
fg=/usr/share/games/flightgear

# The FZK-Haus of the Karlsruhe Institute of Technology (IFC), y-up metres out of assimp.
assimp export /usr/share/assimp/models/IFC/AC14-FZK-Haus.ifc "$out/tmp/fzk-haus.obj" > /dev/null
$tool xform "$out/tmp/fzk-haus.obj" "$out/fzk-haus.obj" --yup

# SuperTuxKart's Ancient Colosseum Labyrinth (battle arena): its walls in an 80 x 80 m part.
$tool spm2obj "$stk/ancient_colosseum_labyrinth/ancient_colosseum_labyrinth_track.spm" "$out/tmp/labyrinth.obj"
$tool xform "$out/tmp/labyrinth.obj" "$out/stk-labyrinth.obj" --lhyup --crop " -110,-100,-3,-30,-15,14"

# SuperTuxKart's Old Mine: the tunnel around the bend of driveline quads 57 to 75 (quads.xml).
$tool spm2obj "$stk/mines/mines_track.spm" "$out/tmp/mines.obj"
$tool xform "$out/tmp/mines.obj" "$out/stk-mine-tunnel.obj" --lhyup --crop "100,-280,-25,180,-180,15"

# FlightGear's 60 x 70 m military hangar with an Airbus A320 parked inside, nose to the door.
assimp export "$fg/Scenery/Models/Military/mil-hangar-60x70-sand.ac" "$out/tmp/hangar.obj" > /dev/null
assimp export "$fg/Scenery/Models/Aircraft/A320-TAP.ac" "$out/tmp/a320.obj" > /dev/null
$tool xform "$out/tmp/hangar.obj" "$out/tmp/hangar-z.obj" --yup
$tool xform "$out/tmp/a320.obj" "$out/tmp/a320-z.obj" --yup --rotz 90 --move 0,-8,0
$tool merge "$out/fg-hangar-a320.obj" "$out/tmp/hangar-z.obj" "$out/tmp/a320-z.obj"

rm -rf "$out/tmp"
echo "meshes rebuilt in $out"
