"""The film-process pool: film solvers of some bearings in other Python processes, solved in parallel.

The compiled film kernels hold the GIL, so threads would not overlap; a :class:`FilmProcess` is a second Python
process holding the solvers of a group of bearings, and :class:`RemoteFilm` stands in for each of them in this
process. :class:`crankehd.mbs.coupling.EHDBearings` sends a group's evaluations before solving its own films and
collects the answers after, so both run at once (results identical to the serial run).

Which bearings go where is :func:`film_groups`: a split of any number of bearings over this process and
``processes`` film processes that minimises the largest per-process cost, from a cost per bearing (declared, or
measured film times) and the coupling's own cost in this process (:data:`GLUE_COST`). The default cost
(:func:`default_film_costs`) makes the two outer bearings a little dearer (their journals tilt most), which for five
bearings gives MB2-MB4 in the one film process and MB1, MB5 here, or MB2-MB3 and MB4-MB5 in two film processes and
MB1 here (measured film times: benchmarks/RESULTS.md).
"""

from __future__ import annotations

import itertools
import time

from ..blas import one_blas_thread
from ..errors import InputError

#: Relative film cost of an outer bearing (first and last) against an inner one (1.0): the outer journals tilt
#: most and their films took ~1.1x the inner ones' time (benchmarks/RESULTS.md).
OUTER_FILM_COST = 1.1
#: Cost of the coupling's own work in this process (reading states, setting connectors), in film-solve units.
GLUE_COST = 0.2
#: Up to this many bearings the split is the exact optimum (all splits tried); above, a greedy one.
EXACT_SPLIT_LIMIT = 12


def _film_worker(fd):
    """Body of a film process (:class:`FilmProcess`), on the socket ``fd``: receives the specs of its
    solvers, builds one FilmSolver per ``(index, spec)``, then answers ``(operation, payload)`` requests in order
    until ``None`` or the end of the connection."""
    import os
    import signal
    from multiprocessing.connection import Connection

    # Ctrl-C or SIGTERM sent to this process: end at once and quietly; the parent sees the connection close and
    # stops the run as interrupted (a traceback from here would only hide the parent's one line)
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda signum, frame: os._exit(128 + signum))
    conn = Connection(fd)
    try:
        with one_blas_thread():  # beside the parent's process on the other core (crankehd.blas)
            _serve(conn)
    except (EOFError, OSError):  # the parent went away (interrupted, or ended): nothing to answer any more
        pass


def _serve(conn):
    from ..engine.films import rebuild_solver

    solvers = {i: rebuild_solver(spec) for i, spec in conn.recv()}
    seconds = dict.fromkeys(solvers, 0.0)  # film time per bearing (s), for a measured split (film_groups)
    commit_seconds = dict.fromkeys(solvers, 0.0)  # commit (thermal update) time per bearing (s)
    while True:
        try:
            msg = conn.recv()
        except EOFError:
            return
        if msg is None:
            return
        op, payload = msg
        cpu = time.process_time()
        try:
            if op == "evaluate":
                out = []
                for i, args, kw in payload:
                    start = time.perf_counter()
                    out.append(solvers[i].evaluate(*args, **kw))
                    seconds[i] += time.perf_counter() - start
            elif op == "film_seconds":
                out = dict(seconds)
            elif op == "commit_seconds":
                out = dict(commit_seconds)
            elif op == "commit":  # answered with the heat balances of the committed states
                out = []
                for i in payload:
                    start = time.perf_counter()
                    solvers[i].commit()
                    commit_seconds[i] += time.perf_counter() - start
                    out.append(solvers[i].heat_balance())
            elif op == "heat_balance":
                out = solvers[payload].heat_balance()
            elif op == "temperature":
                out = solvers[payload].temperature
            elif op == "set_thermal":
                out = solvers[payload[0]].set_thermal(payload[1])
            elif op == "history":
                out = solvers[payload].history()
            elif op == "restore":
                out = solvers[payload[0]].restore(payload[1])
            else:
                raise ValueError(f"film process: unknown operation {op!r}")
        except Exception as exc:  # returned to the parent and raised there
            conn.send((False, exc, time.process_time() - cpu))
        else:
            conn.send((True, out, time.process_time() - cpu))


