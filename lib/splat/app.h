// gmm-splat's two modes: headless rendering of one image per input file (EGL), and the
// interactive window (GLFW). tools/gmm-splat.cpp only parses options into a SplatJob.
#pragma once
#include <string>
#include <vector>

#include "scene/camera.h"
#include "splat/context.h"
#include "splat/math.h"
#include "splat/renderer.h"

namespace vp {

struct SplatJob {
    std::vector<std::string> inputs;   // one GMM or GMM-tree file per frame
    std::vector<std::string> outputs;  // headless: one per input; window: none or one
    int level = -1;                    // tree depth cut; -1: the leaves
    Camera camera;
    SplatMedium medium;
    SplatSettings settings;
    SplatTarget target = SplatTarget::Float32;
    SplatProjection projection = SplatProjection::Auto;
    double exposure = 0;        // stops, on top of auto exposure (PNG and window)
    bool auto_exposure = true;  // from the first frame, then fixed for the whole sequence
    EglPlatform platform = EglPlatform::Auto;
    int device = -1;
    int bench_frames = 0;  // headless: time this many frames per input and print fps
};

// Renders every input to its output; with bench_frames, prints one timing line per input on
// stdout ("gaussians=... width=... height=... ms=... fps=... fragments=..."). Returns 0.
int run_headless(const SplatJob &job);

struct WindowOptions {
    double play_fps = 24;     // animation playback rate
    bool continuous = false;  // redraw every frame (fps measurement) instead of on change
    int exit_after = 0;       // close after this many frames (scripted runs; 0: never)
    std::string keys;         // scripted input, one event per frame (see splat/viewer.cpp)
};

// Opens the window; returns the exit status when it is closed.
int run_window(const SplatJob &job, const WindowOptions &w);

}  // namespace vp
