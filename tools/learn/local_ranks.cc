#include "local_ranks.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <thread>

extern char** environ;

namespace xd::learn {
namespace {

// A port the kernel reports free on 127.0.0.1 (closed again before rank 0 binds it: another
// process could take it in between, then rank 0 fails to start and the run fails cleanly).
uint16_t free_loopback_port() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return 0;
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  socklen_t len = sizeof(addr);
  uint16_t port = 0;
  if (bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) == 0 &&
      getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len) == 0) {
    port = ntohs(addr.sin_port);
  }
  close(fd);
  return port;
}

std::string describe_exit(int status) {
  if (WIFEXITED(status)) return "exited with status " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return std::string("was killed by signal ") + strsignal(WTERMSIG(status));
  return "stopped";
}

void stop_all(std::vector<pid_t>& pids) {
  for (pid_t p : pids) {
    if (p > 0) kill(p, SIGTERM);
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  for (pid_t& p : pids) {
    while (p > 0) {
      int status = 0;
      const pid_t r = waitpid(p, &status, WNOHANG);
      if (r == p || (r < 0 && errno != EINTR)) {
        p = 0;
      } else if (std::chrono::steady_clock::now() > deadline) {
        kill(p, SIGKILL);
        waitpid(p, &status, 0);
        p = 0;
      } else {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    }
  }
}

}  // namespace

std::vector<std::string> arguments_without_procs(int argc, char** argv) {
  std::vector<std::string> out;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--procs") {
      ++i;  // and its value
      continue;
    }
    if (a.rfind("--procs=", 0) == 0) continue;
    out.push_back(a);
  }
  return out;
}

int run_local_ranks(const char* command, const std::vector<std::string>& args, uint32_t procs) {
  const uint16_t port = free_loopback_port();
  if (port == 0) {
    std::fprintf(stderr, "%s: --procs: no free loopback port for the rendezvous\n", command);
    return 1;
  }
  // One BLAS thread per core and rank unless the caller chose (procs ranks share the cores).
  std::vector<std::string> env_words;
  for (char** e = environ; *e != nullptr; ++e) env_words.emplace_back(*e);
  if (std::getenv("OPENBLAS_NUM_THREADS") == nullptr) {
    const long cores = sysconf(_SC_NPROCESSORS_ONLN);
    const long per_rank = cores > static_cast<long>(procs) ? cores / static_cast<long>(procs) : 1;
    env_words.push_back("OPENBLAS_NUM_THREADS=" + std::to_string(per_rank));
  }
  std::vector<char*> child_env;
  for (std::string& w : env_words) child_env.push_back(w.data());
  child_env.push_back(nullptr);
  std::vector<pid_t> pids(procs, 0);
  for (uint32_t rank = 0; rank < procs; ++rank) {
    std::vector<std::string> words = {"xdtool", command};
    words.insert(words.end(), args.begin(), args.end());
    words.insert(words.end(), {"--world-size", std::to_string(procs), "--rank", std::to_string(rank),
                               "--master", "127.0.0.1:" + std::to_string(port)});
    std::vector<char*> child_argv;
    for (std::string& w : words) child_argv.push_back(w.data());
    child_argv.push_back(nullptr);
    const int err =
        posix_spawn(&pids[rank], "/proc/self/exe", nullptr, nullptr, child_argv.data(), child_env.data());
    if (err != 0) {
      pids[rank] = 0;
      std::fprintf(stderr, "%s: --procs: cannot start rank %u: %s\n", command, rank, std::strerror(err));
      stop_all(pids);
      return 1;
    }
  }
  uint32_t running = procs;
  while (running > 0) {
    int status = 0;
    const pid_t done = waitpid(-1, &status, 0);
    if (done < 0) {
      if (errno == EINTR) continue;
      break;
    }
    for (uint32_t rank = 0; rank < procs; ++rank) {
      if (pids[rank] != done) continue;
      pids[rank] = 0;
      --running;
      // The last rank to end, after every other ended well, speaks for the group: its own exit
      // status (e.g. distill's 3, a student written although it misses the parity bound).
      if (running == 0 && WIFEXITED(status)) {
        if (WEXITSTATUS(status) != 0) {
          std::fprintf(stderr, "%s: --procs: rank %u %s\n", command, rank, describe_exit(status).c_str());
        }
        return WEXITSTATUS(status);
      }
      if (!(WIFEXITED(status) && WEXITSTATUS(status) == 0)) {
        std::fprintf(stderr, "%s: --procs: rank %u %s; stopping the other ranks\n", command, rank,
                     describe_exit(status).c_str());
        stop_all(pids);
        return 1;
      }
    }
  }
  return 0;
}

}  // namespace xd::learn
