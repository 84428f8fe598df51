"""Type stubs of dao, the Python package of Dynamic Adaptive Observation.

Shapes: controls and gradients are float64 ``(vehicles, steps, components)`` (``components``:
the fleet's largest control dimension, 2 for point masses and unicycles; a vehicle with fewer
is padded with 0); waypoints ``(vehicles, steps + 1, 2)`` (x, y in length units at steps
0..K); maps over the grid ``(ny, nx)`` (cell ``j = iy * nx + ix``). Every array returned
is read-only (copy it with ``numpy.array`` to change it); ``Mission.runs``, ``Mission.summary``
and ``StrategyRuns.replans`` are fresh on every read. Every long call releases the GIL and
raises ``KeyboardInterrupt`` on Ctrl-C (within a few tens of milliseconds).
"""

import os
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

FloatArray = npt.NDArray[np.float64]
ArrayLike = npt.ArrayLike

class DaoError(ValueError):
    """A scenario, argument or file dao refuses; the message names the source and the field
    path, e.g. ``dict: vehicles[0].sensor.camera.beta: must be > 0, got -0.1``."""

class Scenario:
    """A validated scenario (immutable)."""

    @staticmethod
    def from_file(path: Union[str, "os.PathLike[str]"]) -> "Scenario":
        """Reads a scenario file: postcard if it ends in ``.dao``, JSON otherwise."""
    @staticmethod
    def from_json(text: str) -> "Scenario":
        """Parses JSON text (``docs/scenario.md``)."""
    @staticmethod
    def from_dict(value: Mapping[str, Any]) -> "Scenario":
        """A scenario from a dict of the JSON form (via ``json.dumps``)."""
    @staticmethod
    def from_postcard(data: bytes) -> "Scenario":
        """Decodes and validates postcard bytes (what a vehicle receives)."""
    @property
    def source(self) -> str:
        """Where it came from, as error messages name it."""
    @property
    def vehicles(self) -> int:
        """Number of vehicles."""
    @property
    def steps(self) -> int:
        """Planned steps K."""
    @property
    def forecast(self) -> int:
        """Forecast step F >= K."""
    @property
    def nx(self) -> int:
        """Grid points along x."""
    @property
    def ny(self) -> int:
        """Grid points along y."""
    @property
    def control_dims(self) -> List[int]:
        """Control components of each vehicle."""
    @property
    def has_ensemble(self) -> bool:
        """True when the scenario has the host-only ``ensemble`` member."""
    @property
    def geography(self) -> Optional[Dict[str, Any]]:
        """The host-only ``geography`` member (origin, projection, metres_per_unit,
        step_seconds, altitude) as a dict, or None; :func:`export` needs it."""
    @property
    def initial_controls(self) -> FloatArray:
        """The initial controls, ``(vehicles, steps, components)``."""
    def to_json(self) -> str:
        """The JSON text (with the ensemble member, if any)."""
    def to_dict(self) -> Dict[str, Any]:
        """The JSON form as a dict."""
    def to_postcard(self) -> bytes:
        """The postcard bytes (without the host-only ensemble member)."""

def load(source: Union[str, "os.PathLike[str]", Mapping[str, Any], bytes]) -> Scenario:
    """A scenario from a path, JSON text (a str starting with ``{``), a dict or postcard bytes."""

def preset_paper(
    prior: str = "bumps", beta: float = 0.1, grid: int = 101, steps: int = 300, geography: Optional[str] = None
) -> Scenario:
    """The paper's example: ``grid x grid`` points over [0, 100]^2, K = F = steps, two camera
    vehicles from (0, 0), prior ``"uniform"``, ``"bumps"`` or ``"sum"``, arc initial controls.
    Every preset's ``geography`` (``"local"`` or ``"utm"``) places the grid over Monterey Bay
    (200 m per unit, 60 s per step) for :func:`export`."""

def preset_fleet(grid: int = 61, steps: int = 150, geography: Optional[str] = None) -> Scenario:
    """A mixed fleet: two camera drones returning to base, a probe boat, four buoys."""

def preset_mission(growing: bool = False, grid: int = 51, steps: int = 50, geography: Optional[str] = None) -> Scenario:
    """The paper's field and fleet sized for :func:`mission` (``growing``: logistic growth)."""

