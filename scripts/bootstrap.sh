#!/usr/bin/env bash
# Set up everything panosuncg needs on a fresh Debian machine: libLLVM >= 16 for
# Dr.Jit's CPU backend (through apt when we are root), a virtual environment, the
# CPU build of torch 2.13.0, and an editable install of the package with its full
# toolkit and test tools (`.[full,dev]`).
set -euo pipefail
cd "$(dirname "$0")/.."
VENV="${VENV:-.venv}"
PYTHON="${PYTHON:-python3}"

have_llvm() {
  [ -n "${DRJIT_LIBLLVM_PATH:-}" ] && [ -f "$DRJIT_LIBLLVM_PATH" ] && return 0
  local f  # any one of these will do (`ls` of them all fails when one pattern matches nothing)
  for f in /usr/lib/x86_64-linux-gnu/libLLVM-1[6-9].so* /usr/lib/x86_64-linux-gnu/libLLVM-2[0-9].so* \
           /usr/lib/llvm-1[6-9]/lib/libLLVM*.so* /usr/lib/llvm-2[0-9]/lib/libLLVM*.so*; do
    [ -e "$f" ] && return 0
  done
  return 1
}
if ! have_llvm; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    echo "[bootstrap] installing libllvm19 (Dr.Jit's CPU backend needs LLVM >= 16)"
    apt-get install -y -qq libllvm19 >/dev/null 2>&1 || { apt-get update -qq && apt-get install -y -qq libllvm19; }
  else
    echo "[bootstrap] warning: no libLLVM >= 16 found; install it (Debian: apt-get install libllvm19)" >&2
  fi
fi

if [ ! -x "$VENV/bin/python" ]; then
  echo "[bootstrap] creating $VENV"
  "$PYTHON" -m venv "$VENV"
fi
PIP="$VENV/bin/pip"
"$VENV/bin/python" -c "import torch" 2>/dev/null || {
  echo "[bootstrap] installing torch==2.13.0 (CPU)"
  "$PIP" install -q torch==2.13.0
}
echo "[bootstrap] installing panosuncg (editable) and its dependencies"
"$PIP" install -q -c scripts/constraints.txt -e '.[full,dev]'
touch "$VENV/.bootstrapped"
