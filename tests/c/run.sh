#!/usr/bin/env bash
# Builds the C host against fmi-headers/ and runs it on QuadFormation.fmu for 1 s.
#   tests/c/run.sh [QuadFormation.fmu]    (default: target/fmu/QuadFormation.fmu)
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
fmu="${1:-$root/target/fmu/QuadFormation.fmu}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cc -std=c99 -Wall -Wextra -pedantic -Werror -I"$root/fmi-headers" "$root/tests/c/host.c" -o "$work/host" -ldl
mkdir "$work/fmu"
python3 -c 'import sys, zipfile; zipfile.ZipFile(sys.argv[1]).extractall(sys.argv[2])' "$fmu" "$work/fmu"
"$work/host" "$work/fmu"
