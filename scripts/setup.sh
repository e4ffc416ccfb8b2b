#!/usr/bin/env bash
# One-time set-up on a fresh machine: system libraries, a virtual environment, the package.
# Called by `make demo` and `make test`; safe to run again (it only does what is missing).
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=${VENV:-.venv}
PYTHON=${PYTHON:-python3}

need_lib() { ! ldconfig -p 2>/dev/null | grep -q "$1"; }

# open3d needs libusb-1.0 at import time; pybullet's EGL renderer and open3d want libgomp.
missing=()
need_lib libusb-1.0.so.0 && missing+=(libusb-1.0-0)
need_lib libgomp.so.1 && missing+=(libgomp1)
# the monitor's browser tests drive the system Chromium through Playwright (its own download
# is not reachable here)
command -v chromium >/dev/null || missing+=(chromium)
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing system libraries: ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && command -v sudo >/dev/null && SUDO="sudo"
  if ! $SUDO apt-get install -y -q "${missing[@]}" >/dev/null 2>&1; then
    $SUDO apt-get update -q >/dev/null
    $SUDO apt-get install -y -q "${missing[@]}" >/dev/null
  fi
fi

if [ ! -x "$VENV/bin/python" ]; then
  echo "setup: creating $VENV with $($PYTHON --version)"
  "$PYTHON" -m venv "$VENV"
  "$VENV/bin/python" -m pip install -q --upgrade pip
fi
echo "setup: installing adl-exec and its dependencies into $VENV"
"$VENV/bin/python" -m pip install -q -e ".[dev]"
"$VENV/bin/python" -c "import open3d, ompl, pinocchio, toppra, ruckig, pybullet, py_trees, cv2" \
  2>/dev/null || { echo "setup: an import failed; see: $VENV/bin/python -c 'import open3d'"; exit 1; }
touch "$VENV/.installed"
echo "setup: done"