class FilmProcess:
    """A second Python process that holds the film solvers of some bearings, so that their film solves run in
    parallel with the others' (the compiled film kernels hold the GIL: threads would not overlap).

    ``solvers``: {index: FilmSolver} to move there (they are rebuilt in the process from their bearing,
    lubricant and options, and their history is copied). Requests are answered in order; an exception in the
    process is raised in the caller. The process is started by ``subprocess`` (not ``multiprocessing``, whose
    spawn re-runs an unguarded main script), in its own session (Ctrl-C goes to the parent only), and ends when
    the connection closes.
    """

    def __init__(self, solvers):
        import os
        import socket
        import subprocess
        import sys
        from multiprocessing.connection import Connection
        from pathlib import Path

        from ..engine.films import solver_spec

        specs = [(i, solver_spec(s)) for i, s in solvers.items()]
        mine, theirs = socket.socketpair()
        package_root = str(Path(__file__).resolve().parents[2])  # the crankehd this process runs
        code = (f"import sys; sys.path.insert(0, {package_root!r}); "
                f"from crankehd.mbs.film_pool import _film_worker; _film_worker({theirs.fileno()})")
        self.process = subprocess.Popen([sys.executable, "-c", code], pass_fds=[theirs.fileno()],
                                        start_new_session=True, stdin=subprocess.DEVNULL)
        theirs.close()
        self._conn = Connection(os.dup(mine.fileno()))
        mine.close()
        self._unanswered = 0
        self._posted = []     # per unanswered request: True when it was posted (:meth:`post`)
        self.posted_answers = []  # answers of posted requests, in order, until :meth:`take_posted`
        self.last_cpu = 0.0
        self._conn.send(specs)
        for i, s in solvers.items():
            self.call("restore", (i, s.history()))

    @property
    def pending(self):
        """True while requests are unanswered."""
        return self._unanswered > 0

    def submit(self, op, payload, *, posted=False):
        """Send a request; its answer is read by the next :meth:`collect`."""
        try:
            self._conn.send((op, payload))
        except OSError:  # the process is gone (BrokenPipeError): say why
            raise self._ended() from None
        self._unanswered += 1
        self._posted.append(posted)

    def post(self, op, payload):
        """Send a request whose answer nobody waits for (the commit after a step): the next :meth:`collect`
        reads it first, keeps its answer in :attr:`posted_answers` and raises its error, if any. Saves a round
        trip per step; the process does that work while this one runs Exudyn."""
        self.submit(op, payload, posted=True)

    def take_posted(self):
        """The answers of the posted requests read so far (in order), forgotten here."""
        out, self.posted_answers = self.posted_answers, []
        return out

    def collect(self):
        """Read the answers of all unanswered requests; return the last one's result (raise the first error)."""
        error, out = None, None
        try:
            while self._unanswered > 0:
                ok, value, self.last_cpu = self._conn.recv()  # last_cpu: CPU s the process spent on it
                self._unanswered -= 1
                if self._posted.pop(0) and ok:
                    self.posted_answers.append(value)
                if not ok and error is None:
                    error = value
                out = value
        except (EOFError, OSError):
            self._unanswered = 0
            self._posted.clear()
            raise self._ended() from None
        if error is not None:
            raise error
        return out

    def _ended(self):
        """The error for a film process that is gone: Interrupted when a signal (Ctrl-C, SIGTERM) ended it,
        ConvergenceError otherwise."""
        import signal

        from ..errors import ConvergenceError, Interrupted
        try:
            code = self.process.wait(timeout=2.0)
        except Exception:  # noqa: BLE001 - still running: its connection broke
            code = None
        stopped = {-signal.SIGINT, -signal.SIGTERM, 128 + signal.SIGINT, 128 + signal.SIGTERM}
        if code in stopped:
            return Interrupted(f"a film process was stopped (exit code {code})")
        return ConvergenceError(f"the film process ended (exit code {code})")

    def call(self, op, payload):
        self.submit(op, payload)
        return self.collect()

    def close(self):
        try:
            self._conn.send(None)
            self._conn.close()
        except (OSError, ValueError):
            pass
        try:
            self.process.wait(timeout=5.0)
        except Exception:
            self.process.kill()


class RemoteFilm:
    """Stand-in for a FilmSolver that lives in a :class:`FilmProcess` (the calls EHDBearings makes:
    ``evaluate``, ``commit``, ``history``, ``restore``, ``heat_balance``, ``temperature``,
    ``set_thermal``, ``bearing``,
    ``thermal``). ``thermal`` is kept here in step with the process's solver (it changes only by
    :meth:`set_thermal`)."""

    def __init__(self, process, index, solver):
        self.process, self.index = process, index
        self.bearing = solver.bearing
        self.thermal = solver.thermal

    def evaluate(self, *args, **kw):
        return self.process.call("evaluate", [(self.index, args, kw)])[0]

    def commit(self):
        self.process.call("commit", [self.index])

    def history(self):
        return self.process.call("history", self.index)

    def restore(self, history):
        self.process.call("restore", (self.index, history))

    def heat_balance(self):
        return self.process.call("heat_balance", self.index)

    @property
    def temperature(self):
        return self.process.call("temperature", self.index)

    def set_thermal(self, model):
        self.process.call("set_thermal", (self.index, model))
        self.thermal = model


