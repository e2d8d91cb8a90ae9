# gmm-splat's window (GLFW) under Xvfb: the window renders what headless renders, and its
# controls (frame stepping, tree levels, orbit, exposure) do what they say. Scripted input
# (--keys) goes through the same handlers as real key presses, one event per frame.
source "$(dirname "$0")/common.bash"
export ASAN_OPTIONS=detect_leaks=0  # Mesa's driver leaks at teardown (docs/building.md §5.10)
GEN="$BUILD_ABS/progs/make-splat-gmm"
CMP="$BUILD_ABS/progs/image-compare"
command -v xvfb-run >/dev/null || fail "xvfb-run is not installed (make deps)"
# A random starting display number makes collisions with concurrent xvfb-run -a unlikely.
win() { xvfb-run -a -n $((200 + RANDOM % 600)) -s "-screen 0 320x240x24" gmm-splat "$@"; }

"$GEN" a.gmm -k 64 --seed 1 --tree a.gtree   # kd tree over 64 leaves: depth 6
"$GEN" b.gmm -k 64 --seed 2 --shift 0.3,0,0 --tree b.gtree
CAM="--camera-pos 0.4,0.6,6 --look-at 0,0,0 --fov 35 --size 80x60"

# Without an X server the window fails cleanly.
(unset DISPLAY; expect_exit 1 gmm-splat a.gmm --window $CAM)
expect_grep "cannot open a window" err.txt

# The first frame equals the headless image.
gmm-splat a.gmm $CAM -o head.exr -q
win a.gmm --window $CAM --exit-after 2 -o win.exr -q
"$CMP" win.exr head.exr --max-rel 1e-6

# Right: next frame; [: one tree level coarser (6 -> 5).
gmm-splat b.gtree $CAM --level 5 -o b5.exr -q
win a.gtree b.gtree --window $CAM --keys "Right [" --exit-after 2 -o win_b5.exr -q
"$CMP" win_b5.exr b5.exr --max-rel 1e-6
# ...and L goes back to the leaves, Left to the first frame.
win a.gtree b.gtree --window $CAM --keys "Right [ [ l Left" --exit-after 5 -o win_a.exr -q
"$CMP" win_a.exr head.exr --max-rel 1e-6

# Orbit, zoom and pan, then K prints the view as options; headless renders the same image.
win a.gmm --window $CAM --keys "drag:60,-25 scroll:2 pan:5,3 K" --exit-after 4 -o win_orbit.exr -q > view.txt
expect_grep "^--camera-pos " view.txt
gmm-splat a.gmm $(cat view.txt) -o orbit.exr -q
"$CMP" win_orbit.exr orbit.exr --max-rel 1e-5
expect_exit 1 "$CMP" win_orbit.exr head.exr --max-rel 0.01  # the view did change

# What is on screen: the PNG is read from the window's back buffer, tone-mapped by the
# display shader; it matches the headless PNG (same auto exposure) to an 8-bit step.
gmm-splat a.gmm $CAM -o head.png -q
win a.gmm --window $CAM --exit-after 2 -o win.png -q
idiff -fail 0.005 -failpercent 0.1 win.png head.png >/dev/null || { idiff win.png head.png; fail "window PNG differs"; }
# Plus one stop of exposure is visibly brighter.
win a.gmm --window $CAM --keys "Plus Plus" --exit-after 2 -o win_bright.png -q
expect_exit 2 idiff -fail 0.05 win_bright.png head.png
echo OK
