// popengine_experiments: whole GA runs on both backends beside their peers and the machine's memory bandwidth,
// and the paper's experiments (Tables 2, 3, 4 and Figure 8), each as one batched run, in one process so that
// every ratio comes from the same machine state. Prints markdown tables and writes, under --out:
//   experiments.json   every number, with the machine and the date
//   experiments.md     the tables printed
//   figure8.csv/.svg   error per iteration, GA vs QL
//   table2_cost.svg    Table 2's mean best cost per generation, by mating (clustered layout)
// With --paper, only Tables 2 and 3 and Figure 8, into paper.json and paper.md (the figures as above).
// The GA chains each cluster on the learned pose (ga::Chaining::learned), the paper's chaining.
#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <functional>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "backend.hpp"
#include "cli/json.hpp"
#include "errors.hpp"
#include "ga/ga.hpp"
#include "motion/bundled.hpp"
#include "motion/reference.hpp"
#include "measure.hpp"
#include "peers.hpp"
#include "ql/ql.hpp"
#include "report/svg.hpp"
#include "steps_analysis.hpp"
#include "stream.hpp"

namespace pe::bench {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }


struct Options {
    std::string out = "bench/results";
    int repeats = 3;
    bool quick = false;   // small sizes only: a smoke run of every section
    bool paper = false;   // Tables 2, 3 and Figure 8 only
    int trials = 0;       // per table cell; 0: 25, --quick 2
};

struct Machine {
    std::string cpu, date, cpu_backend, vulkan_device, lp_num_threads;
    unsigned cores = 0;
};

// ---- Whole GA runs vs N ----

// Generations so that a run makes about `budget` evaluations, within [1, 1000].
std::uint32_t generations_for(double budget, std::uint32_t population) {
    return std::uint32_t(std::clamp(budget / population, 1.0, 1000.0));
}

struct ThroughputRow {
    std::uint32_t population = 0;
    std::map<std::string, double> loop_rate;   // evaluations/s of the generation loop, by engine
    std::map<std::string, double> run_rate;    // popengine: of the whole ga::run
    std::map<std::string, std::uint32_t> generations;
    std::map<std::string, int> repeats;
    std::map<std::string, std::string> skipped;   // engine -> why
};

std::vector<ThroughputRow> measure_throughput(const std::vector<Backend*>& backends, const motion::Reference& reference,
                                              const Options& options) {
    const WholeMotionCost cost(reference);
    const std::vector<std::uint32_t> sizes =
        options.quick ? std::vector<std::uint32_t>{320, 10000} : std::vector<std::uint32_t>{320, 10000, 100000, 1000000};
    std::vector<ThroughputRow> rows;
    for (const std::uint32_t n : sizes) {
        ThroughputRow row;
        row.population = n;
        for (Backend* backend : backends) {
            const std::string engine = "popengine " + backend->name();
            const std::uint32_t generations = generations_for(backend->name() == "cpu" ? 2e7 : 2e6, n);
            std::vector<double> loop, whole;
            try {
                for (int r = 0; r < options.repeats; ++r) {
                    const GaTiming timing = time_ga_run(*backend, reference, throughput_config(n, generations));
                    loop.push_back(timing.loop_rate);
                    whole.push_back(timing.run_rate);
                }
            } catch (const ResourceError& refused) {
                row.skipped[engine] = refused.what();
                continue;
            }
            row.loop_rate[engine] = median(loop);
            row.run_rate[engine] = median(whole);
            row.generations[engine] = generations;
            row.repeats[engine] = options.repeats;
        }
        {
            const std::uint32_t generations = generations_for(4e6, n);
            std::vector<double> loop;
            for (int r = 0; r < options.repeats; ++r) {
                loop.push_back(fast_ga_loop(cost, n, generations, 0.05, 1u + r).evaluations_per_second());
            }
            row.loop_rate["fast plain C++ loop"] = median(loop);
            row.generations["fast plain C++ loop"] = generations;
            row.repeats["fast plain C++ loop"] = options.repeats;
        }
        if (pagmo_available()) {
            const std::uint32_t generations = generations_for(3e5, n);
            // pagmo needs ~20 s per 10^6 evaluations: large populations are measured once.
            const int repeats = n >= 100000 ? 1 : options.repeats;
            std::vector<double> loop;
            for (int r = 0; r < repeats; ++r) {
                loop.push_back(pagmo_sga(cost, n, generations, 0.05, 1u + r).evaluations_per_second());
            }
            row.loop_rate["pagmo2 sga"] = median(loop);
            row.generations["pagmo2 sga"] = generations;
            row.repeats["pagmo2 sga"] = repeats;
        } else {
            row.skipped["pagmo2 sga"] = "not built (POPENGINE_BENCH_PAGMO off)";
        }
        rows.push_back(std::move(row));
        std::cerr << "popengine_experiments: throughput at N = " << n << " done\n";
    }
    return rows;
}

