// Q-learning as a backend operation (Backend::learn_ql, or a QlSession from Backend::start_ql over several
// calls): the problem a batch of learners learns, how they learn it, and what comes back, in the layouts of
// kernels/ql.h. The QL driver (host/ql)
// builds these from a reference motion and a ql::Config; both backends run every learner from the same kernel
// source.
#pragma once
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace pe {

// One learner per (character, transform); every character learns the same problem.
struct QlProblem {
    std::uint32_t frames = 0, transforms = 0, max_actions = 0;
    std::vector<float> start;                   // [transform]: learned(-1)
    std::vector<float> original;                // [frame][transform]
    std::vector<float> action_values;           // [transform][max_actions], zero-padded
    std::vector<std::uint32_t> action_counts;   // [transform], each in [2, max_actions]
};

// How each learner learns: `iterations` of `steps` episodes, epsilon linear from epsilon_first (iteration 0)
// to epsilon_last (the last one), Watkins Q(lambda) updates with alpha, gamma, lambda, traces below trace_cut
// dropped (0: none; kernels/ql.h: ql_trace_reach).
// One call learns iterations [first_iteration, end_iteration) of them, from start_q_tables (laid out as
// QlLearned::q_tables) or, when that is empty, from Q = 0; learner_errors then holds those iterations only. So a
// run learned in several calls, each continuing the last one's tables, equals the run learned in one.
struct QlSchedule {
    std::uint32_t characters = 1;
    std::uint32_t iterations = 1;
    std::uint32_t steps = 1;
    float alpha = 0.1f, gamma = 0.9f, lambda = 0.9f;
    float epsilon_first = 0.1f, epsilon_last = 0.0f;
    float trace_cut = 0.0f;
    std::uint64_t seed = 1;
    bool keep_q_tables = false;
    std::uint32_t first_iteration = 0, end_iteration = 1;
    std::span<const float> start_q_tables;
    // Host memory the caller already holds for this run (the QL driver: its results): a backend that keeps the
    // learners in host memory counts it in QL's rule (check_ql_host_memory) beside its own.
    std::uint64_t host_bytes_held = 0;

    std::uint32_t learned_iterations() const { return end_iteration - first_iteration; }
};

struct QlLearned {
    std::vector<float> learner_errors;           // [iteration][transform][character]: sums over frames
    std::vector<std::uint32_t> policies;         // [character][transform][frame]: greedy actions
    std::vector<float> q_tables;                 // [character][transform][frame][max_actions], when kept
    double learn_seconds = 0;                    // the learning itself, without set-up and read-back
    std::optional<double> device_seconds;        // the device's own time, where it has timestamps
};

// What crossed between the caller's memory and the learners' state in a session: bytes each way, and how often
// the Q tables were read. On Vulkan these are the uploads and downloads (through staging where the memory is not
// host-visible); on the CPU backend, the copies into and out of the session's own tables.
struct QlTraffic {
    std::uint64_t uploaded_bytes = 0;
    std::uint64_t downloaded_bytes = 0;
    std::uint32_t q_table_reads = 0;
};

// The learners of one run kept in the backend between calls: the tables, policies and errors stay where the
// learning happens (device memory on Vulkan, with the pipeline and buffers made once), and nothing crosses to the
// host unless read. Learns the schedule's span [first_iteration, end_iteration) as advance() asks, bit for bit
// what one learn_ql call over the span gives. A session must not outlive the backend that made it.
class QlSession {
public:
    virtual ~QlSession() = default;

    // Learns the iterations from iterations_done() up to end_iteration; nothing is read back. Throws
    // std::invalid_argument unless iterations_done() < end_iteration <= the schedule's end_iteration.
    void advance(std::uint32_t end_iteration);
    std::uint32_t iterations_done() const { return done_; }

    // Reads, each a download on Vulkan; policies() and learner_errors() throw std::logic_error before any advance.
    // learner_errors(first) reads iterations [first, iterations_done()) only, so that a run read at each
    // checkpoint reads every row once; it throws std::invalid_argument unless the schedule's first_iteration <=
    // first < iterations_done().
    std::vector<float> learner_errors(std::uint32_t first);   // [iteration][transform][character]
    std::vector<std::uint32_t> policies();      // [character][transform][frame]: greedy after the last iteration
    std::vector<float> q_tables();              // [character][transform][frame][max_actions], zero-padded

    double learn_seconds() const { return learn_seconds_; }                    // summed over advance() calls
    std::optional<double> device_seconds() const { return device_seconds_; }   // likewise, where timestamped
    const QlTraffic& traffic() const { return traffic_; }

protected:
    // Throws std::invalid_argument unless first_iteration < end_iteration <= iterations. Keeps the schedule but
    // not its start_q_tables: those are the caller's, for the backend's constructor to read once.
    explicit QlSession(const QlSchedule& schedule);
    const QlSchedule& schedule() const { return schedule_; }
    void count_upload(std::uint64_t bytes) { traffic_.uploaded_bytes += bytes; }
    void count_download(std::uint64_t bytes) { traffic_.downloaded_bytes += bytes; }
    void add_device_seconds(double seconds) { device_seconds_ = device_seconds_.value_or(0) + seconds; }

private:
    // The backend's work: learn_iterations(first, end) learns [first, end) and returns the seconds the learning
    // itself took (without recording or set-up); read_learner_errors reads the rows of iterations [first, end).
    virtual double learn_iterations(std::uint32_t first, std::uint32_t end) = 0;
    virtual std::vector<float> read_learner_errors(std::uint32_t first, std::uint32_t end) = 0;
    virtual std::vector<std::uint32_t> read_policies() = 0;
    virtual std::vector<float> read_q_tables() = 0;
    void check_learned(const char* what) const;

    QlSchedule schedule_;
    std::uint32_t done_;
    double learn_seconds_ = 0;
    std::optional<double> device_seconds_;
    QlTraffic traffic_;
};

// QL's rule for what one run keeps in host memory (the driver's results and the CPU session's tables, together):
// at most half the machine's memory. Throws ResourceError "ql: WHAT need N bytes of host memory; ..." where
// `bytes` exceed it.
void check_ql_host_memory(std::uint64_t bytes, const std::string& what);

}  // namespace pe
