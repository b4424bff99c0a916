# Sourced by demo.sh and test.sh, always with one argument (possibly ""): create .venv if missing
# and install pathsweep into it with the extras named in $1 (building the Rust core). A second
# argument names the Cargo profile to build the core with (default: release, as in
# pyproject.toml): test.sh builds it with test-release, the profile `cargo test` uses, so that
# the core and its dependencies are compiled once for both (a fresh CI run compiled them twice).
PYTHON=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
    echo "creating .venv with $("$PYTHON" --version 2>&1)"
    "$PYTHON" -m venv .venv
fi
echo "installing pathsweep${1:+ with extras [$1]} (builds the Rust core; minutes the first time)"
.venv/bin/python -m pip install --quiet --disable-pip-version-check --upgrade pip
MATURIN_PEP517_ARGS="${2:+--profile $2}" .venv/bin/python -m pip install --quiet --disable-pip-version-check ".${1:+[$1]}"