def auto_film_processes():
    """The ``film_processes="auto"`` choice: 1 when this process may run on at least two cores and is not itself
    a worker of a parallel run (a ``multiprocessing`` child or a Dask worker, where the other cores already run
    other design points), else 0."""
    import multiprocessing
    import os
    import sys
    try:
        cores = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        cores = os.cpu_count() or 1
    if cores < 2 or multiprocessing.parent_process() is not None:
        return 0
    if "distributed" in sys.modules:
        try:
            sys.modules["distributed"].get_worker()
            return 0
        except (ValueError, AttributeError):
            pass
    return 1


def check_film_processes(film_processes):
    """``film_processes`` as 0, 1 or 2: 0, 1, 2 or "auto" (:func:`auto_film_processes`); else InputError."""
    if isinstance(film_processes, str) and film_processes.strip().lower() == "auto":
        return auto_film_processes()
    if isinstance(film_processes, str) and film_processes.strip() in ("0", "1", "2"):
        return int(film_processes)
    if not isinstance(film_processes, bool) and film_processes in (0, 1, 2):
        return int(film_processes)
    raise InputError(f"film_processes = {film_processes!r}: allowed 0, 1, 2 or 'auto'")


def default_film_costs(n):
    """Declared film cost per bearing (relative): :data:`OUTER_FILM_COST` for the first and the last, 1 else."""
    n = int(n)
    return [OUTER_FILM_COST if i in (0, n - 1) else 1.0 for i in range(n)]


def film_groups(n, processes, costs=None, *, glue_cost=GLUE_COST):
    """Bearing indices (0-based) per film process; the bearings in none of them stay in this process.

    ``n`` bearings, ``processes`` film processes (0: none, []), ``costs``: one film cost per bearing (any unit:
    measured seconds per cycle, or relative; default :func:`default_film_costs`), ``glue_cost`` the coupling's
    own work in this process, in the same unit. The split minimises the largest sum of costs of a process (this
    one's with the glue); ties go to the smaller sum of squares, then to the first split in bearing order. Rules:
    this process keeps at least one film (it would otherwise only wait), each film process gets neighbouring
    bearings (of those not kept here), and a process with no bearing is not started, so fewer groups than
    ``processes`` may come back. Exact up to :data:`EXACT_SPLIT_LIMIT` bearings, greedy above.
    """
    n, processes = int(n), int(processes)
    if processes <= 0 or n < 2:
        return []
    costs = default_film_costs(n) if costs is None else [float(c) for c in costs]
    if len(costs) != n or not all(c >= 0.0 for c in costs):
        raise InputError(f"film costs {costs!r}: expected {n} values >= 0")
    if n > EXACT_SPLIT_LIMIT:
        return _greedy_groups(costs, processes, glue_cost)
    best = None
    for r in range(1, n):  # bearings kept here: 1 .. n-1
        for local in itertools.combinations(range(n), r):
            rest = [i for i in range(n) if i not in local]
            for cuts in _cuts(len(rest), processes):
                groups = [rest[a:b] for a, b in zip((0,) + cuts, cuts + (len(rest),))]
                loads = [glue_cost + sum(costs[i] for i in local)] + [sum(costs[i] for i in g) for g in groups]
                owner = [0] * n
                k = 0
                for g in groups:
                    if g:
                        k += 1
                        for i in g:
                            owner[i] = k
                key = (round(max(loads), 9), round(sum(x * x for x in loads), 9), owner)
                if best is None or key < best[0]:
                    best = (key, [g for g in groups if g])
    return best[1]


def _cuts(m, parts):
    """All ways to cut a run of ``m`` items into ``parts`` contiguous (possibly empty) pieces: the inner cut
    positions, non-decreasing."""
    return itertools.combinations_with_replacement(range(m + 1), parts - 1)


def _greedy_groups(costs, processes, glue_cost):
    """The split of :func:`film_groups` for many bearings: the dearest films stay here until this process's
    share (total / (processes + 1), glue included) is reached, the rest are cut into neighbouring runs of about
    equal cost."""
    n = len(costs)
    share = (sum(costs) + glue_cost) / (processes + 1)
    local, load = [], glue_cost
    for i in sorted(range(n), key=lambda i: (-costs[i], i)):
        if not local or load + costs[i] <= share:
            local.append(i)
            load += costs[i]
    rest = [i for i in range(n) if i not in local]
    groups, current, acc = [], [], 0.0
    target = sum(costs[i] for i in rest) / processes
    for i in rest:
        current.append(i)
        acc += costs[i]
        if acc >= target * (len(groups) + 1) - 1e-12 and len(groups) < processes - 1:
            groups.append(current)
            current = []
    if current:
        groups.append(current)
    return [g for g in groups if g]


def remote_bearings(n, costs=None):
    """Indices of the bearings that one film process solves (``film_processes=1``; :func:`film_groups`):
    MB2-MB4 of five with the default cost."""
    groups = film_groups(n, 1, costs)
    return groups[0] if groups else []
