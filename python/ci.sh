#!/usr/bin/env bash
# The Python package's test suite, run by .ci/run: build the abi3 wheel with maturin (in its own
# venv, installed here when missing), install it into a fresh venv with the test dependencies
# (python/requirements-test.txt, from PyPI), run pytest against the command line's JSON, and run
# the example. Needs only python3 with pip and the Rust toolchain.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
BUILD=target/py-build
TEST=target/py-test
if [ ! -x "$BUILD/bin/maturin" ]; then
    "$PY" -m venv "$BUILD"
    "$BUILD/bin/pip" install -q "maturin>=1.5,<2"
fi
rm -rf target/wheels
CARGO_TARGET_DIR=target "$BUILD/bin/maturin" build --release --locked -o target/wheels -i "$BUILD/bin/python"
# A fresh venv every time: the wheel must install into a clean environment.
rm -rf "$TEST"
"$PY" -m venv "$TEST"
"$TEST/bin/pip" install -q -r python/requirements-test.txt
"$TEST/bin/pip" install -q target/wheels/skidpad-*.whl
# From outside the checkout, so `import skidpad` is the installed wheel, not python/skidpad.
(cd target && "../$TEST/bin/python" -m pytest -q -p no:cacheprovider ../python/tests)
"$TEST/bin/python" examples/python/fig2_and_sweep.py --out target/python-example