def preset_targeting(grid: int = 41, steps: int = 60, members: int = 32, geography: Optional[str] = None) -> Scenario:
    """A field carried by a current toward a target box, with a built-in ensemble."""

class Evaluation:
    """J and its gradient at one set of controls."""

    precision: str
    """``"f32"`` or ``"f64"``."""
    cost: float
    """J = trace_term + effort_term."""
    trace_term: float
    """trace(T P_F)."""
    effort_term: float
    """Sum of 1/2 u^T Qu u."""
    gradient: FloatArray
    """dJ/du, ``(vehicles, steps, components)``."""

def evaluate(
    scenario: Scenario, controls: Optional[ArrayLike] = None, precision: str = "f64", threads: int = 1
) -> Evaluation:
    """J, its terms and dJ/du at ``controls`` ``(vehicles, steps, components)`` (default: the
    scenario's initial controls). Same bits for any ``threads``. Releases the GIL."""

def waypoints(scenario: Scenario, controls: Optional[ArrayLike] = None, precision: str = "f64") -> FloatArray:
    """Positions ``(vehicles, steps + 1, 2)`` under ``controls`` (default: the initial ones)."""

class Plan:
    """A plan and how the search went."""

    precision: str
    controls: FloatArray
    """Best controls, ``(vehicles, steps, components)``."""
    waypoints: FloatArray
    """``(vehicles, steps + 1, 2)`` under the plan."""
    initial_waypoints: FloatArray
    """``(vehicles, steps + 1, 2)`` under the initial controls."""
    cost: float
    trace_term: float
    effort_term: float
    initial_cost: float
    status: str
    """``converged_gradient``, ``converged_relative_decrease``, ``iteration_limit``,
    ``evaluation_limit``, ``budget`` or ``line_search_failed``."""
    iterations: int
    evaluations: int
    history: FloatArray
    """J at the start and after every iteration, ``(iterations + 1,)``."""
    p0: FloatArray
    """Prior variance ``(ny, nx)`` (ensemble: its spread)."""
    forecast: FloatArray
    """Forecast variance under the plan, ``(ny, nx)``."""
    sensitivity: Optional[FloatArray]
    """Ensemble scenarios: -dJ/drho at step 1, ``(ny, nx)``; otherwise None."""
    lanes: int
    """Sweep lanes B used (with the precision and ``pairs``, what the bits depend on)."""
    pairs: int
    """L-BFGS pairs kept."""

def plan(
    scenario: Scenario,
    precision: str = "f32",
    max_iters: Optional[int] = None,
    time_limit: Optional[float] = None,
    threads: int = 1,
    lanes: int = 8,
    pairs: int = 20,
) -> Plan:
    """Plans from the initial controls as ``dao-host plan`` does (``lanes`` 1, 2, 4 or 8 and
    ``pairs`` 1 to 20 set the bits, as ``--lanes`` and ``--pairs``; dao-core's ``Planner`` and
    the firmware use 4 and 8). Releases the GIL."""

def export(
    scenario: Scenario,
    controls: Optional[ArrayLike] = None,
    formats: Optional[Sequence[str]] = None,
    every: Optional[int] = None,
    tolerance: float = 1.0,
    out: Optional[Union[str, os.PathLike]] = None,
) -> Dict[str, str]:
    """The plan as files a ground station loads, ``{name: text}``: ``vehicle-I.plan``
    (QGroundControl), ``vehicle-I.waypoints`` (``QGC WPL 110``), ``plan.geojson``; ``formats``
    among ``"qgc"``, ``"wpl"``, ``"geojson"``; waypoints every ``every``th step or within
    ``tolerance`` metres in time; with ``out``, also written there together. Needs the
    scenario's ``geography``."""

class StrategyRuns:
    """Every seed's run of one strategy."""

    name: str
    seeds: List[int]
    columns: List[str]
    """Names of the last axis of ``rows``."""
    rows: FloatArray
    """``(seeds, T + 1, 9)``: step, weighted_variance, weighted_rmse, consistency,
    within_two_sigma, effort, replan_evaluations, physical_effort, grid_rmse (in an ensemble
    mission, of the forecast F - K steps ahead)."""
    paths: FloatArray
    """Executed positions ``(seeds, vehicles, T + 1, 2)``."""
    final_error: FloatArray
    """|estimate - truth| at the end, ``(seeds, ny, nx)``."""
    @property
    def replans(self) -> List[List[Dict[str, Any]]]:
        """Per seed, every plan made (step, horizon, evaluations, status, predicted_trace,
        predicted_effort, seconds), fresh lists of fresh dicts."""

