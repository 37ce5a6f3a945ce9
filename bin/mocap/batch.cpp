// SPDX-License-Identifier: MIT
// The batch runner (batch.h): forked tasks, the log, resuming, shards.
#include "batch.h"

#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "mocap/base/file_io.h"
#include "mocap/base/sha256.h"
#include "mocap/skin/parallel_ranges.h"

namespace mocap::cli {
namespace {

namespace fs = std::filesystem;
using ojson = nlohmann::ordered_json;

volatile sig_atomic_t g_stop_signal = 0;
void OnStopSignal(int signal) { g_stop_signal = signal; }

fs::path InBase(const std::string& base, const std::string& path) {
  const fs::path p(path);
  return base.empty() || p.is_absolute() ? p : fs::path(base) / p;
}

// SHA-256 of a file's bytes, or "" when it cannot be read (the task then fails and says why).
std::string FileHash(const fs::path& path) {
  Diagnostics ignored;
  const std::optional<std::string> bytes = ReadFileBytes(path.string(), 64ull << 30, ignored);
  return bytes ? Sha256Hex(*bytes) : std::string();
}

std::string ArgsHash(const std::vector<std::string>& args) {
  std::string joined;
  for (const std::string& a : args) joined.append(a).push_back('\0');
  return Sha256Hex(joined);
}

// The successful lines of an earlier log by the SHA-256 of their arguments (the last one wins).
std::map<std::string, ojson> PreviousSuccesses(const std::string& log_path) {
  std::map<std::string, ojson> out;
  std::ifstream in(log_path);
  std::string line;
  while (std::getline(in, line)) {
    const ojson entry = ojson::parse(line, nullptr, false);
    if (entry.is_discarded() || !entry.is_object() || !entry.contains("args_sha256")) continue;  // a torn last line
    if (entry.value("status", -1) == 0) out[entry["args_sha256"].get<std::string>()] = entry;
  }
  return out;
}

struct Prepared {
  size_t index = 0;
  const BatchTask* task = nullptr;
  std::string args_hash;
  std::vector<std::string> input_hashes;
  bool skip = false;
};

bool MatchesEarlierRun(const Prepared& p, const std::map<std::string, ojson>& previous, const std::string& base) {
  const auto it = previous.find(p.args_hash);
  if (it == previous.end()) return false;
  const ojson& inputs = it->second["inputs"];
  if (!inputs.is_array() || inputs.size() != p.input_hashes.size()) return false;
  for (size_t i = 0; i < inputs.size(); ++i) {
    if (p.input_hashes[i].empty() || inputs[i].value("sha256", "") != p.input_hashes[i]) return false;
  }
  std::error_code ec;
  for (const std::string& out : p.task->outputs) {
    if (!fs::is_regular_file(InBase(base, out), ec)) return false;
  }
  return true;
}

// A file of the child's stdout or stderr, read back by the parent when the child is done.
int CaptureFile(const char* name) { return static_cast<int>(::memfd_create(name, MFD_CLOEXEC)); }

std::string ReadCaptured(int fd) {
  std::string text;
  if (fd < 0 || ::lseek(fd, 0, SEEK_SET) < 0) return text;
  char buffer[65536];
  for (ssize_t n; (n = ::read(fd, buffer, sizeof buffer)) > 0;) text.append(buffer, static_cast<size_t>(n));
  return text;
}

struct Running {
  Prepared prepared;
  int out_fd = -1, err_fd = -1;
  int slot = -1;  // its CPU's index in CpuSlots, or -1 (not pinned)
  std::chrono::steady_clock::time_point start;
};

// The CPUs this process may run on (its affinity mask: a farm's cpuset, taskset), one per slot.
// A batch of at most that many tasks at once pins each running task to a CPU of its own:
// measured on a 2-core VM, two short conversions forked side by side and left to the scheduler
// shared one CPU much of their lives (1.04 CPUs busy, 1.27x the throughput of one); pinned, they
// ran at 1.76x. Empty when the mask cannot be read.
std::vector<int> CpuSlots() {
  std::vector<int> cpus;
  cpu_set_t set;
  CPU_ZERO(&set);
  if (::sched_getaffinity(0, sizeof set, &set) != 0) return cpus;
  for (int c = 0; c < CPU_SETSIZE; ++c) {
    if (CPU_ISSET(c, &set)) cpus.push_back(c);
  }
  return cpus;
}

// In the child: runs on `cpu` only (best effort: a refusal leaves it unpinned).
void PinToCpu(int cpu) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  (void)::sched_setaffinity(0, sizeof set, &set);
}

// In the child: the task's folder and captured streams, then the CLI itself. Never returns.
[[noreturn]] void RunChild(const BatchTask& task, const std::string& base, int out_fd, int err_fd) {
  ::signal(SIGINT, SIG_DFL);
  ::signal(SIGTERM, SIG_DFL);
  if (::dup2(out_fd, STDOUT_FILENO) < 0 || ::dup2(err_fd, STDERR_FILENO) < 0) ::_exit(kExitIo);
  if (!base.empty() && ::chdir(base.c_str()) != 0) {
    std::fprintf(stderr, "mocap batch: error: cannot enter %s: %s\n", base.c_str(), std::strerror(errno));
    std::fflush(stderr);
    ::_exit(kExitIo);
  }
  std::vector<std::string> args = {"mocap"};
  args.insert(args.end(), task.args.begin(), task.args.end());
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const int code = RunMocap(static_cast<int>(args.size()), argv.data());
  std::fflush(nullptr);
  ::_exit(code);
}

ojson LogLine(const Prepared& p, int status, double seconds, bool skipped, const std::string& out, const std::string& err) {
  ojson line;
  line["task"] = p.index;
  line["args"] = p.task->args;
  ojson inputs = ojson::array();
  for (size_t i = 0; i < p.task->inputs.size(); ++i) {
    inputs.push_back({{"path", p.task->inputs[i]}, {"sha256", p.input_hashes[i]}});
  }
  line["inputs"] = inputs;
  line["outputs"] = p.task->outputs;
  line["args_sha256"] = p.args_hash;
  line["status"] = status;
  line["skipped"] = skipped;
  line["time_s"] = seconds;
  std::vector<std::string> diagnostics;
  std::istringstream lines(err);
  for (std::string l; std::getline(lines, l);) {
    if (!l.empty()) diagnostics.push_back(l);
  }
  line["diagnostics"] = diagnostics;
  line["stdout"] = out;
  return line;
}

// The log, appended one complete line at a time and flushed to the disk after each.
class BatchLog {
 public:
  explicit BatchLog(const std::string& path) {
    if (!path.empty()) fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  }
  ~BatchLog() {
    if (fd_ >= 0) ::close(fd_);
  }
  bool failed_to_open(const std::string& path) const { return !path.empty() && fd_ < 0; }
  void Append(const ojson& line) {
    if (fd_ < 0) return;
    const std::string text = line.dump(-1, ' ', false, ojson::error_handler_t::replace) + "\n";
    for (size_t done = 0; done < text.size();) {
      const ssize_t n = ::write(fd_, text.data() + done, text.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) return;
      done += static_cast<size_t>(n);
    }
    ::fdatasync(fd_);
  }

