#!/usr/bin/env bash
# Build pathsweep and run every test: the Rust workspace (cargo) and then the Python suite
# (pytest). Exits non-zero on the first failure. Under CI=true, tests marked `slow` are skipped
# unless PATHSWEEP_SLOW=1.
set -euo pipefail
cd "$(dirname "$0")/.."

source scripts/install.sh test test-release

# The report's browser test (tests/test_report_browser.py) drives the system chromium through
# Playwright; install Debian's package when it is missing and we may (root, apt-get).
if ! command -v chromium >/dev/null 2>&1 && [ "$(id -u)" = "0" ] && command -v apt-get >/dev/null 2>&1; then
    echo "installing chromium (for the report's browser test)"
    { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; } ||
        echo "warning: could not install chromium; the browser test will fail under CI" >&2
fi

echo "cargo test"
# The binding crate is a Python extension module and cannot link a test binary on its own;
# its behaviour is covered by the Python tests below. The test-release profile (Cargo.toml) is
# release code without the link-time optimisation that every test binary would redo.
cargo test --profile test-release --workspace --exclude pathsweep-bindings

echo "pytest"
pytest_args=(-q)
if [ "${CI:-}" = "true" ] && [ "${PATHSWEEP_SLOW:-}" != "1" ]; then
    pytest_args+=(-m "not slow")
fi
.venv/bin/python -m pytest "${pytest_args[@]}"
