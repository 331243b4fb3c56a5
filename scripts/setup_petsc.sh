#!/usr/bin/env bash
# The optional "petsc" solver back-end (vibroacoustic.solve.petsc, docs/cluster.md): Debian's
# complex PETSc 3.18 with its MUMPS and Open MPI, and petsc4py 3.18 built against it.
#
#   bash scripts/setup_petsc.sh        # after scripts/setup.sh
#
# Measured on the 2-core machine: about 2.5 min of apt-get and 3 min building petsc4py.
# Safe to re-run. Environment: PYTHON (default python3).
set -euo pipefail

python="${PYTHON:-python3}"
petsc_dir=/usr/lib/petscdir/petsc3.18/x86_64-linux-gnu-complex
say() { printf '==> %s\n' "$*"; }

# shellcheck source=scripts/apt_packages.sh
source "$(dirname "${BASH_SOURCE[0]}")/apt_packages.sh"
apt_install libpetsc-complex-dev libopenmpi-dev openmpi-bin

if "$python" -c "import petsc4py" 2>/dev/null; then
    say "petsc4py already installed"
else
    say "building petsc4py 3.18 against $petsc_dir"
    "$python" -m pip install --quiet --disable-pip-version-check wheel "cython<3"
    PETSC_DIR="$petsc_dir" PETSC_ARCH="" "$python" -m pip install --quiet \
        --disable-pip-version-check --no-build-isolation "petsc4py==3.18.5"
fi

say "checking the back-end"
"$python" - <<'PY'
from vibroacoustic.solve.petsc import import_petsc
petsc = import_petsc()
print("    PETSc", ".".join(map(str, petsc.Sys.getVersion())), "with", petsc.ScalarType.__name__,
      "scalars")
PY
say "petsc back-end ready: python3 -m pytest -m petsc"
