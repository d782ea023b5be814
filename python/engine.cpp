// popengine.Backend and popengine.Engine: the library's ga::Engine driven from Python, generation by generation.
// A Backend is one device (or the CPU's cores) that any number of engines share, one call at a time: each call
// releases the GIL and holds the backend's lock, so other Python threads run meanwhile.
#include <pybind11/functional.h>
#include <pybind11/stl.h>

#include <memory>
#include <mutex>
#include <sstream>
#include <type_traits>

#include "binding.hpp"
#include "errors.hpp"
#include "ga/engine.hpp"

namespace pe::python {
namespace {

struct BackendHandle {
    std::unique_ptr<Backend> backend;
    std::string notice;   // why `auto` chose what it chose, where it says
    std::mutex mutex;
};

std::shared_ptr<BackendHandle> make_backend_handle(const std::string& kind, std::optional<std::uint32_t> device,
                                                   unsigned threads) {
    BackendOptions options;
    try {
        options.choice = parse_backend_choice(kind);
    } catch (const InputError& error) {
        throw py::value_error(std::string("popengine.Backend: ") + error.what());
    }
    options.device_index = device;
    options.cpu_threads = threads;
    auto handle = std::make_shared<BackendHandle>();
    std::ostringstream notices;
    {
        py::gil_scoped_release release;
        handle->backend = make_backend(options, notices);
    }
    handle->notice = notices.str();
    return handle;
}

class EngineHandle {
public:
    EngineHandle(std::shared_ptr<BackendHandle> backend, std::shared_ptr<const ProblemSpec> problem, const py::kwargs& keywords)
        : backend_(std::move(backend)), problem_(std::move(problem)), config_(engine_config(*problem_, keywords)) {
        locked([&] {
            engine_ = problem_->benchmark ? std::make_unique<ga::Engine>(*backend_->backend, *problem_->benchmark, config_)
                                          : std::make_unique<ga::Engine>(*backend_->backend, *problem_->reference, config_);
        });
    }

    // Freeing the batch is a call on the backend like any other.
    ~EngineHandle() {
        py::gil_scoped_release release;
        const std::lock_guard<std::mutex> lock(backend_->mutex);
        engine_.reset();
    }
    EngineHandle(const EngineHandle&) = delete;
    EngineHandle& operator=(const EngineHandle&) = delete;

    // Read under the lock, as another thread may be stepping this engine.
    bool done() const { return read([&] { return engine_->done(); }); }
    std::uint32_t generation() const { return read([&] { return engine_->generation(); }); }
    std::uint32_t running() const { return read([&] { return engine_->running(); }); }
    std::uint32_t populations() const { return read([&] { return engine_->populations(); }); }

    void step() {
        locked([&] {
            if (engine_->done())
                throw py::value_error("popengine.Engine.step: the run is done at generation " +
                                      std::to_string(engine_->generation()) +
                                      (engine_->generation() >= config_.max_generations
                                           ? " (max_generations)"
                                           : ": every population stopped below acceptable_cost"));
            engine_->step();
        });
    }

    // An exception from `progress` (KeyboardInterrupt included) ends the run with it.
    py::dict run(const std::optional<std::function<void(std::uint32_t)>>& progress) {
        while (!done()) {
            step();
            if (progress) (*progress)(generation());
            if (PyErr_CheckSignals() != 0) throw py::error_already_set();
        }
        return result();
    }

    py::tuple population(py::ssize_t index) {
        const auto count = py::ssize_t(populations());
        if (index < -count || index >= count)
            throw py::index_error("popengine.Engine.population: no population " + std::to_string(index) + " of " +
                                  std::to_string(count));
        ga::Engine::Chromosomes chromosomes;
        locked([&] { chromosomes = engine_->population(std::uint32_t(index < 0 ? index + count : index)); });
        const auto n = py::ssize_t(chromosomes.costs.size());
        return py::make_tuple(array(chromosomes.genes, {n, py::ssize_t(chromosomes.genes.size()) / n}),
                              array(chromosomes.costs, {n}));
    }

    py::dict result() {
        ga::Result result;
        locked([&] { result = engine_->result(); });
        // A trial's best chromosomes: one per frame cluster in the walk's clustered layout, else one.
        const bool clustered = problem_->reference && config_.layout == ga::Layout::clustered;
        py::dict out = result_dict(result, clustered ? py::ssize_t(problem_->reference->frames) : 1);
        out["problem"] = problem_->name;
        out["device"] = backend_->backend->device_description();
        out["generation"] = generation();
        if (problem_->benchmark && !problem_->benchmark->host_cost) out["optimum"] = ga::benchmark(problem_->name).optimum;
        else if (problem_->reference) add_walk(out, problem_->source, *problem_->reference, result);
        return out;
    }

    void checkpoint(const py::object& path) {
        const std::string file = path_text("popengine.Engine.checkpoint: path", path);
        locked([&] { engine_->checkpoint(file); });
    }

    const std::shared_ptr<BackendHandle>& backend() const { return backend_; }
    const std::shared_ptr<const ProblemSpec>& problem() const { return problem_; }

private:
    // Without the GIL while it waits: a step holding the lock takes the GIL to call a problem's Python cost.
    template <typename Read>
    std::invoke_result_t<Read> read(Read value) const {
        const py::gil_scoped_release release;
        const std::lock_guard<std::mutex> lock(backend_->mutex);
        return value();
    }

