#include "ga/checkpoint.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <bit>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <type_traits>

#include "errors.hpp"

namespace pe::ga {
namespace {

// Numbers are stored as their bytes in memory: the format is little-endian on every machine that builds this.
static_assert(std::endian::native == std::endian::little);

constexpr char kMagic[8] = {'P', 'E', 'G', 'A', 'C', 'K', 'P', 'T'};
constexpr std::size_t kHeaderBytes = sizeof(kMagic) + 4 + 4 + 8 + 8;

std::uint64_t fnv1a64(const char* data, std::size_t bytes) {
    std::uint64_t hash = 14695981039346656037ull;
    for (std::size_t i = 0; i < bytes; ++i) {
        hash ^= static_cast<unsigned char>(data[i]);
        hash *= 1099511628211ull;
    }
    return hash;
}

class Writer {
public:
    template <typename T>
    void put(T value) {
        static_assert(std::is_trivially_copyable_v<T>);
        bytes_.append(reinterpret_cast<const char*>(&value), sizeof(T));
    }
    template <typename T>
    void put_vector(const std::vector<T>& values) {
        put(std::uint64_t(values.size()));
        if (!values.empty()) bytes_.append(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T));
    }
    void put_string(const std::string& text) {
        put(std::uint64_t(text.size()));
        bytes_ += text;
    }
    const std::string& bytes() const { return bytes_; }

private:
    std::string bytes_;
};

// Every read is bounds-checked: a checkpoint that passes its checksum but is inconsistent is still refused.
class Reader {
public:
    Reader(const std::string& path, const char* data, std::size_t bytes) : path_(path), data_(data), left_(bytes) {}

    template <typename T>
    T get() {
        T value;
        std::memcpy(&value, take(sizeof(T)), sizeof(T));
        return value;
    }
    template <typename T>
    std::vector<T> get_vector() {
        const auto count = get<std::uint64_t>();
        if (count > left_ / sizeof(T)) malformed();
        std::vector<T> values(count);
        const char* bytes = take(count * sizeof(T));
        if (count > 0) std::memcpy(values.data(), bytes, count * sizeof(T));   // an empty vector's data() may be null
        return values;
    }
    bool at_end() const { return left_ == 0; }
    [[noreturn]] void malformed() const {
        throw InputError("ga: the checkpoint " + path_ + " is inconsistent with itself (written by another program?)");
    }

private:
    const char* take(std::size_t bytes) {
        if (bytes > left_) malformed();
        const char* at = data_;
        data_ += bytes;
        left_ -= bytes;
        return at;
    }
    const std::string& path_;
    const char* data_;
    std::size_t left_;
};

std::string payload_of(const Checkpoint& checkpoint) {
    Writer out;
    out.put(checkpoint.fingerprint);
    out.put(checkpoint.generation);
    out.put(checkpoint.shape.populations);
    out.put(checkpoint.shape.chromosomes);
    out.put(checkpoint.shape.genes);
    out.put(checkpoint.evaluations);
    out.put(checkpoint.bytes_to_backend);
    out.put(checkpoint.bytes_from_backend);
    for (const PopulationState& state : checkpoint.populations) {
        out.put(state.result.generations);
        out.put(state.result.best_cost);
        out.put_vector(state.result.best_cost_curve);
        out.put_vector(state.costs);
        out.put_vector(state.order);
    }
    out.put(std::uint64_t(checkpoint.motion_error_curves.size()));
    for (const std::vector<float>& curve : checkpoint.motion_error_curves) out.put_vector(curve);
    out.put_vector(checkpoint.genes);
    return out.bytes();
}

Checkpoint checkpoint_of(const std::string& path, const char* payload, std::size_t bytes) {
    Reader in(path, payload, bytes);
    Checkpoint checkpoint;
    checkpoint.fingerprint = in.get<std::uint64_t>();
    checkpoint.generation = in.get<std::uint32_t>();
    checkpoint.shape.populations = in.get<std::uint32_t>();
    checkpoint.shape.chromosomes = in.get<std::uint32_t>();
    checkpoint.shape.genes = in.get<std::uint32_t>();
    checkpoint.evaluations = in.get<std::uint64_t>();
    checkpoint.bytes_to_backend = in.get<std::uint64_t>();
    checkpoint.bytes_from_backend = in.get<std::uint64_t>();
    // Each population takes at least its fixed fields: a count beyond the bytes left is refused before allocating.
    if (checkpoint.shape.populations > bytes / 32) in.malformed();
    checkpoint.populations.resize(checkpoint.shape.populations);
    for (PopulationState& state : checkpoint.populations) {
        state.result.generations = in.get<std::uint32_t>();
        state.result.best_cost = in.get<float>();
        state.result.best_cost_curve = in.get_vector<float>();
        state.costs = in.get_vector<float>();
        state.order = in.get_vector<std::uint32_t>();
        if (state.costs.size() != checkpoint.shape.chromosomes || state.order.size() != checkpoint.shape.chromosomes ||
            state.result.best_cost_curve.empty()) {
            in.malformed();
        }
        for (std::uint32_t chromosome : state.order) {
            if (chromosome >= checkpoint.shape.chromosomes) in.malformed();
        }
    }
    const auto trials = in.get<std::uint64_t>();
    if (trials > bytes / 8) in.malformed();
    checkpoint.motion_error_curves.resize(trials);
    for (std::vector<float>& curve : checkpoint.motion_error_curves) curve = in.get_vector<float>();
    checkpoint.genes = in.get_vector<float>();
    if (checkpoint.genes.size() != checkpoint.shape.chromosome_count() * checkpoint.shape.genes || !in.at_end()) {
        in.malformed();
    }
    return checkpoint;
}

[[noreturn]] void cannot_write(const std::string& path, const std::string& why) {
    throw InputError("ga: cannot write the checkpoint " + path + ": " + why);
}

void write_all(int fd, const char* data, std::size_t bytes, const std::string& path) {
    while (bytes > 0) {
        const ssize_t written = ::write(fd, data, bytes);
        if (written < 0 && errno == EINTR) continue;
        if (written <= 0) cannot_write(path, std::strerror(errno));
        data += written;
        bytes -= std::size_t(written);
    }
}

}  // namespace

