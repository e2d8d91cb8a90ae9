// gmm-info: inspect, validate, dump and export any vpgmm file (photons, GMM, GMM tree, beams).
#include <cstdio>
#include <unistd.h>

#include "cli/tool.h"
#include "io/stream.h"
#include "io/inspect.h"

int main(int argc, char **argv) {
    return vp::run_tool("gmm-info", argc, argv, [&]() {
        vp::Cli cli("gmm-info",
                    "Print the header, metadata, counts, bounds and power statistics of vpgmm files\n"
                    "(photons, GMM or GMM tree, detected by their magic bytes). '-' reads stdin.");
        std::vector<std::string> files;
        bool validate = false;
        std::string dump, ply, frame = "auto";
        uint64_t head = 0;
        auto &app = cli.app();
        app.add_option("files", files, "Input files ('-' for stdin)");
        app.add_flag("--validate", validate,
                     "Read every byte and check it; print one line per file and exit with the first "
                     "fault's code: 0 ok, 1 unreadable, 3 not a vpgmm file or wrong kind, 4 unsupported "
                     "version, 5 bad header, 6 truncated, 7 checksum mismatch, 8 invalid record");
        app.add_option("--dump", dump, "Write the records to stdout as csv or json")
            ->check(CLI::IsMember({"csv", "json"}));
        app.add_option("-n,--head", head, "With --dump: at most this many records (0: all)");
        app.add_option("--ply", ply,
                       "Export a PLY: photons as points, a GMM (or a tree's leaves) as a "
                       "3D Gaussian Splatting PLY");
        app.add_option("--ply-frame", frame,
                       "PLY axes: ydown rotates 180 degrees about z for viewers in the COLMAP frame "
                       "(SuperSplat); yup writes them as they are; auto: ydown for Gaussians, yup (the "
                       "scene's frame) for photon point clouds")
            ->check(CLI::IsMember({"auto", "ydown", "yup"}));
        cli.parse(argc, argv);
        vp::refuse_aliasing(files, {ply});
        if (files.empty()) {
            if (isatty(STDIN_FILENO)) {
                std::fprintf(stderr,
                             "gmm-info: no input files\nTry 'gmm-info --help' for more information.\n");
                return 2;
            }
            files.push_back("-");
        }
        if (!ply.empty() && files.size() != 1) vp::fail("--ply takes exactly one input file");
        if (validate) {
            int rc = 0;
            for (const auto &f : files) {
                std::string msg;
                int code = vp::validate_file(f, msg);
                if (code == 0) {
                    if (!vp::quiet()) std::printf("%s\n", msg.c_str());
                } else {
                    std::printf("%s\n", msg.c_str());
                    if (rc == 0) rc = code;
                }
            }
            return rc;
        }
        if (!ply.empty()) {
            vp::export_ply(files[0], ply,
                           frame == "yup"     ? vp::PlyFrame::YUp
                           : frame == "ydown" ? vp::PlyFrame::YDown
                                              : vp::PlyFrame::Auto);
            return 0;
        }
        for (size_t i = 0; i < files.size(); ++i) {
            if (!dump.empty()) {
                vp::dump_file(files[i], dump == "csv" ? vp::DumpFormat::Csv : vp::DumpFormat::Json, head,
                              stdout);
            } else {
                if (i) std::printf("\n");
                vp::print_summary(files[i], stdout);
            }
        }
        return 0;
    });
}
