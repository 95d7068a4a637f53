#!/usr/bin/env bash
# The Ray executor against the local one (docs/scale.md), on a 2-node local
# Ray cluster inside a network namespace of its own (Ray advertises the
# machine's address; root or user namespaces needed for `unshare -n`).
# Usage: bash bench/batch_ray.sh [REPEAT]   (PYTHON: a Python with parvo[ray])
set -euo pipefail
cd "$(dirname "$0")/.."
PY="${PYTHON:-python3}"
"$PY" -c 'import parvo, ray' || { echo 'batch_ray.sh: needs parvo and ray: pip install "./python[ray]"' >&2; exit 2; }
exec unshare -n sh -c "ip link set lo up && exec '$PY' bench/batch_ray.py ${1:-3}"
