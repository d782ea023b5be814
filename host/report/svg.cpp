#include "svg.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>

#include "../motion/kinematics.hpp"

namespace pe::report {
namespace {

std::string escape(const std::string& text) {
    std::string out;
    for (char c : text) {
        if (c == '<') out += "&lt;";
        else if (c == '>') out += "&gt;";
        else if (c == '&') out += "&amp;";
        else out += c;
    }
    return out;
}

// A round step for axis ticks: 1, 2 or 5 times a power of ten, about `count` of them over `span`.
double tick_step(double span, int count) {
    const double raw = span / count;
    const double power = std::pow(10.0, std::floor(std::log10(raw)));
    for (double m : {1.0, 2.0, 5.0}) {
        if (m * power >= raw) return m * power;
    }
    return 10.0 * power;
}

// A pose seen from the side: (forward, up) of every joint, forward measured from the pelvis so that the gait,
// not the distance walked, is what the picture shows. Joints above the pelvis (a static ROOT the walk's pelvis
// hangs from) sit at the pelvis, so no bone reaches back to where the walk began.
std::vector<glm::vec2> side_view(const motion::Clip& clip, std::uint32_t frame, const View& view) {
    const std::vector<glm::vec3> joints = motion::joint_positions(clip, frame);
    const auto pelvis = std::size_t(view.pelvis);
    std::vector<bool> body(joints.size(), false);
    std::vector<glm::vec2> points;
    for (std::size_t j = 0; j < joints.size(); ++j) {
        const int parent = clip.joints[j].parent;
        body[j] = j == pelvis || (parent >= 0 && body[std::size_t(parent)]);
        const glm::vec3& at = body[j] ? joints[j] : joints[pelvis];
        points.emplace_back(glm::dot(at - joints[pelvis], view.forward), glm::dot(at, view.up));
    }
    return points;
}

// The height range and the largest forward reach of a set of poses: what a cell must hold.
struct Extent {
    float low = std::numeric_limits<float>::max(), high = std::numeric_limits<float>::lowest(), reach = 0;
    void add(const std::vector<glm::vec2>& pose) {
        for (const glm::vec2& p : pose) {
            low = std::min(low, p.y);
            high = std::max(high, p.y);
            reach = std::max(reach, std::abs(p.x));
        }
    }
    double scale(double cell) const { return 0.85 * cell / std::max(double(high - low), 2.0 * reach); }
};

// The bones of one pose, `cx` the hips' x and `ground` the lowest height's y.
void draw_bones(std::ostream& svg, const motion::Clip& clip, const std::vector<glm::vec2>& pose, double cx, double ground,
                const Extent& extent, double scale) {
    for (std::size_t j = 1; j < pose.size(); ++j) {
        const glm::vec2 a = pose[std::size_t(clip.joints[j].parent)], b = pose[j];
        svg << "<line x1=\"" << cx + scale * a.x << "\" y1=\"" << ground - scale * (a.y - extent.low) << "\" x2=\""
            << cx + scale * b.x << "\" y2=\"" << ground - scale * (b.y - extent.low) << "\"/>";
    }
}

}  // namespace

const double kChartWidth = 780, kChartHeight = 440;

std::string line_chart_svg(const std::string& title, const std::string& x_label, const std::string& y_label,
                           const std::vector<Series>& series) {
    const double width = kChartWidth, height = kChartHeight, left = 70, right = 220, top = 40, bottom = 55;
    std::size_t points = 2;
    double y_max = 0;
    for (const Series& s : series) {
        points = std::max(points, s.y.size());
        for (double v : s.y) {
            if (std::isfinite(v)) y_max = std::max(y_max, v);
        }
    }
    if (!(y_max > 0)) y_max = 1;
    const double y_step = tick_step(y_max, 5);
    y_max = std::ceil(y_max / y_step) * y_step;
    const double plot_w = width - left - right, plot_h = height - top - bottom;
    auto px = [&](double i) { return left + plot_w * i / double(points - 1); };
    auto py = [&](double v) { return top + plot_h * (1.0 - v / y_max); };

    std::ostringstream svg;
    svg << std::fixed << std::setprecision(2);
    svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
        << "\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
    svg << "<text x=\"" << width / 2 << "\" y=\"22\" text-anchor=\"middle\" font-size=\"15\">" << escape(title) << "</text>\n";
    for (double v = 0; v <= y_max + 1e-9; v += y_step) {
        svg << "<line x1=\"" << left << "\" x2=\"" << left + plot_w << "\" y1=\"" << py(v) << "\" y2=\"" << py(v)
            << "\" stroke=\"#ddd\"/><text x=\"" << left - 6 << "\" y=\"" << py(v) + 4 << "\" text-anchor=\"end\">"
            << std::setprecision(y_step < 1 ? 2 : 0) << v << std::setprecision(2) << "</text>\n";
    }
    const double x_step = std::max(1.0, tick_step(double(points - 1), 10));
    for (double i = 0; i <= double(points - 1) + 1e-9; i += x_step) {
        svg << "<text x=\"" << px(i) << "\" y=\"" << top + plot_h + 18 << "\" text-anchor=\"middle\">" << std::setprecision(0)
            << i << std::setprecision(2) << "</text>\n";
    }
    svg << "<rect x=\"" << left << "\" y=\"" << top << "\" width=\"" << plot_w << "\" height=\"" << plot_h
        << "\" fill=\"none\" stroke=\"black\"/>\n";
    svg << "<text x=\"" << left + plot_w / 2 << "\" y=\"" << height - 12 << "\" text-anchor=\"middle\">" << escape(x_label)
        << "</text>\n<text transform=\"translate(18," << top + plot_h / 2 << ") rotate(-90)\" text-anchor=\"middle\">"
        << escape(y_label) << "</text>\n";
    for (std::size_t k = 0; k < series.size(); ++k) {
        const Series& s = series[k];
        // A value that is not finite (no measurement at that x) breaks the line.
        svg << "<path fill=\"none\" stroke-width=\"2\" stroke=\"" << s.color << "\" d=\"";
        bool drawing = false;
        for (std::size_t i = 0; i < s.y.size(); ++i) {
            if (!std::isfinite(s.y[i])) {
                drawing = false;
                continue;
            }
            svg << (drawing ? "L" : "M") << px(double(i)) << "," << py(s.y[i]) << " ";
            drawing = true;
        }
        svg << "\"/>\n";
        const double ly = top + 14 + 20.0 * double(k);
        svg << "<line x1=\"" << left + plot_w + 12 << "\" x2=\"" << left + plot_w + 36 << "\" y1=\"" << ly << "\" y2=\"" << ly
            << "\" stroke-width=\"2\" stroke=\"" << s.color << "\"/><text x=\"" << left + plot_w + 42 << "\" y=\"" << ly + 4
            << "\">" << escape(s.name) << "</text>\n";
    }
    svg << "</svg>\n";
    return svg.str();
}

std::string filmstrip_svg(const std::string& title, const std::vector<FilmstripRow>& rows,
                          const std::vector<std::uint32_t>& frames, const View& view) {
    std::vector<std::vector<std::vector<glm::vec2>>> poses(rows.size());
    Extent extent;
    for (std::size_t r = 0; r < rows.size(); ++r)
        for (std::uint32_t frame : frames) {
            poses[r].push_back(side_view(*rows[r].clip, frame, view));
            extent.add(poses[r].back());
        }
    const double cell = 130, label = 110, top = 40;
    const double scale = extent.scale(cell);
    const double width = label + cell * double(frames.size()), height = top + cell * double(rows.size()) + 20;

    std::ostringstream svg;
    svg << std::fixed << std::setprecision(2);
    svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
        << "\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
    svg << "<text x=\"" << width / 2 << "\" y=\"22\" text-anchor=\"middle\" font-size=\"15\">" << escape(title) << "</text>\n";
    for (std::size_t c = 0; c < frames.size(); ++c) {
        svg << "<text x=\"" << label + cell * (double(c) + 0.5) << "\" y=\"" << height - 6
            << "\" text-anchor=\"middle\">frame " << frames[c] << "</text>\n";
    }
    for (std::size_t r = 0; r < rows.size(); ++r) {
        const double y0 = top + cell * double(r);
        svg << "<text x=\"8\" y=\"" << y0 + cell / 2 << "\">" << escape(rows[r].label) << "</text>\n";
        for (std::size_t c = 0; c < frames.size(); ++c) {
            svg << "<g stroke=\"" << rows[r].color << "\" stroke-width=\"2\" stroke-linecap=\"round\">";
            draw_bones(svg, *rows[r].clip, poses[r][c], label + cell * (double(c) + 0.5), y0 + cell - 8, extent, scale);
            svg << "</g>\n";
        }
    }
    svg << "</svg>\n";
    return svg.str();
}

namespace {

std::uint32_t preview_step(const motion::Clip& clip) { return (clip.frame_count + kPreviewFrames - 1) / kPreviewFrames; }

}  // namespace

std::string animated_svg(const std::string& title, const std::vector<FilmstripRow>& clips, const View& view) {
    Extent extent;
    std::vector<std::vector<std::vector<glm::vec2>>> poses(clips.size());
    for (std::size_t c = 0; c < clips.size(); ++c)
        for (std::uint32_t frame = 0; frame < clips[c].clip->frame_count; frame += preview_step(*clips[c].clip)) {
            poses[c].push_back(side_view(*clips[c].clip, frame, view));
            extent.add(poses[c].back());
        }
    const double cell = 240, top = 40;
    const double scale = extent.scale(cell);
    const double width = cell * double(clips.size()), height = top + cell + 24;
    std::ostringstream svg;
    svg << std::fixed << std::setprecision(2);
    svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
        << "\" font-family=\"sans-serif\" font-size=\"13\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
    svg << "<text x=\"" << width / 2 << "\" y=\"22\" text-anchor=\"middle\" font-size=\"15\">" << escape(title) << "</text>\n";
    for (std::size_t c = 0; c < clips.size(); ++c) {
        const motion::Clip& clip = *clips[c].clip;
        const double cx = cell * (double(c) + 0.5);
        const std::size_t frames = poses[c].size();
        svg << "<text x=\"" << cx << "\" y=\"" << height - 8 << "\" text-anchor=\"middle\">" << escape(clips[c].label) << "</text>\n";
        // Shown frame k is visible from k/n to (k+1)/n of a loop lasting the clip's frames' time.
        for (std::size_t k = 0; k < frames; ++k) {
            const double from = double(k) / double(frames), to = double(k + 1) / double(frames);
            svg << "<g stroke=\"" << clips[c].color << "\" stroke-width=\"2.5\" stroke-linecap=\"round\" visibility=\""
                << (k == 0 ? "visible" : "hidden") << "\"><animate attributeName=\"visibility\" calcMode=\"discrete\" "
                << "repeatCount=\"indefinite\" dur=\"" << std::setprecision(4) << double(clip.frame_count) * clip.frame_time << "s\" "
                << (k == 0 ? "values=\"visible;hidden\" keyTimes=\"0;" + std::to_string(to) + "\""
                           : "values=\"hidden;visible;hidden\" keyTimes=\"0;" + std::to_string(from) + ";" + std::to_string(to) + "\"")
                << std::setprecision(2) << "/>";
            draw_bones(svg, clip, poses[c][k], cx, top + cell - 8, extent, scale);
            svg << "</g>\n";
        }
    }
    svg << "</svg>\n";
    return svg.str();
}

std::string stacked_charts_svg(const std::vector<std::string>& charts) {
    std::ostringstream svg;
    svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << kChartWidth << "\" height=\""
        << kChartHeight * double(charts.size()) << "\">\n";
    // A nested <svg> with a y attribute is placed there, at its own width and height.
    for (std::size_t k = 0; k < charts.size(); ++k)
        svg << "<svg y=\"" << kChartHeight * double(k) << "\"" << charts[k].substr(charts[k].find("<svg") + 4) << "\n";
    svg << "</svg>\n";
    return svg.str();
}

}  // namespace pe::report
