// gmm-info's work: summaries, validation and record dumps of any vpgmm file, its kind
// detected from the magic bytes, never from the name.
#pragma once
#include <cstdint>
#include <cstdio>
#include <string>

#include "io/format_common.h"
#include "io/ply.h"

namespace vp {

// Human-readable summary: header, metadata, counts, bounds, power totals, statistics.
void print_summary(const std::string &path, FILE *out);

// Reads the whole file with every check. Returns 0 if valid, else the Fault number, with the
// message "PATH: FAULT: problem" (the file named once).
int validate_file(const std::string &path, std::string &message);

enum class DumpFormat { Csv, Json };
// Records to `out`; at most `limit` records (0: all).
void dump_file(const std::string &path, DumpFormat fmt, uint64_t limit, FILE *out);

// PLY export: photons as points, a GMM (or a tree's leaves) as 3D Gaussian splats.
void export_ply(const std::string &path, const std::string &ply_path, PlyFrame frame);

}  // namespace vp
