#!/usr/bin/env bash
# Installs what the llvmpipe peers (../shared/peers) need: Mesa's EGL and
# software rasterizer from apt, and the pinned Python packages from pip.
# Idempotent: whatever is already there is left alone. matplotlib (for the
# bar plot of bench/run.py) is optional; without it run.py draws with Pillow.
#
#   bash bench/install_peers.sh [PEERS_DIR]     (default: <repo>/../shared/peers)
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
peers="${1:-$here/../../shared/peers}"
if [ -d "$peers" ]; then peers="$(cd "$peers" && pwd)"; fi
req="$peers/requirements.txt"

# pip, retrying past PEP 668 ("externally managed") on a distribution Python.
pip_install() {
    python3 -m pip install -q "$@" || python3 -m pip install -q --break-system-packages "$@"
}

# Debian packages: install only those missing.
apt_pkgs=(libegl1 libegl-mesa0 libgl1-mesa-dri)
missing=()
for p in "${apt_pkgs[@]}"; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
        missing+=("$p")
    fi
done
if ((${#missing[@]})); then
    echo "install_peers: apt-get install ${missing[*]}"
    sudo=""
    if [ "$(id -u)" != 0 ]; then sudo="sudo"; fi
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "${missing[@]}"
else
    echo "install_peers: apt packages present (${apt_pkgs[*]})"
fi

# Python packages: pip is a no-op for requirements already satisfied.
if [ -f "$req" ]; then
    if python3 - "$req" <<'PY'
import sys
from importlib.metadata import version, PackageNotFoundError
ok = True
for line in open(sys.argv[1]):
    line = line.split("#")[0].strip()
    if not line:
        continue
    name, _, want = line.partition("==")
    try:
        have = version(name.strip())
    except PackageNotFoundError:
        ok = False
        continue
    if want and have != want.strip():
        ok = False
sys.exit(0 if ok else 1)
PY
    then
        echo "install_peers: pip requirements satisfied ($req)"
    else
        echo "install_peers: pip install -r $req"
        pip_install -r "$req"
    fi
else
    echo "install_peers: no $req; installing numpy pillow moderngl glcontext"
    pip_install numpy pillow moderngl glcontext
fi

# Optional: matplotlib for the plot.
if ! python3 -c "import matplotlib" 2>/dev/null; then
    echo "install_peers: pip install matplotlib (optional)"
    pip_install matplotlib || echo "install_peers: matplotlib not installed; run.py will draw with Pillow"
fi

# Check: a headless llvmpipe context.
python3 - "$peers" <<'PY'
import sys
sys.path.insert(0, sys.argv[1])
from gl_context import create_context
ctx, backend = create_context()
print(f"install_peers: OK: {ctx.info['GL_RENDERER']} via {backend}")
PY
