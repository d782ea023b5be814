// The backend-neutral half of QlSession (host/backend_ql.hpp): argument checks, counts, QL's host-memory rule,
// and the two ways a backend's learn_ql uses a session.
#include <unistd.h>

#include <stdexcept>
#include <string>

#include "../backend.hpp"
#include "../errors.hpp"

namespace pe {

void check_ql_host_memory(std::uint64_t bytes, const std::string& what) {
    const std::uint64_t physical = std::uint64_t(sysconf(_SC_PHYS_PAGES)) * std::uint64_t(sysconf(_SC_PAGE_SIZE));
    if (bytes > physical / 2) {
        throw ResourceError("ql: " + what + " need " + std::to_string(bytes) + " bytes of host memory; this machine has " +
                            std::to_string(physical) + " (at most half of it is used)");
    }
}

QlSession::QlSession(const QlSchedule& schedule) : schedule_(schedule), done_(schedule.first_iteration) {
    if (schedule.first_iteration >= schedule.end_iteration || schedule.end_iteration > schedule.iterations) {
        throw std::invalid_argument("QlSession: iterations [" + std::to_string(schedule.first_iteration) + ", " +
                                    std::to_string(schedule.end_iteration) +
                                    ") are not a non-empty span of the schedule's " +
                                    std::to_string(schedule.iterations));
    }
    schedule_.start_q_tables = {};
}

void QlSession::advance(std::uint32_t end_iteration) {
    const std::uint32_t end = schedule_.end_iteration;
    if (end_iteration <= done_ || end_iteration > end) {
        throw std::invalid_argument("QlSession::advance: end iteration " + std::to_string(end_iteration) +
                                    " is not in (" + std::to_string(done_) + ", " + std::to_string(end) + "]");
    }
    learn_seconds_ += learn_iterations(done_, end_iteration);
    done_ = end_iteration;
}

void QlSession::check_learned(const char* what) const {
    // Policies and errors are written by an iteration's roll-out: before the first there are none.
    if (done_ == schedule_.first_iteration) {
        throw std::logic_error(std::string("QlSession::") + what + ": no iteration learned yet");
    }
}

std::vector<float> QlSession::learner_errors(std::uint32_t first) {
    check_learned("learner_errors");
    if (first < schedule_.first_iteration || first >= done_) {
        throw std::invalid_argument("QlSession::learner_errors: first iteration " + std::to_string(first) +
                                    " is not in [" + std::to_string(schedule_.first_iteration) + ", " +
                                    std::to_string(done_) + ")");
    }
    return read_learner_errors(first, done_);
}

std::vector<std::uint32_t> QlSession::policies() {
    check_learned("policies");
    return read_policies();
}

std::vector<float> QlSession::q_tables() {
    ++traffic_.q_table_reads;
    return read_q_tables();
}

QlLearned Backend::learn_ql(const QlProblem& problem, const QlSchedule& schedule) {
    const std::unique_ptr<QlSession> session = start_ql(problem, schedule);
    QlLearned learned;
    session->advance(schedule.end_iteration);
    learned.learner_errors = session->learner_errors(schedule.first_iteration);
    learned.policies = session->policies();
    if (schedule.keep_q_tables) learned.q_tables = session->q_tables();
    learned.learn_seconds = session->learn_seconds();
    learned.device_seconds = session->device_seconds();
    return learned;
}

}  // namespace pe
