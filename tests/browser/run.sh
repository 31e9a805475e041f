#!/usr/bin/env bash
# The explorer's browser tests (part of .ci/run): Debian's Chromium, installed when missing;
# playwright-core from the npm registry at the version package-lock.json pins (it downloads no
# browser); the release binary. Screenshots and measurements go to target/browser/.
set -euo pipefail
cd "$(dirname "$0")"
if ! command -v chromium >/dev/null 2>&1; then
    sudo=""
    [ "$(id -u)" = 0 ] || sudo="sudo"
    export DEBIAN_FRONTEND=noninteractive
    $sudo apt-get install -y --no-install-recommends chromium \
        || { $sudo apt-get update && $sudo apt-get install -y --no-install-recommends chromium; }
fi
npm ci --no-audit --no-fund --loglevel=error
(cd ../.. && cargo build --locked --release --bin skidpad)
node explorer.test.mjs ../../target/release/skidpad
