#include "slurm.h"

#include "ibrflow/fsutil.h"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <sstream>

namespace ibrflow::cli::slurm {
namespace {

std::string quoted(const std::string& s) {
  if (s == "\"$SLURM_ARRAY_TASK_ID\"") return s;
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string array_spec(const std::vector<int>& ids) {
  std::string s;
  for (std::size_t i = 0; i < ids.size();) {
    std::size_t j = i;
    while (j + 1 < ids.size() && ids[j + 1] == ids[j] + 1) ++j;
    s += (s.empty() ? "" : ",") + std::to_string(ids[i]) + (j > i ? "-" + std::to_string(ids[j]) : "");
    i = j + 1;
  }
  return s;
}

std::string read_all(int fd) {
  std::string s;
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n > 0) {
      s.append(buf, static_cast<std::size_t>(n));
    } else if (n == 0 || errno != EINTR) {
      break;
    }
  }
  return s;
}

std::string trimmed(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ' || s.back() == '\r')) s.pop_back();
  return s;
}

}  // namespace

Output run(const std::vector<std::string>& argv) {
  int out[2], err[2], ok[2];
  if (::pipe(out) || ::pipe(err) || ::pipe2(ok, O_CLOEXEC))
    throw std::runtime_error(std::string("cannot run ") + argv[0] + ": " + std::strerror(errno));
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::dup2(out[1], 1), ::dup2(err[1], 2);
    ::close(out[0]), ::close(err[0]), ::close(ok[0]);
    std::vector<char*> a;
    for (const auto& s : argv) a.push_back(const_cast<char*>(s.c_str()));
    a.push_back(nullptr);
    ::execvp(a[0], a.data());
    const int e = errno;
    (void)!::write(ok[1], &e, sizeof e);  // tells the parent why exec failed
    ::_exit(127);
  }
  ::close(out[1]), ::close(err[1]), ::close(ok[1]);
  int exec_errno = 0;
  const bool exec_failed = ::read(ok[0], &exec_errno, sizeof exec_errno) == static_cast<ssize_t>(sizeof exec_errno);
  ::close(ok[0]);
  Output o;
  o.out = read_all(out[0]);
  o.err = read_all(err[0]);
  ::close(out[0]), ::close(err[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (exec_failed)
    throw std::runtime_error(argv[0] + std::string(exec_errno == ENOENT ? " is not on PATH" : " cannot be started") +
                             " (" + std::strerror(exec_errno) +
                             "): SLURM's client commands are needed (Debian: slurm-client), on a host of the cluster");
  o.rc = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  return o;
}

std::string script(const Job& job, const std::string& graph_id, const fs::path& log_dir) {
  std::ostringstream s;
  const Resources& r = job.resources;
  s << "#!/bin/bash\n# ibrflow job '" << job.name << "': " << job.description << "\n";
  s << "#SBATCH --job-name=" << quoted("ibrflow:" + graph_id + ":" + job.name) << "\n";
  s << "#SBATCH --output=" << quoted((log_dir / (job.name + (job.array.empty() ? "-%j.log" : "-%A_%a.log"))).string())
    << "\n";
  s << "#SBATCH --cpus-per-task=" << r.cpus << "\n";
  s << "#SBATCH --mem=" << static_cast<long>(r.memory_gb * 1024) << "M\n";
  s << "#SBATCH --time=" << static_cast<long>(r.minutes + 0.999) << "\n";
  if (r.gpus > 0) s << "#SBATCH --gres=gpu:" << r.gpus << "\n";
  if (!job.partition.empty()) s << "#SBATCH --partition=" << job.partition << "\n";
  if (!job.array.empty()) s << "#SBATCH --array=" << array_spec(job.array) << "\n";
  s << "set -euo pipefail\nexec";
  for (const auto& a : job.argv) s << " " << quoted(a);
  s << "\n";
  return s.str();
}

std::vector<std::string> sbatch_args(const std::vector<std::string>& after_ids) {
  std::vector<std::string> a = {"sbatch", "--parsable"};
  if (!after_ids.empty()) {
    std::string d = "--dependency=afterok";
    for (const auto& id : after_ids) d += ":" + id;
    a.push_back(d);
    // A job whose input failed can never run: SLURM cancels it rather than
    // leaving it pending for ever.
    a.push_back("--kill-on-invalid-dep=yes");
  }
  return a;
}

std::string submit(const fs::path& script_file, const std::vector<std::string>& after_ids) {
  std::vector<std::string> a = sbatch_args(after_ids);
  a.push_back(script_file.string());
  const Output o = run(a);
  if (o.rc != 0)
    throw std::runtime_error("sbatch " + script_file.string() + " failed (exit " + std::to_string(o.rc) +
                             "): " + trimmed(o.err.empty() ? o.out : o.err));
  std::string id = trimmed(o.out);
  if (const auto semi = id.find(';'); semi != std::string::npos) id = id.substr(0, semi);  // "id;cluster"
  if (id.empty() || id.find_first_not_of("0123456789") != std::string::npos)
    throw std::runtime_error("sbatch " + script_file.string() + " printed no job id: '" + trimmed(o.out) + "'");
  return id;
}

std::map<std::string, std::string> states(const std::vector<std::string>& ids) {
  std::map<std::string, std::string> out;
  if (ids.empty()) return out;
  auto add = [&](const std::string& id, std::string state) {
    if (const auto sp = state.find(' '); sp != std::string::npos) state = state.substr(0, sp);  // "CANCELLED by 0"
    std::string& s = out[id];
    if (s.find(state) == std::string::npos) s += (s.empty() ? "" : ",") + state;
  };
  std::string list;
  for (const auto& id : ids) list += (list.empty() ? "" : ",") + id;
  const Output acct = run({"sacct", "-n", "-P", "-X", "--format=JobID,State", "-j", list});
  if (acct.rc == 0 && !trimmed(acct.out).empty()) {
    std::istringstream in(acct.out);
    for (std::string line; std::getline(in, line);) {
      const auto bar = line.find('|');
      if (bar == std::string::npos) continue;
      std::string id = line.substr(0, bar);
      if (const auto u = id.find('_'); u != std::string::npos) id = id.substr(0, u);  // array task 12_3
      add(id, line.substr(bar + 1));
    }
    return out;
  }
  // No accounting: the controller remembers finished jobs for MinJobAge.
  for (const auto& id : ids) {
    const Output o = run({"scontrol", "show", "job", "-o", id});
    if (o.rc != 0) continue;
    std::istringstream in(o.out);
    for (std::string line; std::getline(in, line);) {
      const auto p = line.find("JobState=");
      if (p == std::string::npos) continue;
      add(id, line.substr(p + 9, line.find(' ', p) - p - 9));
    }
  }
  return out;
}

bool has_gpus() {
  const Output o = run({"sinfo", "-h", "-o", "%G"});
  if (o.rc != 0) throw std::runtime_error("sinfo failed (exit " + std::to_string(o.rc) + "): " + trimmed(o.err));
  std::istringstream in(o.out);
  for (std::string line; std::getline(in, line);)
    if (line.find("gpu") != std::string::npos) return true;  // "gpu:2", "gpu:a100:4(S:0-1)"; "(null)" without
  return false;
}

void cancel(const std::vector<std::string>& ids) {
  if (ids.empty()) return;
  std::vector<std::string> a = {"scancel"};
  a.insert(a.end(), ids.begin(), ids.end());
  const Output o = run(a);
  if (o.rc != 0) throw std::runtime_error("scancel failed (exit " + std::to_string(o.rc) + "): " + trimmed(o.err));
}

}  // namespace ibrflow::cli::slurm
