#!/usr/bin/env bash
# Installs the Debian packages a test needs when they are missing:
#   scripts/debian-packages.sh PACKAGE...
# e.g. `prometheus` (tests/prometheus.rs), `chromium chromium-driver`
# (tests/operators_page.rs). Needs root (apt-get); says so and fails
# otherwise. Packages already installed are left as they are.
set -euo pipefail
missing=()
for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
if [ "$(id -u)" -ne 0 ]; then
    echo "installing ${missing[*]} needs root (apt-get); run as root or install them first" >&2
    exit 1
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
# The packages' own services are not started: a test starts what it needs
# with its own configuration.
policy=/usr/sbin/policy-rc.d
restore=0
if [ ! -e "$policy" ]; then
    printf '#!/bin/sh\nexit 101\n' > "$policy"
    chmod +x "$policy"
    restore=1
fi
trap '[ $restore -eq 1 ] && rm -f "$policy"' EXIT
apt-get install -y -qq --no-install-recommends "${missing[@]}"