    // `work` without the GIL, holding the backend; a validation message from it fails the call.
    template <typename Work>
    void locked(Work work) {
        const ValidationWatch validation;
        {
            py::gil_scoped_release release;
            const std::lock_guard<std::mutex> lock(backend_->mutex);
            work();
        }
        validation.check();
    }

    std::shared_ptr<BackendHandle> backend_;
    std::shared_ptr<const ProblemSpec> problem_;
    const ga::Config config_;
    std::unique_ptr<ga::Engine> engine_;
};

constexpr const char* kEngineDoc =
    "Engine(backend, problem, **config): the GA on `problem`, every setting, trial and island in one batch on\n"
    "`backend`, made with its initial population (generation 0), or continued from a checkpoint (resume=path).\n\n"
    "config keywords (ga::Config; default in brackets, None for it):\n"
    "  population [320]: chromosomes per population, N\n"
    "  keep [0.5]: fraction kept by natural selection\n"
    "  oversample [2; 1, the only value, for a problem with a cost]: the first population is the best N of\n"
    "    this many x N\n"
    "  pairing ['random']: top-bottom, random, rank-weighted, cost-weighted, tournament; a str or a list\n"
    "  mating ['blend']: crossover, uniform, blend; a str or a list (settings: every pairing x every mating)\n"
    "  blend_rate [None]: b in [0, 1], or None: drawn per gene\n"
    "  mutation_rate [0.05], tournament_size [2]\n"
    "  acceptable_cost [the walk 1.5, another problem 0]: a population stops below it (0: never)\n"
    "  max_generations [100], trials [1], seed [1]\n"
    "  the walk's: layout ['clustered' | 'whole'], chaining ['original' | 'learned'], cost ['mae' | 'rmse'],\n"
    "    follow_motion_error [False]: record every trial's motion error after each generation\n"
    "  islands [1], topology ['ring' | 'full' | 'none'], replacement ['worst' | 'random'],\n"
    "    migration_period [10], migrants [1]\n"
    "  checkpoint [None]: a file written every checkpoint_every [10] generations and at the end\n"
    "  resume [None]: a checkpoint of the same problem and config (max_generations may grow) to continue\n\n"
    "A bad value raises ValueError with the library's message; a keyword of the wrong type TypeError.";

}  // namespace

void bind_engine(py::module_& m) {
    py::class_<BackendHandle, std::shared_ptr<BackendHandle>>(m, "Backend",
        "Backend(kind='auto', device=None, threads=0): where the kernels run, for any number of runs. kind: 'cpu',\n"
        "'vulkan' or 'auto' (Vulkan on a GPU, else the CPU); device: a Vulkan device index (popengine devices);\n"
        "threads: the CPU backend's (0: every core). No usable Vulkan raises popengine.DeviceError.")
        .def(py::init(&make_backend_handle), py::arg("kind") = "auto", py::arg("device") = py::none(), py::arg("threads") = 0)
        .def_property_readonly("name", [](const BackendHandle& b) { return b.backend->name(); }, "'cpu' or 'vulkan'")
        .def_property_readonly("device", [](const BackendHandle& b) { return b.backend->device_description(); },
                               "what runs the kernels")
        .def_readonly("notice", &BackendHandle::notice, "why 'auto' chose this backend, where it says ('' otherwise)")
        .def("__repr__", [](const BackendHandle& b) { return "<popengine.Backend " + b.backend->name() + ": " +
                                                             b.backend->device_description() + ">"; });
    py::class_<EngineHandle>(m, "Engine", kEngineDoc)
        .def(py::init<std::shared_ptr<BackendHandle>, std::shared_ptr<const ProblemSpec>, const py::kwargs&>(),
             py::arg("backend"), py::arg("problem"))
        .def("step", &EngineHandle::step, "Breeds the next generation; ValueError once the run is done.")
        .def("run", &EngineHandle::run, py::arg("progress") = py::none(),
             "run(progress=None) -> dict: steps until done, calling progress(generation) after each step (an\n"
             "exception it raises ends the run and propagates); returns result().")
        .def_property_readonly("done", &EngineHandle::done,
                               "max_generations reached, or every population stopped below acceptable_cost")
        .def_property_readonly("generation", &EngineHandle::generation, "the last generation bred (0: the initial one)")
        .def_property_readonly("running", &EngineHandle::running, "populations that still breed")
        .def_property_readonly("populations", &EngineHandle::populations,
                               "P: settings x trials x islands (the clustered walk: x frames), setting-major")
        .def("population", &EngineHandle::population, py::arg("index"),
             "population(index) -> (genes (N, G) float32, costs (N,) float32): population `index`'s chromosomes\n"
             "in slot order (not sorted), one download of its genes.")
        .def("result", &EngineHandle::result,
             "result() -> dict: the trials as they stand, with popengine.ga's keys (help(popengine.ga)) and\n"
             "generation: problem, backend, device, evaluations, seconds, pairing, mating, trial, steps, cost,\n"
             "cost_curve, best_chromosomes; a benchmark's optimum; the walk's motion_error, learned and so on.")
        .def("checkpoint", &EngineHandle::checkpoint, py::arg("path"),
             "checkpoint(path): writes the run's state; Engine(..., resume=path) with the same problem and config\n"
             "continues it bit for bit.")
        .def_property_readonly("backend", &EngineHandle::backend)
        .def_property_readonly("problem", &EngineHandle::problem);
}

}  // namespace pe::python
