// Running a sweep (issue 5). -j 1 evaluates the points in this process, in order. -j N > 1
// forks N worker processes, not threads: about 90 % of a point's synthesis is the Ipopt
// analytic-center solve, which src/lmi_ipopt.cpp serialises with a process-wide mutex because
// Ipopt 3.11's MUMPS is not reentrant, so threads would scale by ~1.05x; processes each have
// their own MUMPS and their own lock. Worker w of N evaluates the shard's points j ≡ w (mod N)
// in order and sends each serialized results.jsonl row through its pipe; the parent reads the
// rows in point order from the pipe that holds the next one, so the bytes do not depend on -j
// and memory stays flat in the number of points (a worker runs ahead of the writer by at most
// what its pipe holds, then blocks). Only the parent writes outputs; workers leave by _exit().
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <exception>
#include <map>
#include <stdexcept>
#include <thread>

#include "boostdesign/design.hpp"
#include "boostdesign/pipeline.hpp"
#include "boostdesign/validation.hpp"
#include "interrupt.hpp"
#include "io.hpp"
#include "solver_module.hpp"
#include "sweep_detail.hpp"

namespace boostdesign {

using json = nlohmann::json;
using ojson = nlohmann::ordered_json;

namespace {

// The val_* columns (docs/sweeps.md): worst |value| per quantity over every run and segment,
// and the worst |value| / limit over all checks (≤ 1 when every check is inside its limit).
void validation_cells(const ValidationResult& v, ojson& row) {
  std::uint64_t failed = 0;
  double worst_ratio = 0.0;
  std::map<std::string, double> worst;
  for (const ValidationCheck& c : v.checks) {
    failed += c.pass ? 0 : 1;
    if (c.quantity == "status") continue;  // a run that stopped: no figure, counted as failed
    const double magnitude = std::fabs(c.value);
    if (c.limit > 0.0) worst_ratio = std::max(worst_ratio, magnitude / c.limit);
    double& w = worst[c.quantity];
    w = std::max(w, magnitude);
  }
  row["val_checks"] = v.checks.size();
  row["val_failed_checks"] = failed;
  row["val_worst_ratio"] = worst_ratio;
  for (const char* q : {"vo_error", "fs_error", "p1_hat_error", "p2_hat_error"}) {
    const auto it = worst.find(q);
    if (it != worst.end()) row[std::string("val_") + q] = it->second;
  }
  if (const auto it = worst.find("settled"); it != worst.end()) row["val_settling_time"] = it->second;
  row["val_simulated_s"] = v.simulated_s;
}

// One result row, every column present (null where a value does not exist), in column order.
ojson point_row(const SweepSpec& spec, const std::vector<std::string>& columns, std::uint64_t id,
                bool validate) {
  ojson row;
  for (const std::string& c : columns) row[c] = nullptr;
  const SweepPoint pt = sweep_point(spec, id);
  row["point"] = id;
  for (std::size_t i = 0; i < spec.grid.size(); ++i) row[spec.grid[i].key] = ojson(pt.grid_values[i]);
  if (spec.monte_carlo.samples > 0) {
    row["sample"] = pt.sample;
    for (std::size_t i = 0; i < spec.monte_carlo.params.size(); ++i)
      row[spec.monte_carlo.params[i].key] = pt.mc_values[i];
  }
  std::string status = "error", reason;
  bool feasible = false, validated = false;
  try {
    const Config cfg = parse_config(point_config(spec, pt));
    PipelineOptions o;
    o.validate = validate;
    o.validation.time_scale = spec.validation.time_scale;
    o.validation.noise = spec.validation.noise;
    o.write_artifacts = false;
    const PipelineResult r = run_pipeline(cfg, o);
    if (r.status == RunStatus::Interrupted) throw Interrupted(r.signal);
    status = to_string(r.status);
    reason = r.status == RunStatus::Done ? std::string() : r.message;
    if (r.designed) {
      const Design& d = r.design.design;
      row["alpha_max"] = d.alpha_bound.alpha_max_per_s;
      const Eigen::Index kappa_rows = std::min<Eigen::Index>(d.kappa.rows(), spec.kappa_rows);
      for (Eigen::Index i = 0; i < kappa_rows; ++i)
        for (Eigen::Index k = 0; k < d.kappa.cols() && k < 2; ++k)
          row["kappa_" + std::to_string(i + 1) + "_" + std::to_string(k + 1)] = d.kappa(i, k);
      if (r.design.status == DesignStatus::Done) {
        const Certificate& cert = d.lmi.certificate;
        row["min_eig_P"] = cert.min_eig_P;
        if (!cert.max_eig_lmi.empty())
          row["max_eig_lmi"] = *std::max_element(cert.max_eig_lmi.begin(), cert.max_eig_lmi.end());
        row["h_nominal"] = d.h_nominal;
        feasible = cert.valid;
      }
    }
    if (r.validation) {
      validation_cells(*r.validation, row);
      validated = true;
    }
  } catch (const ConfigError& e) {
    status = to_string(RunStatus::InvalidConfig);
    reason = e.what();
  }
  row["status"] = status;
  row["feasible"] = feasible;
  row["validated"] = validated;
  row["pass"] = status == to_string(RunStatus::Done);
  row["reason"] = reason;
  return row;
}

// The results.jsonl line of one point.
std::string point_line(const SweepSpec& spec, const std::vector<std::string>& columns, std::uint64_t id,
                       bool validate) {
  std::string line =
      point_row(spec, columns, id, validate).dump(-1, ' ', false, ojson::error_handler_t::replace);
  line += '\n';
  return line;
}

// A worker's frame on its pipe: a header {point id, payload bytes} (native byte order: both
// ends are this process image) followed by the row. kWorkerError as the id carries the message
// of an exception that escaped point_row instead.
struct FrameHeader {
  std::uint64_t id;
  std::uint64_t size;
};
constexpr std::uint64_t kWorkerError = ~std::uint64_t{0};

bool write_all(int fd, const char* data, std::size_t size) {
  while (size > 0) {
    const ssize_t n = ::write(fd, data, size);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    data += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}

bool send_frame(int fd, std::uint64_t id, const std::string& payload) {
  const FrameHeader h{id, payload.size()};
  return write_all(fd, reinterpret_cast<const char*>(&h), sizeof h) &&
         write_all(fd, payload.data(), payload.size());
}

// The body of worker `w` of `n` after fork(): evaluates local points j ≡ w (mod n) and leaves
// by _exit() (no atexit handlers, no stdio flush, no destructors of the parent's objects, so
// the staged output files are never touched). Status 0 after the last row, 1 when an
// exception escaped, 2 when the pipe broke.
[[noreturn]] void worker_main(int fd, const SweepSpec& spec, const std::vector<std::string>& columns,
                              std::uint64_t first, std::uint64_t stride, std::uint64_t local, unsigned w,
                              unsigned n, bool validate) {
  int status = 0;
  try {
    for (std::uint64_t j = w; j < local && status == 0; j += n) {
      if (interrupt_signal() != 0) throw Interrupted(interrupt_signal());
      const std::uint64_t id = first + j * stride;
      if (!send_frame(fd, id, point_line(spec, columns, id, validate))) status = 2;
    }
  } catch (const Interrupted&) {
    status = 3;  // the parent saw the signal too (same process group) or will see the pipe close
  } catch (const std::exception& e) {
    status = send_frame(fd, kWorkerError, e.what()) ? 1 : 2;
  } catch (...) {
    status = send_frame(fd, kWorkerError, "unknown exception") ? 1 : 2;
  }
  ::close(fd);
  ::_exit(status);
}

struct Worker {
  pid_t pid = -1;
  int fd = -1;          // read end of the worker's pipe
  std::string buffer;   // bytes read and not yet consumed, from `offset` on
  std::size_t offset = 0;
};

// The forked workers. The destructor (every exit path that did not reap them) kills the workers
// still running, by pid, and reaps them, so no error leaves a process behind.
struct Workers {
  std::vector<Worker> list;
  Workers() = default;
  Workers(const Workers&) = delete;
  Workers& operator=(const Workers&) = delete;
  ~Workers() {
    for (Worker& w : list) {
      if (w.fd >= 0) ::close(w.fd);
      if (w.pid > 0) {
        ::kill(w.pid, SIGKILL);
        while (::waitpid(w.pid, nullptr, 0) < 0 && errno == EINTR) {
        }
      }
    }
  }
};

std::string worker_name(const Worker& w, std::size_t index, std::size_t count) {
  return "sweep worker " + std::to_string(index + 1) + " of " + std::to_string(count) + " (pid " +
         std::to_string(w.pid) + ")";
}

// Reaps the worker; empty when it exited with status 0, else what happened to it.
std::string reap(Worker& w) {
  int status = 0;
  pid_t r;
  while ((r = ::waitpid(w.pid, &status, 0)) < 0 && errno == EINTR) {
  }
  w.pid = -1;
  if (r < 0) return std::string("could not be waited for: ") + std::strerror(errno);
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return "";
  if (WIFSIGNALED(status))
    return "was killed by signal " + std::to_string(WTERMSIG(status)) + " (" + strsignal(WTERMSIG(status)) + ")";
  return "exited with status " + std::to_string(WEXITSTATUS(status));
}

std::runtime_error system_error(const std::string& what) {
  return std::runtime_error("sweep: " + what + ": " + std::strerror(errno));
}

}  // namespace

SweepOutcome run_sweep(const SweepSpec& spec, const SweepOptions& options, const ProgressSink& progress) {
  if (options.shard_count < 1 || options.shard_index < 1 || options.shard_index > options.shard_count)
    throw std::invalid_argument("shard " + std::to_string(options.shard_index) + "/" +
                                std::to_string(options.shard_count) + ": need 1 \u2264 K \u2264 N");
  const std::uint64_t total_points = point_count(spec);
  const std::uint64_t first = options.shard_index - 1, stride = options.shard_count;
  const std::uint64_t local = first < total_points ? (total_points - first + stride - 1) / stride : 0;
  const std::vector<std::string> columns = result_columns(spec);

  make_directories(options.out_dir);
  sweep_detail::StagedFile jsonl(sweep_detail::output_path(options.out_dir, sweep_detail::kResultsJsonl));

  unsigned threads = options.threads != 0 ? options.threads : std::max(1u, std::thread::hardware_concurrency());
  threads = static_cast<unsigned>(std::min<std::uint64_t>(threads, std::max<std::uint64_t>(local, 1)));

  const auto t0 = std::chrono::steady_clock::now();
  auto report = [&](std::uint64_t done) {
    if (!progress) return;
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    SweepProgress p;
    p.done = done;
    p.total = local;
    p.rate_per_s = elapsed > 0.0 ? static_cast<double>(done) / elapsed : 0.0;
    p.eta_s = p.rate_per_s > 0.0 ? static_cast<double>(local - done) / p.rate_per_s : (done == local ? 0.0 : -1.0);
    progress(p);
  };
  // Progress while rows are written: at most every 0.2 s, never for the final count (the
  // closing report(local) gives it).
  std::uint64_t reported = 0;
  auto last = t0;
  auto tick = [&](std::uint64_t written) {
    const auto now = std::chrono::steady_clock::now();
    if (written == reported || written == local || now - last < std::chrono::milliseconds(200)) return;
    reported = written;
    last = now;
    report(written);
  };

  if (threads == 1) {
    report(0);
    for (std::uint64_t j = 0; j < local; ++j) {
      throw_if_interrupted();
      jsonl.write(point_line(spec, columns, first + j * stride, options.validate));
      tick(j + 1);
    }
  } else {
    // Every set-up above is done: the workers inherit the spec and columns and share nothing
    // else with this process. Each pipe's write end lives only in its worker, so end of file
    // on a pipe means that worker has gone.
    // The solver module too (solver_module.hpp): loaded once here, inherited by every worker.
    load_solver_module();
    Workers workers;
    for (unsigned w = 0; w < threads; ++w) {
      int fds[2];
      if (::pipe(fds) != 0) throw system_error("pipe");
      const pid_t pid = ::fork();
      if (pid < 0) {
        ::close(fds[0]);
        ::close(fds[1]);
        throw system_error("fork");
      }
      if (pid == 0) {
        ::close(fds[0]);
        for (const Worker& other : workers.list) ::close(other.fd);
        worker_main(fds[1], spec, columns, first, stride, local, w, threads, options.validate);
      }
      ::close(fds[1]);
      Worker worker;
      worker.pid = pid;
      worker.fd = fds[0];
      workers.list.push_back(std::move(worker));
    }
    report(0);
    for (std::uint64_t j = 0; j < local; ++j) {
      const std::size_t index = j % threads;
      Worker& w = workers.list[index];
      FrameHeader h{};
      // Reads until the worker's next frame is complete, reporting progress meanwhile.
      while (true) {
        const std::size_t have = w.buffer.size() - w.offset;
        if (have >= sizeof h) {
          std::memcpy(&h, w.buffer.data() + w.offset, sizeof h);
          if (h.id == kWorkerError || have - sizeof h >= h.size) break;
        }
        throw_if_interrupted();  // the Workers destructor then kills and reaps the workers
        pollfd p{w.fd, POLLIN, 0};
        const int r = ::poll(&p, 1, 200);
        if (r < 0 && errno != EINTR) throw system_error("poll");
        if (r > 0) {
          char chunk[1 << 16];
          const ssize_t n = ::read(w.fd, chunk, sizeof chunk);
          if (n < 0 && errno != EINTR) throw system_error("read");
          if (n == 0) {
            throw_if_interrupted();
            const std::string name = worker_name(w, index, threads);
            const std::string why = reap(w);
            throw std::runtime_error(name + " " + (why.empty() ? "exited" : why) + " before sending point " +
                                     std::to_string(first + j * stride));
          }
          if (n > 0) {
            if (w.offset > 0 && w.offset >= w.buffer.size() / 2) {
              w.buffer.erase(0, w.offset);
              w.offset = 0;
            }
            w.buffer.append(chunk, static_cast<std::size_t>(n));
          }
        }
        tick(j);
      }
      if (h.id == kWorkerError) {
        throw_if_interrupted();
        // The message may still be arriving: the worker exits right after it, so read to the end.
        std::string message = w.buffer.substr(w.offset + sizeof h);
        char chunk[1 << 12];
        for (ssize_t n; (n = ::read(w.fd, chunk, sizeof chunk)) != 0;) {
          if (n < 0 && errno == EINTR) continue;
          if (n < 0) break;
          message.append(chunk, static_cast<std::size_t>(n));
        }
        throw std::runtime_error(worker_name(w, index, threads) + " failed at point " +
                                 std::to_string(first + j * stride) + ": " + message.substr(0, h.size));
      }
      if (h.id != first + j * stride)
        throw std::runtime_error(worker_name(w, index, threads) + " sent point " + std::to_string(h.id) +
                                 " where point " + std::to_string(first + j * stride) + " was due");
      jsonl.write(std::string_view(w.buffer).substr(w.offset + sizeof h, h.size));
      w.offset += sizeof h + h.size;
      tick(j + 1);
    }
    for (std::size_t index = 0; index < workers.list.size(); ++index) {
      Worker& w = workers.list[index];
      ::close(w.fd);
      w.fd = -1;
      const std::string name = worker_name(w, index, threads);
      const std::string why = reap(w);
      if (!why.empty()) throw std::runtime_error(name + " " + why);
    }
  }
  report(local);

  sweep_detail::OutputMeta meta;
  meta.sweep = spec.name;
  meta.fingerprint = sweep_fingerprint(spec);
  meta.sweep_points = total_points;
  meta.columns = columns;
  meta.shard_index = options.shard_index;
  meta.shard_count = options.shard_count;
  meta.sharded = options.sharded || options.shard_count > 1;
  meta.validated = options.validate;
  return sweep_detail::finalize_outputs(meta, jsonl, options.out_dir);
}

}  // namespace boostdesign
