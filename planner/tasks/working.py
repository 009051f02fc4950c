"""The working pass: its schedule (a :class:`planner.problem.Problem` solved and verified by
:func:`planner.schedule.solve`), carried out on the height map by :func:`dynamics.multipass.working_pass`.

Each pass may be driven either way along its line; the direction whose lead-in is nearest is
planned first, its transit searched first with a share :data:`QUICK_CHECKS` of the check budget
(docs/multipass.md, Order).
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from dynamics.multipass import PassOutcome, working_pass
from dynamics.paths import arc_lengths, centre_poses_for
from planner.problem import Problem, Target
from planner.schedule import schedule_objective, solve
from planner.tasks.records import OVER_LAID_CABLE, PassRecord, TaskFailed


#: Share of ``routes.max_checks`` a direction's transit is first searched with (docs/multipass.md, Order): an
#: unreachable lead-in costs this share of the full budget before the other direction is tried.
QUICK_CHECKS = 0.1


class WorkingPasses:
    """Working passes: a schedule from the single-pass solver, carried out on the height map, either way along a line."""

    def working_pass(self, kind: str, line, make_target, measure, *, reversible: bool = True,
                     work=None) -> PassRecord:
        """Plan and carry out one working pass along ``line`` (the trenching wheel's path, either direction).

        ``line``: (N, 2) [m], driven either way; or a dict direction ("forward", "reverse") ->
        (N, 2), each in the forward order, when the two ways of driving need lines of their own
        (a cable's backfill: :func:`planner.tasks.cable.backfill_offsets`).
        ``make_target(wheel_path, direction) -> Target`` builds the pass's target from the
        current terrain (lateral y right of travel); ``measure(run) -> dict`` is what the
        terrain shows after it (stored in the record's ``achieved``). ``work`` (a hashable
        key) names what the pass works (docs/multipass.md, Own work): passes of one work may drive
        over each other's trenches and piles; None: the line itself (its coordinates).
        """
        t = self.task
        lines = dict(line) if isinstance(line, dict) else {"forward": line, "reverse": line}
        if not reversible:
            lines.pop("reverse", None)
        if work is None:
            work = ("line", np.round(np.asarray(next(iter(lines.values())), dtype=float), 9).tobytes())
        label = f"{kind} pass {self.n_working + 1}"
        candidates, reasons, causes = [], [], set()
        checker = self.checker()
        for direction, forward_order in lines.items():
            path = np.asarray(forward_order, dtype=float)[::-1 if direction == "reverse" else 1]
            poses = centre_poses_for(t.rover, t.trenching_wheel, path)
            why = self.footprint_clear(poses)
            if why is not None:
                reasons.append(f"{direction}: {why}")
                continue
            own = self.own_nodes(poses, work=work)
            other = self.lead_checker(own, checker)
            # another work's trench or pile under the stations, then the laid cable's corridor (kept out
            # under every pass, the cable's own backfill passes too: no wheel drives over the laid cable)
            plain = other if self.cable_route is None else self.lead_checker(own, checker, corridor=False)
            why = self.stations_clear(poses, plain)
            if why is None and self.cable_route is not None:
                why = self.stations_clear(poses, other, whose="over the laid cable")
                if why is not None:
                    causes.add(OVER_LAID_CABLE)
            if why is not None:
                reasons.append(f"{direction}: {why}")
                continue
            d_in, why_in, note_in = self.lead(tuple(poses[0]), -1, checker, other)
            if why_in is not None:
                reasons.append(f"{direction}: no clear lead-in within {t.routes.max_lead:g} m ({why_in})")
                continue
            pre = self._along(tuple(poses[0]), -d_in)
            tier = int(bool(note_in))  # a direction with a full lead-in first
            candidates.append((tier, self._rs_distance(self.pose, pre), direction, path, poses, d_in, note_in, pre))
        if not candidates:
            raise TaskFailed("infeasible", f"{label}: no way along the line: " + "; ".join(reasons), causes=causes)
        candidates.sort(key=lambda c: c[:2])
        done = None
        # Work spent on directions not taken (a transit that failed; a transit planned and a pass carried out
        # whose lead-out then turned out blocked): booked on this pass's record, so that the records' timings
        # add up to the task's (docs/multipass.md, result.json).
        spent, attempts = {"ompl": 0.0, "nlp": 0.0, "terrain": 0.0}, []
        # Each direction's transit is first searched with a small check budget (docs/multipass.md, Order): a result
        # no run of which reached that budget is the one the full budget gives, and is used; the others are
        # searched again with the full budget, in the same order, once no direction's quick search was.
        quick = max(1, int(t.routes.search.max_checks * QUICK_CHECKS))
        queue = [(c, quick) for c in candidates]
        while queue:
            candidate, budget = queue.pop(0)
            _, _, direction, path, poses, d_in, note_in, pre = candidate
            transit, plan = self.transit(pre, max_checks=budget)
            attempt = {"direction": direction, "ompl": 0.0 if plan is None else plan.planning_time,
                       "checks": [] if plan is None else list(plan.stats.get("checks", [])), "max_checks": budget}
            attempts.append(attempt)
            if budget < t.routes.search.max_checks and max(attempt["checks"], default=0) >= budget:
                # a run stopped on the small budget: not conclusive (found or not), again with the full budget, later
                attempt["outcome"] = "deferred"
                spent["ompl"] += attempt["ompl"]
                queue.append((candidate, t.routes.search.max_checks))
                continue
            if not isinstance(transit, PassRecord):
                attempt["outcome"] = "transit failed"
                spent["ompl"] += attempt["ompl"]
                reasons.append(f"{direction}: transit failed: {transit}")
                continue
            before = dict(self.timing)
            done = self._carry_out(label, kind, path, direction, poses, make_target, work)
            if isinstance(done, str):  # its lead-out is blocked: undone (the terrain as before it), the other way next
                attempt["outcome"] = "lead-out blocked"
                spent["ompl"] += attempt["ompl"]
                for part in ("nlp", "terrain"):
                    spent[part] += self.timing[part] - before[part]
                reasons.append(f"{direction}: no clear lead-out within {t.routes.max_lead:g} m ({done})")
                queue = [q for q in queue if q[0][2] != direction]
                continue
            attempt["outcome"] = "driven"
            break
        if not isinstance(done, tuple):
            raise TaskFailed("infeasible", f"{label}: " + "; ".join(reasons))
        if len(transit.path) > 1:
            self.add(transit)
        arcs, result, energy, outcome, nlp_time, terrain_time, d_out, note_out = done
        post = self._along(tuple(poses[-1]), d_out)
        full = np.vstack([[pre], poses, [post]])
        why = self.footprint_clear(full)
        if why is not None:  # the leads themselves (the stations were checked above)
            raise TaskFailed("infeasible", f"{label}: lead: {why}")
        self.pose = post
        self.n_working += 1
        stations = [{"s": float(a), "t": float(a / t.speed), "s_t": float(st.s_t), "beta_t_deg": float(st.beta_t_deg),
                     "s_d": float(st.s_d), "sinkage": float(st.sinkage), "planned_depth": float(st.depth)}
                    for a, st in zip(arcs, result.stations)]
        notes = "".join(f"; {name} {note}" for name, note in (("lead-in", note_in), ("lead-out", note_out)) if note)
        rec = PassRecord(kind, full, f"{label} ({direction}): {result.message}{notes}", wheel_path=path,
                         stations=stations,
                         duration=float(arcs[-1] / t.speed + (d_in + d_out) / t.routes.search.max_speed),
                         energy=float(energy), soil_moved=float(outcome.displaced_volume), lead=(d_in, d_out),
                         direction=direction,
                         timing={"ompl": spent["ompl"], "nlp": nlp_time + spent["nlp"],
                                 "terrain": terrain_time + spent["terrain"],
                                 "relax_iterations": outcome.relax.iterations})
        if len(attempts) > 1:
            rec.timing["transit_attempts"] = attempts
        rec.achieved = measure(self, rec)
        self.add(rec)
        self.snapshots.append((f"{self.n_working}: {kind} ({direction})", np.array(self.height_map.z)))
        return rec

    def _carry_out(self, label: str, kind: str, path, direction: str, poses: np.ndarray, make_target, work):
        """Schedule and carry out one way of a working pass on the terrain, then find its lead-out.

        The schedule tuple (arcs, result, energy, outcome, nlp_time, terrain_time, d_out,
        note_out) with the terrain and the work labels updated; or, if the lead-out is
        blocked, why (a string) with the pass undone: the height map as before it (nothing
        else is changed before the lead-out is known). A schedule the solver cannot give
        raises TaskFailed.
        """
        t = self.task
        arcs = arc_lengths(path)
        target = make_target(path, direction)  # the schedule on the terrain this pass meets
        problem = self.pass_problem(f"{t.name}-{kind}-{self.n_working + 1}", arcs, target)
        t0 = time.perf_counter()
        result = solve(problem)
        nlp_time = time.perf_counter() - t0
        self.timing["nlp"] += nlp_time
        # A verified schedule is what a pass needs: whether it reaches the pass's own target is judged
        # on the map by the task (a dig pass asked for more than one pass can dig still deepens).
        if result.status not in ("success", "target-not-reached"):
            raise TaskFailed("infeasible" if result.status == "infeasible" else result.status,
                             f"{label}: the schedule solver says {result.status}: {result.message}")
        s_t, s_d = result.column("s_t"), result.column("s_d")
        beta_t = np.clip(np.radians(result.column("beta_t_deg")), -0.5 * np.pi, 0.5 * np.pi)  # deg round trip
        energy = schedule_objective(problem, s_t, beta_t, s_d, exact=True)["energy"]
        trench, pile = self.keepout().node_masks()
        before = trench | pile
        t0 = time.perf_counter()
        outcome: PassOutcome = working_pass(self.height_map, t.soil, t.rover, poses, t.trenching_wheel, s_t, beta_t,
                                            s_d, model=t.solver.model, trench_model=t.trench_model)
        terrain_time = time.perf_counter() - t0
        self.timing["terrain"] += terrain_time
        undo, self.height_map = self.height_map, outcome.height_map
        checker = self.checker()
        d_out, why_out, note_out = self.lead(tuple(poses[-1]), +1, checker,
                                             self.lead_checker(self.own_nodes(poses, before, work), checker))
        if why_out is not None:
            self.height_map = undo
            return why_out
        self.mark_work(before, work)
        return arcs, result, energy, outcome, nlp_time, terrain_time, d_out, note_out

    def pass_problem(self, name: str, arcs: np.ndarray, target: Target) -> Problem:
        t = self.task
        return Problem(name=name, soil=t.soil, rover=t.rover, trenching_wheel=t.trenching_wheel,
                       stations=tuple(float(a) for a in arcs), speed=t.speed, target=target,
                       constraints=t.constraints, weights=t.weights, solver=t.solver,
                       trench_model=t.trench_model, description=f"working pass of task {t.name}")


def station_target(base: Target, rows) -> Target:
    """``base`` with one target row per station (the weights and grid kept)."""
    return replace(base, z=tuple(tuple(float(v) for v in row) for row in rows))


__all__ = ["QUICK_CHECKS", "WorkingPasses", "station_target"]
