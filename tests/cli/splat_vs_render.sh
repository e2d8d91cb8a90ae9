# gmm-splat against gmm-render's brute-force image of the same GMM through the same scene
# (camera, fog). EWA's affine map is first order in extent / distance: from afar the splat
# image agrees within 1% of the peak (the 3-sigma quads also drop 0.5% of each splat's
# integral). The exact path is the closed form per pixel: it agrees to float precision even
# with the camera inside the mixture and a box medium cutting through it.
source "$(dirname "$0")/common.bash"
export ASAN_OPTIONS=detect_leaks=0  # Mesa's driver leaks at eglTerminate (docs/building.md §5.10)
GEN="$BUILD_ABS/progs/make-splat-gmm"
CMP="$BUILD_ABS/progs/image-compare"

"$GEN" a.gmm -k 200 --seed 3   # components in [-1,1]^3, standard deviations 0.02 to 0.2
cat > far.json <<'JSON'
{
  "units": "m",
  "camera": {"position": [3, 4, 24], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov": 6, "resolution": [96, 72]},
  "media": {"fog": {"sigma_s": [0.03, 0.04, 0.05], "sigma_a": 0.01}},
  "default_medium": {"medium": "fog"},
  "lights": [{"name": "unused", "type": "point", "position": [0, 50, 0], "power": 1e-9}]
}
JSON
cat > near.json <<'JSON'
{
  "units": "m",
  "camera": {"position": [0.3, 0.2, 1.2], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov": 70, "resolution": [96, 72]},
  "media": {"fog": {"sigma_s": [0.3, 0.4, 0.5], "sigma_a": 0.1}},
  "default_medium": {"medium": "fog", "region": {"min": [-2, -2, -2], "max": [2, 2, 0.5]}},
  "lights": [{"name": "unused", "type": "point", "position": [0, 50, 0], "power": 1e-9}]
}
JSON
gmm-render far.json a.gmm -o far_ref.exr -q
gmm-render near.json a.gmm -o near_ref.exr -q

gmm-splat a.gmm --scene far.json -o far_ewa.exr -q
"$CMP" far_ewa.exr far_ref.exr --max-rel 0.01 --rel-l1 0.01 --sum 0.01
gmm-splat a.gmm --scene far.json -o far_ewa5.exr -q --cutoff 5
"$CMP" far_ewa5.exr far_ref.exr --max-rel 0.002 --sum 0.001
gmm-splat a.gmm --scene far.json -o far_exact.exr -q --exact-within inf --cutoff 5
"$CMP" far_exact.exr far_ref.exr --max-rel 2e-5 --rel-l1 2e-5

gmm-splat a.gmm --scene near.json -o near_exact.exr -q --exact-within inf --cutoff 5
"$CMP" near_exact.exr near_ref.exr --max-rel 5e-4 --rel-l1 5e-4
# The default mix (EWA, exact within 3 Mahalanobis units of the camera and at the box face):
# camera 1.2 m from the centre of a 2 m mixture, so EWA's first-order error shows.
gmm-splat a.gmm --scene near.json -o near_mix.exr -q
"$CMP" near_mix.exr near_ref.exr --max-rel 0.05 --rel-l1 0.05

# An HG medium (g = 0.6) and Gaussians with direction lobes: a splat takes the phase function
# averaged over its lobe toward the eye at its mean, gmm-render per ray; from afar they agree
# as in the isotropic case, and the lobes change the image (69% more light here).
"$GEN" lobes.gmm -k 200 --seed 3 --lobes
sed 's/"sigma_a": 0.01}/"sigma_a": 0.01, "phase": {"type": "hg", "g": 0.6}}/' far.json > far_hg.json
grep -q '"hg"' far_hg.json || fail "no HG scene"
gmm-render far_hg.json lobes.gmm -o hg_ref.exr -q
gmm-render far.json lobes.gmm -o hg_iso.exr -q
gmm-splat lobes.gmm --scene far_hg.json -o hg_ewa.exr -q
"$CMP" hg_ewa.exr hg_ref.exr --max-rel 0.01 --rel-l1 0.01 --sum 0.01
gmm-splat lobes.gmm --scene far_hg.json -o hg_exact.exr -q --exact-within inf --cutoff 5
"$CMP" hg_exact.exr hg_ref.exr --max-rel 0.005 --rel-l1 0.005
expect_exit 1 "$CMP" hg_iso.exr hg_ref.exr --sum 0.1
expect_exit 1 "$CMP" hg_ewa.exr hg_iso.exr --sum 0.1

# Pixel for pixel: the same image shifted by one pixel column no longer matches.
gmm-splat a.gmm --scene far.json -o shifted.exr -q --exact-within inf --cutoff 5 \
    --camera-pos 3,4,24 --look-at 0.0357,0,0 --fov 6
expect_exit 1 "$CMP" shifted.exr far_ref.exr --max-rel 0.01
echo OK
