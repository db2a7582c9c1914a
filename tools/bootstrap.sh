#!/usr/bin/env bash
# Creates .venv in the repository and installs lightgap into it (editable), with
# the test extra and a libLLVM wheel. Idempotent; run by the Makefile on first use.
set -euo pipefail
cd "$(dirname "$0")/.."

pick_python() {
  for cand in ${PYTHON:-} python3.11 python3.12 python3.13 python3.10 python3; do
    if command -v "$cand" >/dev/null 2>&1 &&
       "$cand" -c 'import sys; sys.exit(0 if sys.version_info >= (3, 10) else 1)' 2>/dev/null; then
      echo "$cand"; return 0
    fi
  done
  return 1
}

PY=$(pick_python) || { echo "bootstrap: error: no Python >= 3.10 found (install python3.11)" >&2; exit 2; }

if [[ ! -x .venv/bin/python ]]; then
  echo "bootstrap: creating .venv with $($PY --version)"
  if ! "$PY" -m venv .venv 2>/dev/null; then
    rm -rf .venv
    # Debian ships venv/ensurepip separately.
    if [[ $(id -u) == 0 ]] && command -v apt-get >/dev/null; then
      ver=$("$PY" -c 'import sys; print(f"{sys.version_info[0]}.{sys.version_info[1]}")')
      apt-get update -qq && (apt-get install -y -qq "python${ver}-venv" || apt-get install -y -qq python3-venv)
      "$PY" -m venv .venv
    else
      echo "bootstrap: error: '$PY -m venv' failed; install the python3-venv package" >&2; exit 2
    fi
  fi
fi

.venv/bin/python -m pip install -q --upgrade pip >/dev/null 2>&1 || true
extras="test,raster"
if [[ $(uname -s) == Linux && $(uname -m) == x86_64 ]]; then extras="$extras,llvm"; fi
echo "bootstrap: installing lightgap[$extras] into .venv"
.venv/bin/python -m pip install -q -e ".[$extras]"

# Without the wheel (another architecture), a system libLLVM >= 16 is the way to the fast backend.
if [[ $extras != *llvm* ]] && ! ls /usr/lib/*/libLLVM-1[6-9]*.so* /usr/lib/*/libLLVM*.so.2* >/dev/null 2>&1; then
  if [[ $(id -u) == 0 ]] && command -v apt-get >/dev/null; then
    apt-get update -qq && apt-get install -y -qq libllvm19 || echo "bootstrap: libllvm19 unavailable; lightgap will use scalar_rgb"
  fi
fi
# The report's browser test (headless Chromium) and the raster method's headless OpenGL (Mesa's EGL).
if [[ $(id -u) == 0 ]] && command -v apt-get >/dev/null; then
  missing=()
  [[ -x /usr/bin/chromium ]] || missing+=(chromium)
  [[ -x /usr/bin/chromedriver ]] || missing+=(chromium-driver)
  ls /usr/lib/*/libEGL_mesa.so.0 >/dev/null 2>&1 || missing+=(libegl-mesa0 libegl1)
  ls /usr/lib/*/dri/swrast_dri.so >/dev/null 2>&1 || missing+=(libgl1-mesa-dri)
  if (( ${#missing[@]} )); then
    echo "bootstrap: apt-get install ${missing[*]} (browser test, headless OpenGL)"
    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}") ||
      echo "bootstrap: warning: could not install ${missing[*]}; the browser test and the raster method will say so and skip"
  fi
fi
# drjit reads DRJIT_LIBLLVM_PATH only when it is imported: a .pth file sets it to the probed libLLVM at
# interpreter start, so `import mitsuba` before `import local_shading` is safe in this environment too.
rm -f .venv/lib/python*/site-packages/lightgap_llvm.pth
.venv/bin/python -c "import local_shading as lg; from local_shading import backend; p = backend.install_pth(lg.BACKEND); print('bootstrap: wrote', p) if p else None"
echo "bootstrap: checking the rendering backend"
.venv/bin/lightgap doctor --quiet || echo "bootstrap: warning: lightgap runs on the slow scalar backend (see 'lightgap doctor')"
