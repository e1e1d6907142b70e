#!/usr/bin/env bash
# A virtual environment with ObsPy from PyPI for the tests that speak to the
# project's SeedLink server as the field's clients do (tests/obspy_seedlink.rs).
# Usage: scripts/obspy-venv.sh DIR   (idempotent: an existing one is kept)
set -euo pipefail
dir="$1"
version="1.5.2"
if [ -x "$dir/bin/python" ] && "$dir/bin/python" -c "import obspy, sys; sys.exit(obspy.__version__ != '$version')" 2>/dev/null; then
    exit 0
fi
rm -rf "$dir"
python3 -m venv "$dir"
"$dir/bin/pip" install --quiet --disable-pip-version-check "obspy==$version"
