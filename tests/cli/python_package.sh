# The Python package installed as a user would (`make python` into a fresh virtual environment
# with the system's numpy): it reads every format, writes photons that gmm-init and gmm-fit take
# (python/tests/test_reader.py, against the installed copy), and the README's examples run.
source "$(dirname "$0")/common.bash"
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
PY=${PYTHON:-}
if [ -z "$PY" ]; then
    for p in $(type -ap python3); do "$p" -c 'import numpy, venv' 2>/dev/null && { PY=$p; break; }; done
fi
[ -n "$PY" ] || fail "no python3 with numpy and venv"
"$PY" -m venv --system-site-packages venv || fail "venv (Debian: python3-venv)"
# `make python` (as the README says), then pip from a copy of python/ alone (a reinstall).
cp -r "$ROOT/python" src
make -s -C "$ROOT" python PYTHON="$PWD/venv/bin/python" > install.log 2>&1 \
    || { cat install.log; fail "make python"; }
venv/bin/python -m pip install -q --no-build-isolation --no-index ./src > install2.log 2>&1 \
    || { cat install2.log; fail "pip install --no-build-isolation ./python"; }
here=$PWD; where=$(cd / && "$here/venv/bin/python" -c 'import vpgmm; print(vpgmm.__file__)')
[[ $where == "$PWD/venv/"* ]] || fail "vpgmm not imported from the venv: $where"
"$PY" -c 'import vpgmm' 2>/dev/null && fail "vpgmm leaked into the system python"
VPGMM_TEST_INSTALLED=1 venv/bin/python "$ROOT/python/tests/test_reader.py" > test.log 2>&1 \
    || { cat test.log; fail "the package's test against the installed package"; }
grep -q "^vpgmm from $PWD/venv/" test.log || fail "the test did not use the installed package"
expect_grep '^0 failed$' test.log
# The README's examples, on a fit made here (the second writes the photons of the first).
awk '/^```python$/{n++; f="example" n ".py"; next} /^```$/{f=""} f{print > f}' "$ROOT/python/README.md"
[ -s example1.py ] && [ -s example2.py ] || fail "README examples not found"
venv/bin/python example2.py || fail "README example: your own samples"
gmm-init -q mine.photons -k 16 -o init.gmm && gmm-fit -q mine.photons --init init.gmm -o fit.gmm
venv/bin/python example1.py > ex1.log || { cat ex1.log; fail "README example: density on a grid"; }
expect_grep '^peak density \[' ex1.log
if venv/bin/python -c 'import matplotlib' 2>/dev/null; then [ -s density.png ] || fail "no plot"; fi
echo ok
