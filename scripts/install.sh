# Sourced by demo.sh and test.sh, always with one argument (possibly ""): create .venv if missing
# and install pathsweep into it with the extras named in $1 (building the Rust core).
PYTHON=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
    echo "creating .venv with $("$PYTHON" --version 2>&1)"
    "$PYTHON" -m venv .venv
fi
echo "installing pathsweep${1:+ with extras [$1]} (builds the Rust core; minutes the first time)"
.venv/bin/python -m pip install --quiet --disable-pip-version-check --upgrade pip
.venv/bin/python -m pip install --quiet --disable-pip-version-check ".${1:+[$1]}"
