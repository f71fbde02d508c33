#!/usr/bin/env bash
# Headless Chromium and its WebDriver for the browser tests (tests/web/): Debian's packages, no browser
# download of a test tool's own. Idempotent and quiet: exits 0 at once when both are already installed.
# Needs root (apt-get), as on the CI machine. Called by .ci/run before the test suite.
set -euo pipefail
have() { command -v "$1" >/dev/null 2>&1; }
if have chromium && have chromedriver; then
  exit 0
fi
if [ "$(id -u)" != 0 ]; then
  echo "install-browser: chromium/chromedriver missing and not root: run 'apt-get install chromium chromium-driver'" >&2
  exit 1
fi
export DEBIAN_FRONTEND=noninteractive
echo "[install-browser] installing chromium and chromium-driver (apt)"
log=$(mktemp)
if ! { apt-get update -qq && apt-get install -y -qq --no-install-recommends chromium chromium-driver \
        fonts-dejavu-core; } >"$log" 2>&1; then
  cat "$log" >&2
  rm -f "$log"
  exit 1
fi
rm -f "$log"
have chromium && have chromedriver