// ---- The paper's tables ----

const ga::Pairing kPairings[] = {ga::Pairing::top_bottom, ga::Pairing::random, ga::Pairing::rank_weighted,
                                 ga::Pairing::cost_weighted, ga::Pairing::tournament};
const ga::Mating kMatings[] = {ga::Mating::two_point, ga::Mating::uniform, ga::Mating::blend};
const char* const kPairingNames[] = {"Top - Bottom", "Random", "Rank Weighted", "Cost Weighted", "Tournament"};

// The paper's Tables 2 and 3: steps and cost per pairing (rows) and mating (crossover, uniform, blending).
struct PaperTable {
    const char* name;
    std::uint32_t population, max_generations;
    double steps[5][3], cost[5][3];
};

const PaperTable kPaperTables[] = {
    {"Table 2", 320, 100,
     {{76.55, 68.01, 25.61}, {74.10, 56.37, 28.03}, {87.70, 75.09, 39.38}, {76.06, 78.02, 42.70}, {74.23, 58.95, 32.72}},
     {{1.83, 1.75, 1.40}, {1.75, 1.58, 1.33}, {3.17, 2.54, 1.52}, {2.00, 2.16, 1.61}, {1.86, 1.74, 1.48}}},
    {"Table 3", 800, 20,
     {{19.01, 18.70, 13.30}, {19.35, 17.60, 15.58}, {19.68, 17.87, 14.41}, {18.13, 16.86, 12.61}, {18.63, 16.16, 13.73}},
     {{2.06, 2.01, 1.42}, {2.05, 1.61, 1.65}, {2.97, 1.83, 1.61}, {1.79, 1.76, 1.41}, {1.90, 1.95, 1.50}}},
};

struct TableRun {
    std::string table, backend;
    ga::Layout layout = ga::Layout::clustered;
    double seconds = 0;
    std::uint64_t evaluations = 0;
    std::vector<ga::SettingSummary> summaries;   // pairing-major, then mating, as kPairings x kMatings
};

ga::Config table_config(const PaperTable& paper, ga::Layout layout, std::uint32_t trials) {
    ga::Config config;
    config.population = paper.population;
    config.max_generations = paper.max_generations;
    config.acceptable_cost = 1.5;
    config.trials = trials;
    config.layout = layout;
    config.chaining = ga::Chaining::learned;
    config.settings.clear();
    for (ga::Pairing pairing : kPairings)
        for (ga::Mating mating : kMatings) config.settings.push_back({pairing, mating});
    return config;
}

TableRun run_table(Backend& backend, const motion::Reference& reference, const PaperTable& paper, ga::Layout layout,
                   std::uint32_t trials) {
    const ga::Config config = table_config(paper, layout, trials);
    const ga::Result result = ga::run(backend, reference, config);
    return {paper.name, backend.name(), layout, result.seconds, result.evaluations, ga::summarize(result, config)};
}

// The largest difference between two runs' averaged steps and costs: 0 where the backends agree exactly.
double largest_difference(const TableRun& a, const TableRun& b) {
    double largest = 0;
    for (std::size_t s = 0; s < a.summaries.size(); ++s) {
        largest = std::max({largest, std::abs(a.summaries[s].steps - b.summaries[s].steps),
                            std::abs(a.summaries[s].cost - b.summaries[s].cost)});
    }
    return largest;
}

