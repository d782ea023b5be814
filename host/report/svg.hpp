// The main job's pictures, as SVG: error curves (the paper's Figure 8) and a filmstrip of skeletons
// (Figures 5 and 7).
#pragma once
#include <string>
#include <vector>

#include "motion/bvh.hpp"

namespace pe::report {

struct Series {
    std::string name;
    std::string color;          // any SVG colour
    std::vector<double> y;      // y[i] at x = i
};

std::string line_chart_svg(const std::string& title, const std::string& x_label, const std::string& y_label,
                           const std::vector<Series>& series);

struct FilmstripRow {
    std::string label;
    std::string color;
    const motion::Clip* clip;   // every row's clip has the same skeleton and frame count
};

// One column per frame in `frames`, one row per clip, seen from the side (forward to the right, up), each
// skeleton centred on its hips so that the gait, not the distance walked, is what the picture shows.
std::string filmstrip_svg(const std::string& title, const std::vector<FilmstripRow>& rows,
                          const std::vector<std::uint32_t>& frames);

}  // namespace pe::report
