# Conventions every tool shares: --help on stdout with defaults and exit 0, --version, a usage
# error is exit 2 with "tool: message", binary output is refused on a terminal.
source "$(dirname "$0")/common.bash"
for t in photon-shoot photon-image gmm-init gmm-fit gmm-tree gmm-render gmm-splat gmm-info exr-tool; do
    expect_exit 0 "$t" --help
    expect_grep '^Usage: ' out.txt
    [ -s err.txt ] && fail "$t --help wrote to stderr"
    expect_exit 0 "$t" --version
    expect_grep "^$t [0-9]+\.[0-9]+\.[0-9]+" out.txt
    expect_exit 2 "$t" --no-such-option
    expect_grep "^$t: " err.txt
done
# Defaults are shown in --help.
gmm-fit --help | grep -q -- '--eps FLOAT=' || fail "gmm-fit --help does not show the --eps default"
photon-shoot --help | grep -q -- '-n.*=1000000' || fail "photon-shoot --help does not show the -n default"
# Binary output to a terminal is refused (script(1) gives the tool a pseudo-terminal).
"$FIXTURES" .
SCENE="$(cd "$(dirname "$0")/../.." && pwd)/examples/sphere-caustic/scene.json"
for cmd in "photon-shoot $SCENE -n 10" "gmm-tree model.gmm" "gmm-init photons-a.photons -k 2"; do
    script -qec "$cmd" /dev/null > tty.txt 2>&1 && fail "'$cmd' wrote binary to a terminal"
    grep -q 'refusing to write binary data to a terminal' tty.txt || { cat tty.txt; fail "'$cmd': no clear refusal"; }
done
echo ok
