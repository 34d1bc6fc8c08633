#!/usr/bin/env bash
# Regenerate everything in reference/ (45-90 min on one core; see verification/README.md).
# Usage: bash verification/regenerate.sh          (after bash verification/setup.sh)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
py="$here/.venv/bin/python"
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1
cd "$here/.."
"$py" verification/uniaxial_cube.py
"$py" verification/cantilever_modal.py
"$py" verification/punch.py punch_offset
"$py" verification/punch.py punch_centred      # also writes punch_centred_quarter_*
"$py" verification/check_references.py