void print_table(std::ostream& md, const PaperTable& paper, const TableRun& run, std::uint32_t trials) {
    md << "\n### " << paper.name << " (N = " << paper.population << ", MI = " << paper.max_generations
       << ", AC = 1.5), " << ga::to_string(run.layout) << " layout: ours (paper)\n\n"
       << "Backend " << run.backend << ", " << run.summaries.size() << " settings x " << trials << " trials in one batch: "
       << fixed(run.seconds, 2) << " s, " << si(double(run.evaluations)) << " evaluations.\n\n"
       << "| Pairing | Crossover steps | cost | Uniform steps | cost | Blending steps | cost |\n"
       << "|---|---|---|---|---|---|---|\n";
    for (int p = 0; p < 5; ++p) {
        md << "| " << kPairingNames[p];
        for (int m = 0; m < 3; ++m) {
            const ga::SettingSummary& s = run.summaries[std::size_t(p * 3 + m)];
            md << " | " << fixed(s.steps, 2) << " (" << fixed(paper.steps[p][m], 2) << ") | " << fixed(s.cost, 2) << " ("
               << fixed(paper.cost[p][m], 2) << ")";
        }
        md << " |\n";
    }
    double mating_steps[3] = {}, mating_cost[3] = {}, paper_steps[3] = {}, paper_cost[3] = {};
    for (int p = 0; p < 5; ++p) {
        for (int m = 0; m < 3; ++m) {
            mating_steps[m] += run.summaries[std::size_t(p * 3 + m)].steps / 5;
            mating_cost[m] += run.summaries[std::size_t(p * 3 + m)].cost / 5;
            paper_steps[m] += paper.steps[p][m] / 5;
            paper_cost[m] += paper.cost[p][m] / 5;
        }
    }
    md << "| *mean over pairings*";
    for (int m = 0; m < 3; ++m) {
        md << " | " << fixed(mating_steps[m], 2) << " (" << fixed(paper_steps[m], 2) << ") | " << fixed(mating_cost[m], 2)
           << " (" << fixed(paper_cost[m], 2) << ")";
    }
    md << " |\n";
}

// ---- Table 4 and Figure 8 ----

// The paper's GA for Table 4 and Figure 8: Table 3's best setting (cost weighted pairing, blending), N = 500.
ga::Config paper_ga_config(std::uint32_t max_generations) {
    ga::Config config;
    config.population = 500;
    config.settings = {{ga::Pairing::cost_weighted, ga::Mating::blend}};
    config.max_generations = max_generations;
    config.acceptable_cost = 1.5;
    config.chaining = ga::Chaining::learned;
    return config;
}

ql::Config paper_ql_config() {
    ql::Config config;
    config.characters = 1;
    config.iterations = 20;
    config.steps = 40;
    return config;
}

struct ElapsedRow {
    std::string method, parameters, backend;
    double milliseconds = 0;
    double paper_milliseconds = 0;
};

void write_text(const std::string& path, const std::string& text) {
    std::ofstream out(path);
    out << text;
    if (!out) throw ResourceError("popengine_experiments: cannot write " + path);
}

