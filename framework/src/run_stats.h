// Process measurements for the run report.
#pragma once

namespace ibrflow {

double peak_rss_mb();         // VmHWM of this process
double thread_cpu_seconds();  // CPU time of the calling thread

}  // namespace ibrflow
