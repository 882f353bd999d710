#!/usr/bin/env bash
# Parallel HDF5 for mpisph on Debian/Ubuntu: Debian's MPICH and MPICH-built HDF5, then mpi4py and
# h5py compiled from source against them, into the virtualenv VENV (created if missing).
#
#     sudo tools/install_parallel_hdf5.sh .venv-phdf5      # about 5 minutes on 2 cores
#     .venv-phdf5/bin/pip install -e '.[test,vis]'
#     .venv-phdf5/bin/python -c 'import h5py; print(h5py.get_config().mpi)'   # True
#
# Never mix this with the MPICH wheel from PyPI (the 'mpich' extra): two MPI libraries in one
# process crash at MPI_Init. The venv gets bin/mpiexec running Debian's mpiexec.mpich so that
# the tests (tests/conftest.py) launch ranks with the MPI that mpi4py was built against.
set -euo pipefail
VENV=${1:?usage: $0 VENV_DIR}
PYTHON=${PYTHON:-python3}

need=()
for pkg in libhdf5-mpich-dev mpich pkg-config python3-dev python3-venv build-essential; do
    dpkg -s "$pkg" >/dev/null 2>&1 || need+=("$pkg")
done
if ((${#need[@]})); then
    SUDO=""
    [ "$(id -u)" -eq 0 ] || SUDO=sudo
    echo "install_parallel_hdf5: apt-get install ${need[*]}"
    $SUDO apt-get update -q
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${need[@]}"
fi

MPICC=$(command -v mpicc.mpich)
MPIEXEC=$(command -v mpiexec.mpich)
# Debian installs the MPICH build of HDF5 beside the serial one, under its own pkg-config name
HDF5_PC=hdf5-mpich
pkg-config --exists "$HDF5_PC" || { echo "install_parallel_hdf5: pkg-config finds no $HDF5_PC" >&2; exit 1; }

[ -x "$VENV/bin/python" ] || "$PYTHON" -m venv "$VENV"
PIP=("$VENV/bin/python" -m pip install --disable-pip-version-check -q)
"${PIP[@]}" --upgrade pip
# h5py is built without build isolation so that it compiles against the mpi4py installed here,
# which therefore has to come first; its build tools are installed by hand for the same reason
"${PIP[@]}" --upgrade setuptools wheel "Cython>=3" numpy pkgconfig
# these wrappers spend their time in MPI and HDF5, not in their own code: -O1 builds about twice
# as fast as the default -O3 (set CFLAGS to choose otherwise)
export CFLAGS=${CFLAGS:--O1 -g0}
# The two wheels built here are kept in a cache of their own, named after the HDF5 and Python they
# were built for, so a second venv on the same machine (CI runs) installs in seconds. pip's own
# wheel cache is not used: it keys a wheel by its source only, and would hand back a serial h5py.
PYVER=$("$VENV/bin/python" -c 'import sys; print(f"{sys.version_info[0]}.{sys.version_info[1]}")')
WHEELS=${MPISPH_PHDF5_WHEELS:-${XDG_CACHE_HOME:-$HOME/.cache}/mpisph/phdf5-wheels}
WHEELS=$WHEELS/hdf5-$(pkg-config --modversion "$HDF5_PC")-py$PYVER
mkdir -p "$WHEELS"
FROM_CACHE=("${PIP[@]}" --no-index --find-links "$WHEELS")
BUILD=("$VENV/bin/python" -m pip wheel --disable-pip-version-check -q --no-deps --no-cache-dir -w "$WHEELS")
compgen -G "$WHEELS/mpi4py-*.whl" >/dev/null || MPICC="$MPICC" "${BUILD[@]}" --no-binary=mpi4py mpi4py
"${FROM_CACHE[@]}" mpi4py
# h5py compiles against the mpi4py just installed
compgen -G "$WHEELS/h5py-*.whl" >/dev/null || HDF5_MPI=ON CC="$MPICC" HDF5_PKGCONFIG_NAME="$HDF5_PC" \
    "${BUILD[@]}" --no-binary=h5py --no-build-isolation h5py
"${FROM_CACHE[@]}" h5py
# a wrapper, not a symlink: hydra looks for its proxy beside the path it was started as
rm -f "$VENV/bin/mpiexec"
printf '#!/bin/sh\nexec %s "$@"\n' "$MPIEXEC" > "$VENV/bin/mpiexec"
chmod +x "$VENV/bin/mpiexec"

"$VENV/bin/python" - <<'PY' || { rm -rf "$WHEELS"; echo "install_parallel_hdf5: the stack does not work;" \
    "its cached wheels are deleted, run again to rebuild them" >&2; exit 1; }
import h5py
import mpi4py
from mpi4py import MPI

assert h5py.get_config().mpi, "h5py was built without MPI"
print(f"install_parallel_hdf5: h5py {h5py.__version__} on HDF5 {h5py.version.hdf5_version} with MPI "
      f"({MPI.Get_library_version().splitlines()[0]}), mpi4py {mpi4py.__version__}")
PY