void write_json(const std::string& path, const Machine& machine, const Options& options, double read_bps,
                double triad_bps, const std::vector<ThroughputRow>& throughput, const std::vector<ElapsedRow>& latency,
                const std::vector<TableRun>& tables, const std::vector<ElapsedRow>& elapsed,
                const std::vector<float>& ga_curve, const std::vector<double>& ql_curve) {
    cli::Json json;
    json["machine"] = {{"cpu", machine.cpu},
                       {"cores", machine.cores},
                       {"date_utc", machine.date},
                       {"cpu_backend", machine.cpu_backend},
                       {"vulkan_device", machine.vulkan_device},
                       {"LP_NUM_THREADS", machine.lp_num_threads},
                       {"repeats", options.repeats},
                       {"quick", options.quick}};
    json["bandwidth"] = {{"array_bytes", 1u << 30},
                         {"threads", 2},
                         {"read_bytes_per_second", read_bps},
                         {"triad_bytes_per_second", triad_bps}};
    json["throughput"] = cli::Json::array();
    for (const ThroughputRow& row : throughput) {
        cli::Json engines = cli::Json::array();
        for (const auto& [engine, rate] : row.loop_rate) {
            cli::Json entry = {{"engine", engine}, {"loop_evaluations_per_second", rate}};
            if (row.run_rate.count(engine)) entry["run_evaluations_per_second"] = row.run_rate.at(engine);
            entry["generations"] = row.generations.at(engine);
            entry["repeats"] = row.repeats.at(engine);
            engines.push_back(entry);
        }
        for (const auto& [engine, why] : row.skipped) engines.push_back({{"engine", engine}, {"skipped", why}});
        json["throughput"].push_back({{"population", row.population}, {"genes", 150}, {"engines", engines}});
    }
    json["single_run_latency"] = cli::Json::array();
    for (const ElapsedRow& row : latency) {
        json["single_run_latency"].push_back(
            {{"run", row.parameters}, {"backend", row.backend}, {"milliseconds", row.milliseconds}});
    }
    json["tables"] = cli::Json::array();
    for (const TableRun& run : tables) {
        cli::Json settings = cli::Json::array();
        for (const ga::SettingSummary& s : run.summaries) {
            settings.push_back({{"pairing", ga::to_string(s.setting.pairing)},
                                {"mating", ga::to_string(s.setting.mating)},
                                {"steps", s.steps},
                                {"cost", s.cost},
                                {"motion_error", s.motion_error}});
        }
        json["tables"].push_back({{"table", run.table},
                                  {"backend", run.backend},
                                  {"layout", ga::to_string(run.layout)},
                                  {"seconds", run.seconds},
                                  {"evaluations", run.evaluations},
                                  {"settings", settings}});
    }
    json["table4"] = cli::Json::array();
    for (const ElapsedRow& row : elapsed) {
        json["table4"].push_back({{"method", row.method},
                                  {"parameters", row.parameters},
                                  {"backend", row.backend},
                                  {"milliseconds", row.milliseconds},
                                  {"paper_milliseconds", row.paper_milliseconds}});
    }
    json["figure8"] = {{"ga_motion_error", cli::exact_floats(ga_curve)}, {"ql_error_mean", ql_curve}};
    std::ofstream out(path);
    cli::write_json(out, json);
    if (!out) throw ResourceError("popengine_experiments: cannot write " + path);
}

