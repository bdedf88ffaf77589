// The live multi-process SIL as the tests drive it: the world
// (`rigidlift-sim --serve`), one `rigidlift-fw --hal host` per vehicle (the
// allocation-trap build, so every flight also checks the real-time thread
// allocates nothing) and the ground station (`rigidlift-gcs --scenario`), all
// real processes talking real UDP on loopback. Every process is killed when
// the LiveTeam goes out of scope, whatever the test did. Every rigidlift-fw
// and rigidlift-gcs gets --key-file DIR/team.key, a throw-away team key the
// LiveTeam writes with rigidlift-keygen (as scripts/sil --live does).
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

extern char** environ;

namespace rigidlift::test {

inline std::string source(const std::string& relative) {
    return std::string(RIGIDLIFT_SOURCE_DIR) + "/" + relative;
}
inline std::string binary(const std::string& name) {
    return std::string(RIGIDLIFT_BIN_DIR) + "/" + name;
}

inline std::string slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

inline long long monotonicNs() {
    timespec ts{};
    ::clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<long long>(ts.tv_sec) * 1'000'000'000LL + ts.tv_nsec;
}

inline void sleepSeconds(double s) {
    timespec ts{static_cast<time_t>(s),
                static_cast<long>((s - static_cast<double>(static_cast<time_t>(s))) * 1e9)};
    ::nanosleep(&ts, nullptr);
}

// Runs `rigidlift-keygen path` (a new team key file, mode 0600); false on failure.
inline bool makeKeyFile(const std::string& path) {
    return std::system(
               ("'" + binary("rigidlift-keygen") + "' '" + path + "' >/dev/null").c_str()) == 0;
}

// A throw-away team key for the process tests that start a lone rigidlift-fw
// or rigidlift-gcs: made once per test program, removed at its exit. Plain
// arrays: a function-local static std::string would be heap that CppUTest's
// leak check counts against the first test that made it.
inline std::string sharedKeyFile() {
    struct KeyDir {
        char dir[40] = "/tmp/rigidlift-test-key-XXXXXX";
        char key[64] = "/nonexistent/rigidlift-keygen-failed";
        KeyDir() {
            if (::mkdtemp(dir) == nullptr) return;
            char path[64];
            std::snprintf(path, sizeof path, "%s/team.key", dir);
            if (makeKeyFile(path)) std::snprintf(key, sizeof key, "%s", path);
        }
        ~KeyDir() {
            ::unlink(key);
            ::rmdir(dir);
        }
    };
    static const KeyDir k;
    return k.key;
}

// A CSV file by column name. `complete` is false when the last line has no
// newline (a write cut short); that line is then left out.
struct Csv {
    std::vector<std::string> names;
    std::vector<std::vector<std::string>> rows;
    bool complete = true;
    int bad_rows = 0;  // rows whose cell count differs from the header's

    int col(const std::string& name) const {
        for (std::size_t k = 0; k < names.size(); ++k)
            if (names[k] == name) return static_cast<int>(k);
        return -1;
    }
    double num(std::size_t row, const std::string& name) const {
        return std::strtod(rows[row][static_cast<std::size_t>(col(name))].c_str(), nullptr);
    }
    const std::string& text(std::size_t row, const std::string& name) const {
        return rows[row][static_cast<std::size_t>(col(name))];
    }
};

inline std::vector<std::string> splitCells(const std::string& line) {
    std::vector<std::string> cells;
    std::istringstream in(line);
    std::string cell;
    while (std::getline(in, cell, ',')) cells.push_back(cell);
    return cells;
}

inline Csv readCsv(const std::string& path) {
    const std::string text = slurp(path);
    Csv csv;
    std::size_t at = 0;
    bool header = true;
    while (at < text.size()) {
        const std::size_t end = text.find('\n', at);
        if (end == std::string::npos) {
            csv.complete = false;
            break;
        }
        const std::vector<std::string> cells = splitCells(text.substr(at, end - at));
        at = end + 1;
        if (header) {
            csv.names = cells;
            header = false;
        } else if (cells.size() != csv.names.size()) {
            ++csv.bad_rows;
        } else {
            csv.rows.push_back(cells);
        }
    }
    return csv;
}

class Process {
  public:
    Process() = default;
    Process(const std::vector<std::string>& args, const std::string& log_path) {
        std::vector<char*> argv;
        for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
        argv.push_back(nullptr);
        posix_spawn_file_actions_t actions;
        posix_spawn_file_actions_init(&actions);
        posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
        posix_spawn_file_actions_addopen(&actions, 1, log_path.c_str(),
                                         O_WRONLY | O_CREAT | O_TRUNC, 0644);
        posix_spawn_file_actions_adddup2(&actions, 1, 2);
        if (posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ) != 0) pid_ = -1;
        posix_spawn_file_actions_destroy(&actions);
        log_ = log_path;
    }
    Process(Process&& o) noexcept : pid_(o.pid_), status_(o.status_), log_(o.log_) { o.pid_ = -1; }
    Process& operator=(Process&& o) noexcept {
        std::swap(pid_, o.pid_);
        status_ = o.status_;
        log_ = o.log_;
        return *this;
    }
    ~Process() {
        if (running()) {
            ::kill(pid_, SIGKILL);
            ::waitpid(pid_, nullptr, 0);
        }
    }

    bool started() const { return pid_ > 0 || status_ != kNotExited; }
    bool running() {
        poll();
        return pid_ > 0;
    }
    void signal(int sig) {
        if (pid_ > 0) ::kill(pid_, sig);
    }
    // Waits up to `seconds`; the exit status (128 + signal when killed), or -1 still running.
    int wait(double seconds) {
        const long long until = monotonicNs() + static_cast<long long>(seconds * 1e9);
        while (running() && monotonicNs() < until) sleepSeconds(0.01);
        return pid_ > 0 ? -1 : status_;
    }
    int status() const { return status_; }
    std::string output() const { return slurp(log_); }
    int pid() const { return pid_; }

