// The SLURM engine of `ibrflow submit`: job scripts, sbatch with afterok
// dependencies, job states from sacct (or scontrol where accounting is
// off), scancel. It knows jobs, not nodes: cmd_submit.cpp plans them.
#pragma once

#include "ibrflow/json_io.h"
#include "ibrflow/node.h"

#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace ibrflow::cli::slurm {

namespace fs = std::filesystem;

struct Job {
  std::string name;                // unique in the submission: "slic.chunks", "slic.merge", "street"
  std::string description;         // one line for the script's header
  std::vector<std::string> argv;   // what the job runs; "$SLURM_ARRAY_TASK_ID" passes through unquoted
  std::vector<int> array;          // task ids; empty: a single job
  std::vector<std::string> after;  // names of jobs that must succeed first
  Resources resources;
  std::string partition;
  std::string records;  // the node whose cache entry this job makes (empty: chunks, a continuation)
};

// The batch script of `job`, its log files under `log_dir`.
std::string script(const Job& job, const std::string& graph_id, const fs::path& log_dir);

// The sbatch arguments (before the script path) for `job` given the ids of
// the jobs it waits for.
std::vector<std::string> sbatch_args(const std::vector<std::string>& after_ids);

// Runs sbatch; returns the job id. Throws std::runtime_error naming sbatch
// when it is not on PATH, or with sbatch's own message (no controller).
std::string submit(const fs::path& script_file, const std::vector<std::string>& after_ids);

// Each job's state by id ("PENDING", "RUNNING", "COMPLETED", "FAILED",
// "CANCELLED", ...; several, comma-joined, for an array's tasks), from
// sacct, or scontrol where accounting is off; a job neither knows is absent.
std::map<std::string, std::string> states(const std::vector<std::string>& ids);

// scancel; throws as submit does.
void cancel(const std::vector<std::string>& ids);

// Whether a node of the cluster offers a GPU (a "gpu" GRES in sinfo);
// throws as submit does when sinfo cannot run or fails.
bool has_gpus();

// For tests and messages: a command's exit status and output.
struct Output {
  int rc = 0;
  std::string out, err;
};
// Throws std::runtime_error naming the program when it cannot be started.
Output run(const std::vector<std::string>& argv);

}  // namespace ibrflow::cli::slurm
