// `--procs N`: runs one training command as N data-parallel ranks on this machine. The calling
// process only launches and supervises: it finds a free loopback port, starts N copies of the
// program (`/proc/self/exe`) with the command's own arguments plus --world-size N --rank r
// --master 127.0.0.1:PORT, waits for all of them, and when one fails stops the others (SIGTERM,
// then SIGKILL after a grace period), so that nothing is left running or hanging. Rank 0 prints
// the progress and writes the outputs. Host only.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace xd::learn {

// args: the command's arguments after its name, without --procs. Returns the exit status for
// the command: the last rank's exit status when every other rank exited 0 (rank 0 exports after
// the others end, so its status is the command's: distill's 3 passes through); else 1, with a
// message on stderr naming the rank that failed first.
int run_local_ranks(const char* command, const std::vector<std::string>& args, uint32_t procs);

// The arguments of argv[1..argc) without `--procs V` / `--procs=V`.
std::vector<std::string> arguments_without_procs(int argc, char** argv);

}  // namespace xd::learn