 private:
  int fd_ = -1;
};

int StatusOf(int wait_status) {
  if (WIFEXITED(wait_status)) return WEXITSTATUS(wait_status);
  if (WIFSIGNALED(wait_status)) return 128 + WTERMSIG(wait_status);
  return kExitIo;
}

}  // namespace

bool ParseShard(const std::string& text, int& shard, int& count, std::string& error) {
  const size_t slash = text.find('/');
  char* end = nullptr;
  const long i = slash == std::string::npos ? -1 : std::strtol(text.c_str(), &end, 10);
  const bool i_ok = slash != std::string::npos && end == text.c_str() + slash;
  const long n = i_ok ? std::strtol(text.c_str() + slash + 1, &end, 10) : 0;
  if (!i_ok || *end != '\0' || slash + 1 == text.size() || n < 1 || n > 1'000'000 || i < 0 || i >= n) {
    error = "--shard '" + text + "' is not I/N with 0 <= I < N";
    return false;
  }
  shard = static_cast<int>(i);
  count = static_cast<int>(n);
  return true;
}

int RunBatch(const std::vector<BatchTask>& tasks, const BatchOptions& options) {
  const auto started = std::chrono::steady_clock::now();
  const std::map<std::string, ojson> previous =
      options.log_path.empty() ? std::map<std::string, ojson>() : PreviousSuccesses(options.log_path);
  std::vector<Prepared> work;
  for (size_t k = 0; k < tasks.size(); ++k) {
    if (static_cast<int>(k % static_cast<size_t>(options.shard_count)) != options.shard) continue;
    Prepared p;
    p.index = k;
    p.task = &tasks[k];
    p.args_hash = ArgsHash(tasks[k].args);
    for (const std::string& in : tasks[k].inputs) p.input_hashes.push_back(FileHash(InBase(options.base_dir, in)));
    p.skip = MatchesEarlierRun(p, previous, options.base_dir);
    work.push_back(std::move(p));
  }
  if (options.dry_run) {
    for (const Prepared& p : work) {
      std::string line = std::string(p.skip ? "skip" : "run ") + " " + std::to_string(p.index) + ": mocap";
      for (const std::string& a : p.task->args) line += " " + a;
      std::printf("%s\n", line.c_str());
    }
    return kExitOk;
  }
  BatchLog log(options.log_path);
  if (log.failed_to_open(options.log_path)) {
    std::fprintf(stderr, "mocap %s: error: cannot open the log %s: %s\n", options.label.c_str(),
                 options.log_path.c_str(), std::strerror(errno));
    return kExitIo;
  }
  std::fflush(nullptr);  // nothing buffered is written twice by the children

  struct sigaction stop = {}, old_int = {}, old_term = {};
  stop.sa_handler = OnStopSignal;  // no SA_RESTART: waitpid returns on the signal
  sigemptyset(&stop.sa_mask);
  g_stop_signal = 0;
  ::sigaction(SIGINT, &stop, &old_int);
  ::sigaction(SIGTERM, &stop, &old_term);

  const int jobs = options.jobs > 0 ? options.jobs : skin::ResolveThreadCount(0);
  int worst = kExitOk;
  size_t next = 0, ran = 0, failed = 0, skipped = 0;
  std::map<pid_t, Running> running;
  ProgressBar progress(options.label, static_cast<int64_t>(work.size()), 2);
  const std::vector<int> cpus = CpuSlots();
  std::vector<uint8_t> slot_busy(jobs <= static_cast<int>(cpus.size()) ? cpus.size() : 0, 0);
  const auto Finish = [&](Running& r, int status) {
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - r.start).count();
    log.Append(LogLine(r.prepared, status, seconds, false, ReadCaptured(r.out_fd), ReadCaptured(r.err_fd)));
    if (r.out_fd >= 0) ::close(r.out_fd);
    if (r.err_fd >= 0) ::close(r.err_fd);
    if (r.slot >= 0) slot_busy[static_cast<size_t>(r.slot)] = 0;
    worst = std::max(worst, status);
    ++ran;
    if (status != kExitOk) ++failed;
    progress.Update(static_cast<int64_t>(ran + skipped));
  };
  while ((next < work.size() || !running.empty()) && g_stop_signal == 0) {
    while (next < work.size() && static_cast<int>(running.size()) < jobs && g_stop_signal == 0) {
      Prepared& p = work[next++];
      if (p.skip) {
        log.Append(LogLine(p, kExitOk, 0.0, true, {}, {}));
        ++skipped;
        progress.Update(static_cast<int64_t>(ran + skipped));
        continue;
      }
      // The folders of the outputs, as a farm's job expects (the task writes into them).
      for (const std::string& out : p.task->outputs) {
        std::error_code ec;
        fs::create_directories(InBase(options.base_dir, out).parent_path(), ec);
      }
      Running r;
      r.prepared = p;
      r.out_fd = CaptureFile("mocap-batch-out");
      r.err_fd = CaptureFile("mocap-batch-err");
      r.start = std::chrono::steady_clock::now();
      const auto free_slot = std::find(slot_busy.begin(), slot_busy.end(), 0);
      if (free_slot != slot_busy.end()) {
        r.slot = static_cast<int>(free_slot - slot_busy.begin());
        *free_slot = 1;
      }
      const pid_t pid = (r.out_fd >= 0 && r.err_fd >= 0) ? ::fork() : -1;
      if (pid == 0) {
        if (r.slot >= 0) PinToCpu(cpus[static_cast<size_t>(r.slot)]);
        RunChild(*p.task, options.base_dir, r.out_fd, r.err_fd);
      }
      if (pid < 0) {
        const std::string why = std::string("mocap batch: error: cannot start the task: ") + std::strerror(errno) + "\n";
        if (r.err_fd >= 0) (void)!::write(r.err_fd, why.data(), why.size());
        Finish(r, kExitIo);
        continue;
      }
      running.emplace(pid, std::move(r));
    }
    if (running.empty()) continue;
    int wait_status = 0;
    const pid_t pid = ::waitpid(-1, &wait_status, 0);
    if (pid < 0) continue;  // EINTR: a stop signal, handled below
    if (auto it = running.find(pid); it != running.end()) {
      Finish(it->second, StatusOf(wait_status));
      running.erase(it);
    }
  }
  const int stop_signal = g_stop_signal;
  if (stop_signal != 0) {
    // Stopped: the running tasks get the same signal (each removes its temporaries) and are
    // logged with their status; the tasks not started are not logged and run on a restart.
    for (const auto& [pid, r] : running) ::kill(pid, stop_signal);
    for (auto& [pid, r] : running) {
      int wait_status = 0;
      while (::waitpid(pid, &wait_status, 0) < 0 && errno == EINTR) {
      }
      Finish(r, StatusOf(wait_status));
    }
    running.clear();
  }
  ::sigaction(SIGINT, &old_int, nullptr);
  ::sigaction(SIGTERM, &old_term, nullptr);
  progress.Finish();

  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  if (!QuietOutput() || worst != kExitOk) {
    std::fprintf(stderr, "mocap %s: %zu tasks: %zu ran (%zu failed), %zu skipped, %zu not started; worst status %d; %.3f s\n",
                 options.label.c_str(), work.size(), ran, failed, skipped, work.size() - next, worst, seconds);
  }
  if (stop_signal != 0) return 128 + stop_signal;
  return worst;
}

}  // namespace mocap::cli