bool still_running(const PopulationResult& result, const Config& config) {
    return !(result.best_cost < config.acceptable_cost) && result.generations < config.max_generations;
}

std::uint64_t fingerprint(const Config& config, const motion::Reference& reference) {
    Writer out;
    out.put(config.population);
    out.put(config.keep_fraction);
    out.put(config.oversample);
    out.put(std::uint64_t(config.settings.size()));
    for (const Setting& setting : config.settings) {
        out.put(setting.pairing);
        out.put(setting.mating);
    }
    out.put(config.trials);
    out.put(config.blend_rate);
    out.put(config.mutation_rate);
    out.put(config.tournament_size);
    out.put(config.acceptable_cost);
    out.put(config.layout);
    out.put(config.cost);
    out.put(config.seed);
    out.put(config.follow_motion_error);
    out.put(config.islands.islands);
    out.put(config.islands.topology);
    out.put(config.islands.replacement);
    out.put(config.islands.period);
    out.put(config.islands.migrants);
    // A rank's checkpoint holds its own islands: it resumes on the same rank of the same job shape.
    out.put(config.exchange ? config.exchange->rank() : 0u);
    out.put(config.exchange ? config.exchange->ranks() : 1u);
    out.put(reference.frames);
    out.put(std::uint64_t(reference.channels.size()));
    for (const std::string& channel : reference.channels) out.put_string(channel);
    out.put_vector(reference.start);
    out.put_vector(reference.values);
    return fnv1a64(out.bytes().data(), out.bytes().size());
}

void write_checkpoint(const std::string& path, const Checkpoint& checkpoint) {
    const std::string payload = payload_of(checkpoint);
    Writer header;
    for (char c : kMagic) header.put(c);
    header.put(kCheckpointVersion);
    header.put(std::uint32_t(0));
    header.put(std::uint64_t(payload.size()));
    header.put(fnv1a64(payload.data(), payload.size()));

    // The process id keeps two processes writing the same checkpoint from sharing a temporary file.
    const std::string temporary = path + ".tmp" + std::to_string(::getpid());
    const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) cannot_write(path, std::strerror(errno));
    try {
        write_all(fd, header.bytes().data(), header.bytes().size(), path);
        write_all(fd, payload.data(), payload.size(), path);
        if (::fsync(fd) != 0) cannot_write(path, std::strerror(errno));
    } catch (...) {
        ::close(fd);
        ::unlink(temporary.c_str());
        throw;
    }
    if (::close(fd) != 0 || ::rename(temporary.c_str(), path.c_str()) != 0) {
        const std::string why = std::strerror(errno);
        ::unlink(temporary.c_str());
        cannot_write(path, why);
    }
    // The rename is durable once the folder's entry is on disk too.
    const std::filesystem::path folder = std::filesystem::absolute(path).parent_path();
    const int folder_fd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (folder_fd >= 0) {
        ::fsync(folder_fd);
        ::close(folder_fd);
    }
}

Checkpoint read_checkpoint(const std::string& path) {
    std::ifstream file(path, std::ios::binary);
    if (!file) throw InputError("ga: cannot read the checkpoint " + path + ": " + std::strerror(errno));
    const std::string bytes((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
    if (bytes.size() < kHeaderBytes || std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0) {
        throw InputError("ga: " + path + " is not a popengine GA checkpoint");
    }
    Reader header(path, bytes.data() + sizeof(kMagic), kHeaderBytes - sizeof(kMagic));
    const auto version = header.get<std::uint32_t>();
    header.get<std::uint32_t>();
    const auto payload_bytes = header.get<std::uint64_t>();
    const auto checksum = header.get<std::uint64_t>();
    if (version != kCheckpointVersion) {
        throw InputError("ga: the checkpoint " + path + " has format version " + std::to_string(version) +
                         "; this popengine reads version " + std::to_string(kCheckpointVersion));
    }
    if (payload_bytes != bytes.size() - kHeaderBytes) {
        throw InputError("ga: the checkpoint " + path + " is truncated or extended: its header announces " +
                         std::to_string(payload_bytes) + " payload bytes, the file holds " +
                         std::to_string(bytes.size() - kHeaderBytes));
    }
    const char* payload = bytes.data() + kHeaderBytes;
    if (fnv1a64(payload, payload_bytes) != checksum) {
        throw InputError("ga: the checkpoint " + path + " is corrupt: its checksum does not match its contents");
    }
    return checkpoint_of(path, payload, payload_bytes);
}

}  // namespace pe::ga
