# `make install PREFIX=tmp` gives working tools, man pages (help2man, with the hand-written exit
# status and formats sections), bash completion, public headers that stand alone and a library a
# C++ program links with pkg-config; `make uninstall` removes all of it.
source "$(dirname "$0")/common.bash"
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
P=$PWD/prefix
make -s -C "$ROOT" install PREFIX="$P" SANITIZE="${SANITIZE:-0}" > install.log 2>&1 || { cat install.log; fail "make install"; }
for t in photon-shoot gmm-init gmm-fit gmm-tree gmm-render gmm-splat gmm-info exr-tool photon-image; do
    [ -x "$P/bin/$t" ] || fail "$t not installed"
    [ -s "$P/share/man/man1/$t.1" ] || fail "$t.1 not installed"
    [ -s "$P/share/bash-completion/completions/$t" ] || fail "$t completion not installed"
done
# A tool runs from the prefix, and reads what the library writes.
"$P/bin/gmm-info" --version | grep -q '^gmm-info ' || fail "installed gmm-info --version"
"$BUILD_ABS/progs/make-fixtures" . > /dev/null
"$P/bin/gmm-info" --validate model.gmm > /dev/null || fail "installed gmm-info --validate"
# man renders the pages: the --help options and the hand-written sections.
MANWIDTH=100 man -l -P cat "$P/share/man/man1/gmm-fit.1" > gmm-fit.man 2>man.err || { cat man.err; fail "man -l gmm-fit.1"; }
for s in NAME SYNOPSIS OPTIONS 'EXIT STATUS' FILES 'SEE ALSO'; do expect_grep "^$s" gmm-fit.man; done
expect_grep '--max-photons' gmm-fit.man
expect_grep '^ +2 +a usage error' gmm-fit.man
MANWIDTH=100 man -l -P cat "$P/share/man/man1/exr-tool.1" > exr-tool.man 2>/dev/null
expect_grep '^SUBCOMMANDS' exr-tool.man
expect_grep 'exr-tool montage \[OPTIONS\]' exr-tool.man
# Bash completion: options, subcommands, a subcommand's options.
complete_words() {  # TOOL WORD... (the last is completed)
    bash -c 'source "$1"; shift; COMP_WORDS=("$@"); COMP_CWORD=$((${#COMP_WORDS[@]} - 1));
             f=$(complete -p "$1" | sed "s/.*-F \([^ ]*\).*/\1/"); $f; printf "%s\n" "${COMPREPLY[@]}"' \
        _ "$P/share/bash-completion/completions/$1" "$@"
}
complete_words gmm-fit --max > c1.txt; expect_grep '^--max-photons$' c1.txt
complete_words exr-tool re > c2.txt; [ "$(cat c2.txt)" = relmse ] || fail "exr-tool re -> $(cat c2.txt)"
complete_words exr-tool montage --ex > c3.txt; [ "$(cat c3.txt)" = --exposure ] || fail "exr-tool montage --ex -> $(cat c3.txt)"
complete_words gmm-info --va > c4.txt; [ "$(cat c4.txt)" = --validate ] || fail "gmm-info --va -> $(cat c4.txt)"
# The public headers: each compiles alone against the installed include folder only (so the
# public set is closed under #include), and internal ones are not installed.
for h in $(cd "$P/include/vpgmm" && find . -name '*.h' | sed 's|^\./||'); do
    echo "#include \"$h\"" > one.cpp
    g++ -std=c++17 -fsyntax-only -Wall -Wextra -I"$P/include/vpgmm" one.cpp 2> hdr.err || { cat hdr.err; fail "$h does not stand alone"; }
done
for h in io/binio.h io/image.h cli/tool.h render/render.h scene/scene.h util/log.h; do
    [ ! -e "$P/include/vpgmm/$h" ] || fail "internal $h installed"
done
# A program that reads a GMM file, built only with pkg-config.
cat > readgmm.cpp <<'CPP'
#include <cstdio>
#include "io/gmm_file.h"
int main(int argc, char **argv) {
    if (argc != 2) return 2;
    vp::Gmm g = vp::read_gmm(argv[1]);
    double power = 0;
    for (const auto &c : g.components) power += c.power.x + c.power.y + c.power.z;
    std::printf("%zu Gaussians, power %.6g\n", g.components.size(), power);
    return 0;
}
CPP
export PKG_CONFIG_PATH=$P/lib/pkgconfig
pkg-config --exists vpgmm || fail "pkg-config does not find vpgmm"
[ "$(pkg-config --modversion vpgmm)" = "$("$P/bin/gmm-info" --version | awk '{print $2}')" ] || fail "vpgmm.pc version"
# An ASan build's library needs its runtime in the program that links it.
SANFLAGS=""
[ "${SANITIZE:-0}" = 1 ] && SANFLAGS="-fsanitize=address,undefined"
g++ -std=c++17 -Wall -Wextra $SANFLAGS readgmm.cpp $(pkg-config --cflags --libs vpgmm) -o readgmm 2> link.err || { cat link.err; fail "compile and link with pkg-config"; }
./readgmm model.gmm > readgmm.txt || fail "the linked program fails"
n=$(gmm-info --dump json model.gmm | python3 -c 'import json,sys; print(len(json.load(sys.stdin)["components"]))' 2>/dev/null \
    || gmm-info model.gmm | sed -n 's/^components: *\([0-9]*\).*/\1/p')
expect_grep "^$n Gaussians, power " readgmm.txt
# Uninstall leaves nothing behind.
make -s -C "$ROOT" uninstall PREFIX="$P" SANITIZE="${SANITIZE:-0}" > uninstall.log 2>&1 || { cat uninstall.log; fail "make uninstall"; }
left=$(find "$P" -mindepth 1 2>/dev/null | head -5)
[ -z "$left" ] || fail "left after uninstall: $left"
echo ok