int run_experiments(const Options& options) {
    ::mkdir(options.out.c_str(), 0755);
    const motion::Reference reference = motion::extract_reference(motion::bundled_walk());

    std::vector<std::unique_ptr<Backend>> owned;
    owned.push_back(make_cpu_backend(0));
    Machine machine;
    machine.cpu = cpu_model();
    machine.cores = std::thread::hardware_concurrency();
    machine.date = utc_now();
    machine.cpu_backend = owned[0]->device_description();
    const char* lp_threads = std::getenv("LP_NUM_THREADS");
    machine.lp_num_threads = lp_threads ? lp_threads : "unset (lavapipe default: one per core)";
    try {
        owned.push_back(make_vulkan_backend(std::nullopt));
        machine.vulkan_device = owned[1]->device_description();
    } catch (const std::exception& error) {
        machine.vulkan_device = std::string("unavailable: ") + error.what();
    }
    std::vector<Backend*> backends;
    for (auto& backend : owned) backends.push_back(backend.get());

    std::ostringstream md;
    md << "# popengine experiments\n\nMachine: " << machine.cpu << ", " << machine.cores << " cores; CPU backend: "
       << machine.cpu_backend << "; Vulkan: " << machine.vulkan_device << "; LP_NUM_THREADS " << machine.lp_num_threads
       << ". Date (UTC): " << machine.date << ". Medians of " << options.repeats
       << " runs unless a table says otherwise. Reference: the bundled CMU walk (" << reference.frames << " frames x "
       << reference.transforms() << " transforms).\n";

    // The physical limit first, on a quiet process: 1 GiB arrays, 2 threads.
    const Bandwidth bandwidth = options.paper ? Bandwidth{} : measure_bandwidth(std::size_t(1) << 30, 2, options.repeats);
    std::vector<ThroughputRow> throughput;
    std::vector<ElapsedRow> latency, elapsed;
    std::ostringstream later;
    if (!options.paper) {
        md << "\n## Memory bandwidth (STREAM-like, 1 GiB arrays, 2 threads)\n\n| read | triad |\n|---|---|\n| "
           << fixed(bandwidth.read_bytes_per_second / 1e9, 1) << " GB/s | " << fixed(bandwidth.triad_bytes_per_second / 1e9, 1)
           << " GB/s |\n";
        std::cerr << "popengine_experiments: bandwidth done\n";

        throughput = measure_throughput(backends, reference, options);
        const double bytes_per_evaluation = 3.0 * reference.frames * reference.transforms() * 4;
        const double bound = bandwidth.triad_bytes_per_second / bytes_per_evaluation;
        md << "\n## Whole GA runs: evaluations/s vs N (whole motion, G = 150, generation loop)\n\n"
           << "Evaluations/s of the generation loop (children bred and costed per second); popengine's whole `ga::run`"
           << " (initial population of 3N evaluations, set-up and allocation included) in brackets. Bandwidth bound: a"
           << " child reads two parents and writes itself, 3 x 150 x 4 bytes, so the triad allows " << si(bound)
           << " evaluations/s.\n\n| engine | generations |";
        for (const ThroughputRow& row : throughput) md << " N = " << row.population << " |";
        md << "\n|---|---|";
        for (std::size_t i = 0; i < throughput.size(); ++i) md << "---|";
        std::vector<std::string> engines;
        for (Backend* backend : backends) engines.push_back("popengine " + backend->name());
        engines.insert(engines.end(), {"fast plain C++ loop", "pagmo2 sga"});
        for (const std::string& engine : engines) {
            md << "\n| " << engine << " | ";
            for (const ThroughputRow& row : throughput) md << (row.generations.count(engine) ? std::to_string(row.generations.at(engine)) + " " : "");
            md << "|";
            for (const ThroughputRow& row : throughput) {
                if (!row.loop_rate.count(engine)) {
                    md << " - |";
                    continue;
                }
                md << " " << si(row.loop_rate.at(engine));
                if (row.run_rate.count(engine)) md << " (" << si(row.run_rate.at(engine)) << ")";
                md << " |";
            }
        }
        md << "\n\nRatios popengine / peer (generation loops), and popengine's fraction of the bandwidth bound:\n\n| ratio |";
        for (const ThroughputRow& row : throughput) md << " N = " << row.population << " |";
        md << "\n|---|";
        for (std::size_t i = 0; i < throughput.size(); ++i) md << "---|";
        for (Backend* backend : backends) {
            const std::string ours = "popengine " + backend->name();
            for (const std::string peer : {"fast plain C++ loop", "pagmo2 sga"}) {
                md << "\n| " << ours << " / " << peer << " |";
                for (const ThroughputRow& row : throughput) {
                    if (row.loop_rate.count(ours) && row.loop_rate.count(peer)) {
                        md << " " << fixed(row.loop_rate.at(ours) / row.loop_rate.at(peer), 1) << "x |";
                    } else {
                        md << " - |";
                    }
                }
            }
            md << "\n| " << ours << " / bandwidth bound |";
            for (const ThroughputRow& row : throughput) {
                md << (row.loop_rate.count(ours) ? " " + fixed(100.0 * row.loop_rate.at(ours) / bound, 1) + "% |" : " - |");
            }
        }
        md << "\n";
        std::cout << md.str() << std::flush;

        // The single N = 320 x 100-generation run end to end, warm (pipelines built, shader cache filled above).
        later << "\n## One N = 320 x 100-generation run, end to end (ga::run, AC = 0 so all 100 generations run)\n\n"
              << "| layout | backend | ms (median of " << std::max(options.repeats, 5) << ") |\n|---|---|---|\n";
        for (const ga::Layout layout : {ga::Layout::whole_motion, ga::Layout::clustered}) {
            for (Backend* backend : backends) {
                ga::Config config = throughput_config(320, 100);
                config.layout = layout;
                ga::run(*backend, reference, config);
                std::vector<double> ms;
                for (int r = 0; r < std::max(options.repeats, 5); ++r) ms.push_back(ga::run(*backend, reference, config).seconds * 1e3);
                const std::string what = ga::to_string(layout) + " (" + (layout == ga::Layout::clustered ? "25 x 6" : "1 x 150") + " genes)";
                latency.push_back({"ga", what, backend->name(), median(ms), 0});
                later << "| " << what << " | " << backend->name() << " | " << fixed(median(ms), 1) << " |\n";
            }
        }
    }

    // Tables 2 and 3 as one batch each, clustered (the paper's layout) and whole motion, on every backend.
    const std::uint32_t trials = options.trials ? std::uint32_t(options.trials) : options.quick ? 2 : 25;
    std::vector<TableRun> tables;
    later << "\n## The paper's Tables 2 and 3: 5 pairings x 3 matings x " << trials << " trials, one batch each\n";
    for (const PaperTable& paper : kPaperTables) {
        for (const ga::Layout layout : {ga::Layout::clustered, ga::Layout::whole_motion}) {
            std::vector<TableRun> runs;
            for (Backend* backend : backends) runs.push_back(run_table(*backend, reference, paper, layout, trials));
            print_table(later, paper, runs[0], trials);
            later << "\nOne batch per backend:";
            for (const TableRun& run : runs) later << " " << run.backend << " " << fixed(run.seconds, 2) << " s;";
            if (runs.size() == 2) later << " largest |cpu - vulkan| of the averaged steps and costs: " << largest_difference(runs[0], runs[1]);
            later << "\n";
            tables.insert(tables.end(), runs.begin(), runs.end());
            std::cerr << "popengine_experiments: " << paper.name << " " << ga::to_string(layout) << " done\n";
        }
    }
    write_steps_analysis(later, *backends[0], reference, trials);
    {
        // Table 2's clustered cost curves, averaged over pairings, one series per mating.
        const TableRun& table2 = tables[0];
        std::vector<report::Series> series;
        const char* colors[] = {"#1f77b4", "#ff7f0e", "#2ca02c"};
        for (int m = 0; m < 3; ++m) {
            report::Series s{ga::to_string(kMatings[m]), colors[m], {}};
            for (int p = 0; p < 5; ++p) {
                const auto& curve = table2.summaries[std::size_t(p * 3 + m)].cost_curve;
                if (s.y.size() < curve.size()) s.y.resize(curve.size(), 0.0);
                for (std::size_t g = 0; g < s.y.size(); ++g) s.y[g] += curve[std::min(g, curve.size() - 1)] / 5;
            }
            series.push_back(std::move(s));
        }
        write_text(options.out + "/table2_cost.svg",
                   report::line_chart_svg("Table 2 (N = 320, clustered): mean best cost, averaged over pairings",
                                          "generation", "cost (mean |learnt - original|)", series));
    }

    // Table 4: elapsed real time of QL (1 character, 20 iterations x 40 steps) and of the GA (N = 500).
    if (!options.paper) {
        const int elapsed_repeats = std::max(options.repeats, 5);
        later << "\n## Table 4: elapsed real time (median of " << elapsed_repeats << ", whole run end to end)\n\n"
              << "| method | parameters | backend | ms | paper ms |\n|---|---|---|---|---|\n";
        for (Backend* backend : backends) {
            std::vector<double> ql_ms, ga_ms;
            ql::run(*backend, reference, paper_ql_config());
            for (int r = 0; r < elapsed_repeats; ++r) {
                const auto started = Clock::now();
                ql::run(*backend, reference, paper_ql_config());
                ql_ms.push_back(seconds_since(started) * 1e3);
                ga_ms.push_back(ga::run(*backend, reference, paper_ga_config(100)).seconds * 1e3);
            }
            elapsed.push_back({"QL", "1 character, 20 iterations x 40 steps", backend->name(), median(ql_ms), 3620});
            elapsed.push_back({"GA", "N = 500, cost weighted + blending, clustered, MI = 100, AC = 1.5", backend->name(), median(ga_ms), 3520});
        }
        for (const ElapsedRow& row : elapsed) {
            later << "| " << row.method << " | " << row.parameters << " | " << row.backend << " | " << fixed(row.milliseconds, 2)
                  << " | " << row.paper_milliseconds << " |\n";
        }
    }

    // Figure 8: error per iteration, the GA (one trial, 20 generations) vs QL (one character, 20 iterations).
    ga::Config figure_ga = paper_ga_config(20);
    figure_ga.follow_motion_error = true;
    figure_ga.acceptable_cost = 0.0;   // every generation runs, as every QL iteration does
    const std::vector<float> ga_curve = ga::run(*backends[0], reference, figure_ga).trials[0].motion_error_curve;
    const std::vector<double> ql_curve = ql::run(*backends[0], reference, paper_ql_config()).error_mean;
    // The paper's Figure 8 sums |learned - original| over every frame and channel: the mean x F x T.
    const double values = double(reference.frames) * reference.transforms();
    {
        std::ostringstream csv;
        csv << "iteration,ga_motion_error,ql_error,ga_error_sum,ql_error_sum\n";
        for (std::size_t i = 0; i < ga_curve.size(); ++i) {
            const bool ql = i >= 1 && i <= ql_curve.size();
            csv << i << "," << ga_curve[i] << ",";
            if (ql) csv << ql_curve[i - 1];
            csv << "," << ga_curve[i] * values << ",";
            if (ql) csv << ql_curve[i - 1] * values;
            csv << "\n";
        }
        write_text(options.out + "/figure8.csv", csv.str());
        report::Series ga_series{"GA (N = 500, one trial)", "#1f77b4", {}};
        report::Series ql_series{"QL (one character)", "#d62728", {}};
        for (std::size_t i = 1; i < ga_curve.size(); ++i) ga_series.y.push_back(ga_curve[i]);
        ql_series.y = ql_curve;
        write_text(options.out + "/figure8.svg",
                   report::line_chart_svg("Figure 8: error per iteration, GA vs QL (bundled CMU walk)", "iteration - 1",
                                          "mean |learned - original| (inches and degrees)", {ga_series, ql_series}));
    }
    later << "\n## Figure 8: error per iteration (mean |learned - original| over 25 frames x 6 transforms)\n\n"
          << "GA: N = 500, cost weighted + blending, clustered, every generation run; QL: 1 character, 20 iterations x 40"
          << " steps. The paper's values at the 20th step: GA 62, QL 96 (its units, summed over its frames and"
          << " channels).\n\n| iteration | GA mean | QL mean | GA sum | QL sum |\n|---|---|---|---|---|\n";
    for (std::size_t i = 1; i < ga_curve.size(); ++i) {
        const bool ql = i <= ql_curve.size();
        later << "| " << i << " | " << fixed(ga_curve[i], 3) << " | " << (ql ? fixed(ql_curve[i - 1], 3) : "-") << " | "
              << fixed(ga_curve[i] * values, 1) << " | " << (ql ? fixed(ql_curve[i - 1] * values, 1) : "-") << " |\n";
    }
    std::cout << later.str() << std::flush;
    md << later.str();

    const std::string name = options.paper ? "/paper" : "/experiments";
    write_text(options.out + name + ".md", md.str());
    write_json(options.out + name + ".json", machine, options, bandwidth.read_bytes_per_second,
               bandwidth.triad_bytes_per_second, throughput, latency, tables, elapsed, ga_curve, ql_curve);
    std::cerr << "popengine_experiments: wrote " << options.out << name << ".{json,md}, figure8.{csv,svg}, table2_cost.svg\n";
    return 0;
}

