#!/usr/bin/env bash
# Builds PiPlant.fmu (FMI 2.0 Co-Simulation, linux64) from pi_plant.c and modelDescription.xml
# against fmi-headers/.   tests/fmu/pi_plant/build.sh OUT.fmu [--cs-only]
# --cs-only leaves the Model Exchange functions out of the library (a Co-Simulation-only FMU).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../../.." && pwd)"
out="$1"
defines=()
if [ "${2:-}" = "--cs-only" ]; then defines=(-DPI_PLANT_CS_ONLY); fi
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/binaries/linux64"
cc -std=c99 -O2 -Wall -Wextra -pedantic -Werror -fPIC -shared -fvisibility=hidden \
  "${defines[@]}" -I"$root/fmi-headers" "$here/pi_plant.c" -o "$work/binaries/linux64/pi_plant.so" -lm
cp "$here/modelDescription.xml" "$work/"
mkdir -p "$(dirname "$out")"
python3 - "$work" "$out" <<'PY'
import os, sys, zipfile
work, out = sys.argv[1], sys.argv[2]
tmp = out + ".tmp"
with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
    for name in ["modelDescription.xml", "binaries/linux64/pi_plant.so"]:
        z.write(os.path.join(work, name), name)
os.replace(tmp, out)
PY
