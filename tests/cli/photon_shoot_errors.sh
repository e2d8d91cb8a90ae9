# photon-shoot: bad scenes and options give "photon-shoot: FILE: PATH: problem", a non-zero
# exit and no output file (not even a temporary one).
source "$(dirname "$0")/common.bash"

check_bad() {  # check_bad PATTERN scene-text
    local pattern=$1
    printf '%s\n' "$2" > bad.json
    expect_exit 1 photon-shoot bad.json -n 100 -q -o out.vph
    expect_grep "$pattern" err.txt
    [ ! -e out.vph ] || fail "output written for a bad scene"
    if ls -a | grep -q '\.tmp\.'; then fail "temporary file left behind"; fi
}
light='"lights": [{"type": "point", "position": [0, 0, 0], "power": 1}]'
check_bad '^photon-shoot: bad.json: /media/fog: unknown key "sigma_t" for a medium' \
    "{\"media\": {\"fog\": {\"sigma_s\": 1, \"sigma_a\": 0, \"sigma_t\": 1}}, $light}"
check_bad '^photon-shoot: bad.json: /shapes/0/file: missing.obj: No such file or directory$' \
    "{\"shapes\": [{\"type\": \"mesh\", \"file\": \"missing.obj\", \"material\": {\"type\": \"diffuse\"}}], $light}"
check_bad '^photon-shoot: bad.json: invalid JSON: parse error at line 1' \
    "{\"media\": {\"fog\": {\"sigma_s\": NaN, \"sigma_a\": 0}}, $light}"
check_bad '^photon-shoot: bad.json: /media/fog/sigma_a: every channel must lie in \[0, inf\] \(got -1\)$' \
    "{\"media\": {\"fog\": {\"sigma_s\": 1, \"sigma_a\": [0, -1, 0]}}, $light}"
check_bad '^photon-shoot: bad.json: /lights/0/power: every channel must lie' \
    '{"lights": [{"type": "point", "position": [0, 0, 0], "power": -3}]}'
check_bad '^photon-shoot: bad.json: /: the scene has no lights$' '{}'
check_bad '^photon-shoot: bad.json: /lights/0/type: unknown light type "laser"' \
    '{"lights": [{"type": "laser", "position": [0, 0, 0], "power": 1}]}'
check_bad "^photon-shoot: bad.json: /shapes/0: the mesh has 3 open edges and cannot bound a medium" \
    "$(printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n' > tri.obj; echo "{\"media\": {\"m\": {\"sigma_s\": 1, \"sigma_a\": 0}}, \"shapes\": [{\"type\": \"mesh\", \"file\": \"tri.obj\", \"interior\": \"m\", \"material\": {\"type\": \"interface\"}}], $light}")"
# A scene without a scattering medium stores nothing: the tool says so instead of running forever
# (with a medium that light never reaches, it gives up after 10 million paths).
printf '%s\n' "{$light}" > empty.json
expect_exit 1 photon-shoot empty.json -n 10 -q -o out.vph
expect_grep '^photon-shoot: empty.json: no medium scatters light' err.txt
[ ! -e out.vph ] || fail "output written when nothing was stored"
# Unreadable scene file.
expect_exit 1 photon-shoot nosuch.json -q -o out.vph
expect_grep '^photon-shoot: nosuch.json: No such file or directory$' err.txt
# Usage errors exit 2.
printf '%s\n' "{\"media\": {\"f\": {\"sigma_s\": 1, \"sigma_a\": 1}}, \"default_medium\": \"f\", $light}" > ok.json
expect_exit 2 photon-shoot ok.json -n 10 --paths 10 -o out.vph
expect_exit 2 photon-shoot ok.json --max-depth 0 -o out.vph
for f in 0 -0.5 1.01 nan; do
    expect_exit 2 photon-shoot ok.json --global-fraction $f --surface-photons s.vph -o out.vph
    expect_grep 'global-fraction.*not in \(0, 1\]' err.txt
done
expect_exit 1 photon-shoot ok.json --stream -o file.vph
expect_grep 'stream writes to standard output' err.txt
echo OK
