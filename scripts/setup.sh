#!/usr/bin/env bash
# Set up vibroacoustic on a fresh Debian/Ubuntu machine, or re-check an existing set-up.
#
#   1. Debian packages: MUMPS (sequential) and an optimised BLAS for the MUMPS solver
#      back-end; the OpenGL/X11 client libraries that the gmsh wheel links against.
#   2. The package itself, editable, with the MUMPS bindings and the test tools.
#
# Safe to re-run: packages already present are not reinstalled. Prints each step.
# Environment: PYTHON (default python3), VIBROACOUSTIC_EXTRAS (default "mumps,test").
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
python="${PYTHON:-python3}"
extras="${VIBROACOUSTIC_EXTRAS:-mumps,test}"
say() { printf '==> %s\n' "$*"; }

apt_packages=(
    libmumps-seq-dev libopenblas0-pthread pkg-config            # MUMPS + BLAS for python-mumps
    libglu1-mesa libgl1 libopengl0 libxrender1 libxcursor1      # libraries libgmsh.so needs
    libxft2 libxinerama1 libxext6 libxfixes3 libx11-6
)

if command -v apt-get >/dev/null 2>&1; then
    # shellcheck source=scripts/apt_packages.sh
    source "$here/scripts/apt_packages.sh"
    apt_install "${apt_packages[@]}"
else
    say "apt-get not found: install MUMPS (sequential), OpenBLAS and the OpenGL/X11 client"
    say "libraries yourself; continuing with the Python packages"
fi

say "$python -m pip install -e $here[$extras]"
"$python" -m pip install --quiet --disable-pip-version-check -e "$here[$extras]"
if command -v pyenv >/dev/null 2>&1; then
    pyenv rehash  # make the 'vibroacoustic' command visible through pyenv's shims
fi

say "checking the installation"
"$python" - <<'PY'
import gmsh, skfem, vibroacoustic
from vibroacoustic.solve import available_backends
print(f"    vibroacoustic {vibroacoustic.__version__}, scikit-fem {skfem.__version__}, "
      f"gmsh {gmsh.__version__}; solver back-ends: {', '.join(available_backends())}")
PY
say "set-up complete"
