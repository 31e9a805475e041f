#!/usr/bin/env bash
# The explorer's browser tests (part of .ci/run): Debian's Chromium, installed when missing;
# playwright-core from the npm registry at the version package-lock.json pins (it downloads no
# browser); the release binary. Screenshots and measurements go to target/browser/.
set -euo pipefail
cd "$(dirname "$0")"
# Debian's packages for what is missing: the browser, and Node.js with npm if the machine has
# none (playwright-core needs Node.js 18 or later; Debian 12 ships 18).
missing=()
command -v chromium >/dev/null 2>&1 || missing+=(chromium)
command -v node >/dev/null 2>&1 || missing+=(nodejs)
command -v npm >/dev/null 2>&1 || missing+=(npm)
if [ ${#missing[@]} -gt 0 ]; then
    sudo=""
    [ "$(id -u)" = 0 ] || sudo="sudo"
    export DEBIAN_FRONTEND=noninteractive
    echo "installing ${missing[*]} from Debian's packages"
    $sudo apt-get install -y --no-install-recommends "${missing[@]}" \
        || { $sudo apt-get update && $sudo apt-get install -y --no-install-recommends "${missing[@]}"; }
fi
npm ci --no-audit --no-fund --loglevel=error
(cd ../.. && cargo build --locked --release --bin skidpad)
node explorer.test.mjs ../../target/release/skidpad
