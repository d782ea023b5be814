// The main job's pictures, as SVG: error curves (the paper's Figure 8) and a filmstrip of skeletons
// (Figures 5 and 7).
#pragma once
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "../motion/bvh.hpp"

namespace pe::report {

struct Series {
    std::string name;
    std::string color;          // any SVG colour
    std::vector<double> y;      // y[i] at x = i
};

std::string line_chart_svg(const std::string& title, const std::string& x_label, const std::string& y_label,
                           const std::vector<Series>& series);

// Charts made by line_chart_svg, one below the other in one picture (each stays a whole SVG, nested).
std::string stacked_charts_svg(const std::vector<std::string>& charts);

struct FilmstripRow {
    std::string label;
    std::string color;
    const motion::Clip* clip;   // every row's clip has the same skeleton and frame count
};

// The side view: the file's up and walking direction (unit vectors found from the motion, motion/gait.hpp; a CMU
// file's are +Y and +Z), and the pelvis joint each pose is centred on.
struct View {
    glm::vec3 up{0, 1, 0};
    glm::vec3 forward{0, 0, 1};
    int pelvis = 0;
};

// One column per frame in `frames`, one row per clip, seen from the side (forward to the right, up), each
// skeleton centred on its hips so that the gait, not the distance walked, is what the picture shows.
std::string filmstrip_svg(const std::string& title, const std::vector<FilmstripRow>& rows,
                          const std::vector<std::uint32_t>& frames, const View& view = {});

// The clips side by side, seen as in the filmstrip, each playing all its frames in a loop at its frame time
// (SMIL animation: any browser plays it, no script); a long clip shows every k-th frame, at most kPreviewFrames.
inline constexpr std::uint32_t kPreviewFrames = 60;
std::string animated_svg(const std::string& title, const std::vector<FilmstripRow>& clips, const View& view = {});

}  // namespace pe::report
