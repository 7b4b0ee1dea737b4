#!/usr/bin/env bash
# Run the tests against other versions of the physics and RL libraries than the installed ones, on the CPU:
#   bash scripts/test_with_versions.sh [PYTEST ARGS ...]        (default: -m "not slow")
# A GPU host may carry older wheels than a developer's machine (the one of docs/benchmarks.md has warp-lang
# 1.19.0, mujoco 4.0.1, mujoco-warp 4.0.0); an API that moved between them fails there only, after the
# machine was started. VERSIONS overrides the pins; the venv (VENV, default /tmp/leggedrl-versions) reuses
# this machine's other packages (torch, hydra, ...) and keeps its own Warp kernel cache.
set -euo pipefail
cd "$(dirname "$0")/.."
VERSIONS=${VERSIONS:-"warp-lang==1.19.0 mujoco==4.0.1 mujoco-warp==4.0.0 torchrl==0.15.0 tensordict==0.15.7"}
VENV=${VENV:-/tmp/leggedrl-versions}
[ -x "$VENV/bin/python" ] || python -m venv --system-site-packages "$VENV"
# shellcheck disable=SC2086
"$VENV/bin/pip" install -q $VERSIONS
"$VENV/bin/python" -c "import warp, mujoco, mujoco_warp, torchrl, tensordict; print('testing with warp', \
warp.__version__, 'mujoco', mujoco.__version__, 'torchrl', torchrl.__version__, 'tensordict', tensordict.__version__)"
[ $# -gt 0 ] || set -- -m "not slow"
WARP_CACHE_PATH=${WARP_CACHE_PATH:-$VENV/warp-cache} PYTHONPATH=$PWD \
  "$VENV/bin/python" -m pytest -q -p no:cacheprovider "$@"