  private:
    static constexpr int kNotExited = -1000;
    void poll() {
        if (pid_ <= 0) return;
        int raw = 0;
        if (::waitpid(pid_, &raw, WNOHANG) == pid_) {
            status_ = WIFEXITED(raw) ? WEXITSTATUS(raw) : 128 + WTERMSIG(raw);
            pid_ = -1;
        }
    }
    pid_t pid_ = -1;
    int status_ = kNotExited;
    std::string log_;
};

// One live flight of `board` (vehicle ids `ids`, leader first) in `dir`.
class LiveTeam {
  public:
    LiveTeam(const std::string& board, const std::string& scenario, const std::vector<int>& ids,
             int port, const std::string& dir)
        : board_(board), scenario_(scenario), ids_(ids), port_(port), dir_(dir) {
        std::system(("rm -rf " + dir + " && mkdir -p " + dir).c_str());
        makeKeyFile(keyFile());
    }

    // This run's throw-away team key (every process's --key-file).
    std::string keyFile() const { return dir_ + "/team.key"; }

    std::string world() const { return "127.0.0.1:" + std::to_string(port_); }
    std::string vehicleDir(int id) const { return dir_ + "/vehicle-" + std::to_string(id); }

    void startWorld() {
        world_ = Process({binary("rigidlift-sim"), "--serve", "--board", board_, "--scenario",
                          scenario_, "--port", std::to_string(port_), "--out", dir_},
                         dir_ + "/world.out");
    }
    // More options for vehicle `id`'s rigidlift-fw (e.g. --status-file), before startVehicles.
    void addVehicleArgs(int id, const std::vector<std::string>& args) {
        auto& extra = extra_args_[id];
        extra.insert(extra.end(), args.begin(), args.end());
    }
    // Vehicle k's process started again with the same options, as systemd's
    // Restart=on-failure would, but logging to `log_dir` (its first run's logs
    // stay) and writing its output to DIR/vehicle-ID-restart.out.
    void restartVehicle(std::size_t k, const std::string& log_dir) {
        std::vector<std::string> args = vehicle_args_[k];
        for (std::size_t a = 0; a + 1 < args.size(); ++a)
            if (args[a] == "--log") args[a + 1] = log_dir;
        vehicles_[k] = Process(args, dir_ + "/vehicle-" + std::to_string(ids_[k]) + "-restart.out");
    }
    // `leader_console`: the leader (ids' first) gets --console pty, as scripts/sil --live does.
    void startVehicles(bool leader_console = false) {
        for (int id : ids_) {
            std::vector<std::string> args{binary("rigidlift-fw-alloctrap"),
                                          "--board",
                                          board_,
                                          "--vehicle",
                                          std::to_string(id),
                                          "--hal",
                                          "host",
                                          "--world",
                                          world(),
                                          "--key-file",
                                          keyFile(),
                                          "--log",
                                          vehicleDir(id)};
            if (leader_console && id == ids_[0]) {
                args.push_back("--console");
                args.push_back("pty");
            }
            const auto extra = extra_args_.find(id);
            if (extra != extra_args_.end())
                args.insert(args.end(), extra->second.begin(), extra->second.end());
            vehicle_args_.push_back(args);
            vehicles_.emplace_back(args, dir_ + "/vehicle-" + std::to_string(id) + ".out");
        }
    }
    // The leader's console pseudo-terminal, from its "console: PATH" line.
    std::string leaderConsole(double seconds = 10.0) {
        const long long end = monotonicNs() + static_cast<long long>(seconds * 1e9);
        while (monotonicNs() < end) {
            const std::string text = vehicles_[0].output();
            const std::size_t at = text.find("console: ");
            const std::size_t eol = at == std::string::npos ? at : text.find('\n', at);
            if (eol != std::string::npos) return text.substr(at + 9, eol - at - 9);
            sleepSeconds(0.02);
        }
        return "";
    }
    void startGroundStation() {
        gcs_ = Process({binary("rigidlift-gcs"), "--board", board_, "--scenario", scenario_,
                        "--world", world(), "--key-file", keyFile(), "--mocap", "world"},
                       dir_ + "/gcs.out");
        gcs_started_ns_ = monotonicNs();
    }
    void startAll(bool leader_console = false) {
        startWorld();
        startVehicles(leader_console);
        sleepSeconds(0.5);  // let every process bind its sockets before the clock starts
        startGroundStation();
    }

    Process& worldProcess() { return world_; }
    Process& vehicle(std::size_t k) { return vehicles_[k]; }
    Process& groundStation() { return gcs_; }
    long long groundStationStartedNs() const { return gcs_started_ns_; }

    // SIGTERM to every process still running, then wait for each.
    void stopAll(double seconds = 15.0) {
        gcs_.signal(SIGTERM);
        for (Process& v : vehicles_) v.signal(SIGTERM);
        gcs_.wait(seconds);
        for (Process& v : vehicles_) v.wait(seconds);
        world_.signal(SIGTERM);
        world_.wait(seconds);
    }

  private:
    std::string board_, scenario_;
    std::vector<int> ids_;
    int port_;
    std::string dir_;
    Process world_;
    std::vector<Process> vehicles_;
    std::map<int, std::vector<std::string>> extra_args_;
    std::vector<std::vector<std::string>> vehicle_args_;
    Process gcs_;
    long long gcs_started_ns_ = 0;
};

}  // namespace rigidlift::test
