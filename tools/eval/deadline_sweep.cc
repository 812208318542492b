// xdtool eval --deadline-sweep: how hard the planner's deadline is on this machine. Plans the
// OGBench task problems under deadlines from 1 us to 20 ms, for xdiffuser (1 sample) and cd
// (40 samples), and reports the worst time past the deadline and what the cut-short plans were
// (docs/planner.md quotes the figures).
#include <cstdio>
#include <vector>

#include "closed_loop.h"
#include "deadline_sweep.h"
#include "xd/rtcore/random.h"
#include "xd/sim/tasks.h"

namespace xd::eval {

int run_deadline_sweep(planners::Planner& planner, sim::MazeKind maze, const Clock& clock, uint32_t cd_candidates) {
  std::vector<sim::Problem> problems;
  for (int task = 1; task <= sim::kTaskCount; ++task) {
    for (uint64_t e = 0; e < 4; ++e) {
      Pcg32 rng(task * 31 + e, 0xde4d);
      sim::Problem p;
      (void)sim::sample_task_problem(maze, task, rng, &p);
      problems.push_back(p);
    }
  }
  std::printf("deadline sweep: %zu problems per row; overrun = plan end - deadline\n", problems.size());
  std::printf("  %-10s %9s %12s %12s %10s %10s %8s\n", "method", "deadline", "max overrun", "p50 overrun",
              "cut short", "route", "no plan");
  const uint64_t deadlines_us[] = {1, 1000, 5000, 20000};
  for (planners::Method method : {planners::Method::kXDiffuser, planners::Method::kCompositionalDiffusion}) {
    for (uint64_t deadline_us : deadlines_us) {
      planners::PlanRequest request;
      request.method = method;
      request.link_k = planner.pack().meta().graph_k;
      request.candidates = method == planners::Method::kCompositionalDiffusion ? cd_candidates : 1;
      std::vector<uint64_t> overrun;
      uint32_t cut = 0, route = 0, none = 0;
      planners::PlanStats worst;
      uint64_t worst_overrun = 0;
      for (size_t i = 0; i < problems.size(); ++i) {
        request.start[0] = problems[i].start.x;
        request.start[1] = problems[i].start.y;
        request.goal[0] = problems[i].goal.x;
        request.goal[1] = problems[i].goal.y;
        request.seed = i;
        Budget budget;
        budget.clock = &clock;
        budget.deadline = Deadline::after(clock, deadline_us);
        planners::Plan plan;
        const Status s = planner.plan(request, budget, &plan);
        const uint64_t end = clock.now_us();
        overrun.push_back(end > budget.deadline.at_us ? end - budget.deadline.at_us : 0);
        if (overrun.back() >= worst_overrun) {
          worst_overrun = overrun.back();
          worst = plan.stats;
        }
        if (plan.cut_short) ++cut;
        if (plan.cut_short && plan.source == planners::PlanSource::kRouteInterpolation) ++route;
        if (s != Status::kOk || plan.steps == 0) ++none;
      }
      std::printf("  %-10s %6llu us %9.3f ms %9.3f ms %10u %10u %8u\n", planners::method_name(method),
                  static_cast<unsigned long long>(deadline_us), percentile(overrun, 100) / 1000.0,
                  percentile(overrun, 50) / 1000.0, cut, route, none);
      std::printf("  %-10s %9s worst: validate %.3f embed %.3f search %.3f waypoints %.3f denoise %.3f ms, "
                  "%u DDIM steps\n", "", "", worst.validate_us / 1000.0, worst.insert_us / 1000.0,
                  worst.search_us / 1000.0, worst.waypoints_us / 1000.0, worst.denoise_us / 1000.0,
                  worst.ddim_steps_done);
    }
  }
  return 0;
}

}  // namespace xd::eval
