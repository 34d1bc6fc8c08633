#!/usr/bin/env bash
# Create verification/.venv and install the pinned FEM toolchain.
# Usage (from the repository root or anywhere): bash verification/setup.sh
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
python3 -m venv "$here/.venv"
"$here/.venv/bin/python" -m pip install --quiet --upgrade pip
"$here/.venv/bin/python" -m pip install --quiet -r "$here/requirements.txt"
"$here/.venv/bin/python" -c "import skfem, meshio, numpy, scipy, matplotlib; print('scikit-fem', skfem.__version__, 'ok')"