class Mission:
    """A simulated mission."""

    strategies: List[str]
    @property
    def runs(self) -> Dict[str, StrategyRuns]:
        """The runs by name, in the order of ``strategies`` (a fresh dict)."""
    @property
    def summary(self) -> Dict[str, Any]:
        """``dao-host mission``'s summary.json as a dict (a fresh one)."""
    seconds: float

class Live:
    """A live DAO mission over a diagonal scenario, driven step by step with real measurements
    (float64): at step ``s``, ``replan()`` (optional), ``controls()`` (send them), then
    ``assimilate(time, measurements)`` with what came back for step ``s + 1``. A log of a
    simulated ``dao-host mission`` run replays it bit for bit. It stays on the thread that made
    it; its replans run there, holding the GIL."""

    def __init__(
        self,
        scenario: Scenario,
        steps: Optional[int] = None,
        replan_every: Optional[int] = None,
        evals: int = 40,
        budget: Optional[float] = None,
        verification: str = "rolling",
        plan_threads: int = 1,
    ) -> None: ...
    @property
    def step(self) -> int:
        """The present mission step (steps closed so far)."""
    @property
    def steps(self) -> int:
        """The mission's length T in steps."""
    @property
    def time(self) -> float:
        """Seconds since the start with a ``geography`` member, else the step."""
    def replan(self, evals: Optional[int] = None, budget: Optional[float] = None) -> Dict[str, Any]:
        """Plans now (step, horizon, evaluations, status, predicted_trace, predicted_effort,
        seconds); later replans keep the budget given."""
    def controls(self) -> List[Optional[FloatArray]]:
        """This step's control per vehicle (None: lost); replans first when due."""
    def waypoints(self, lat_lon: bool = False) -> List[FloatArray]:
        """Every vehicle's predicted positions ``(k, 2)`` under the present plan from this step
        on, grid units or (``lat_lon``) degrees."""
    def assimilate(self, time: float, measurements: Sequence[Dict[str, Any]]) -> None:
        """Closes the step: items ``{"sensor": "vehicle-I" | "fixed-K", "position": (x, y) |
        "lat_lon": (lat, lon), "values": per cell (optional: without it, a fix),
        "noise": per cell (optional, checked against the sensor model)}``. Nothing changes on
        error."""
    def lose(self, vehicle: int) -> None:
        """Reports a vehicle lost; the next step replans without it."""
    @property
    def estimate(self) -> FloatArray:
        """The filter's estimate ``(ny, nx)``."""
    @property
    def variance(self) -> FloatArray:
        """The filter's variance ``(ny, nx)``."""
    @property
    def weighted_variance(self) -> float:
        """``sum_j t_j p_j`` now."""
    @property
    def positions(self) -> FloatArray:
        """Every vehicle's position now ``(vehicles, 2)``."""

def mission(
    scenario: Scenario,
    steps: Optional[int] = None,
    replan_every: Optional[int] = None,
    evals: int = 40,
    budget: Optional[float] = None,
    current: Tuple[float, float] = (0.0, 0.0),
    current_walk: float = 0.0,
    current_error: Tuple[float, float] = (0.0, 0.0),
    current_error_walk: float = 0.0,
    seeds: int = 10,
    seed: int = 0,
    lose_vehicle: Optional[Tuple[int, int]] = None,
    strategies: Optional[Sequence[str]] = None,
    effort_scales: Optional[Sequence[float]] = None,
    lawnmower_passes: Optional[Sequence[float]] = None,
    greedy_speeds: Optional[Sequence[float]] = None,
    verification: str = "rolling",
    precision: str = "f64",
    threads: int = 1,
    plan_threads: int = 1,
) -> Mission:
    """Simulates the adaptive mission (DAO replanning with a rolling or a shrinking horizon,
    the open-loop plan, the lawnmower, the greedy baseline), each strategy at every setting of
    its effort knob, as ``dao-host mission`` does, and returns its metrics (``summary`` has the
    equal-effort comparison). Releases the GIL."""