void usage(std::ostream& out) {
    out << "usage: popengine_experiments [--out DIR] [--repeats K] [--quick] [--paper] [--trials K]\n"
           "  --out DIR     where the results go (default bench/results)\n"
           "  --repeats K   runs per measurement, the median reported (default 3)\n"
           "  --quick       N <= 10^4 and 2 trials per table: a smoke run of every section\n"
           "  --paper       only Tables 2 and 3 and Figure 8, into paper.{json,md}\n"
           "  --trials K    trials per table cell (default 25, the paper's; --quick: 2)\n";
}

}  // namespace
}  // namespace pe::bench

int main(int argc, char** argv) {
    pe::bench::Options options;
    for (int i = 1; i < argc; ++i) {
        const std::string flag = argv[i];
        if (flag == "--help") {
            pe::bench::usage(std::cout);
            return 0;
        } else if (flag == "--quick") {
            options.quick = true;
        } else if (flag == "--paper") {
            options.paper = true;
        } else if ((flag == "--out" || flag == "--repeats" || flag == "--trials") && i + 1 < argc) {
            const std::string value = argv[++i];
            if (flag == "--out") options.out = value;
            else if (flag == "--repeats") options.repeats = std::max(1, std::atoi(value.c_str()));
            else options.trials = std::max(1, std::atoi(value.c_str()));
        } else {
            std::cerr << "popengine_experiments: unknown flag '" << flag << "'\n";
            pe::bench::usage(std::cerr);
            return 2;
        }
    }
    try {
        return pe::bench::run_experiments(options);
    } catch (const pe::InputError& error) {
        std::cerr << "popengine_experiments: " << error.what() << "\n";
        return 2;
    } catch (const pe::ResourceError& error) {
        std::cerr << "popengine_experiments: " << error.what() << "\n";
        return 3;
    } catch (const std::exception& error) {
        std::cerr << "popengine_experiments: " << error.what() << "\n";
        return 1;
    }
}
