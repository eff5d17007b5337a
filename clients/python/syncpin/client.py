"""The syncpin clients: :class:`Client` (sync) and :class:`AsyncClient`, with the same methods.

Keyword arguments are named as the wire fields of :mod:`syncpin.wire`; each also takes a shorter spelling
(a number for ``stability`` means σ_c, ``"orbits"`` for a pattern, a list of clusters, ``"x->y"`` for Γ,
a number for ``control`` means η, numpy arrays and networkx graphs for ``network``).
Responses are the typed wire models of :mod:`syncpin.wire`, the same classes the service validates with.

How the two clients share their code: every API call is written once, in :class:`BaseClient`, as a *call
builder* ``_name`` -- the public method's signature and docstring, returning a
:class:`syncpin._protocol.Call` (what to send, how to read the answer) without doing any I/O.
:class:`Client` and :class:`AsyncClient` each carry a call out in one method, ``_call`` (blocking or
awaited); their public methods are made from the builders listed in :data:`BaseClient.CALLS`
(:func:`_blocking`, :func:`_awaitable`), with the builder's signature and docstring. A new call is one
builder and one name in that list.
"""

from __future__ import annotations

import contextlib
import functools
import inspect
import typing
from typing import Any, Callable, Sequence, TypeVar
from urllib.parse import urlencode

import httpx

from . import wire
from ._protocol import Call
from ._requests import analysis_request, msf_request, patterns_request, simulation_request, thresholds_request
from ._transport import AsyncTransport, RetryPolicy, SyncTransport
from .jobs import AsyncJob, Job

__all__ = ["Client", "AsyncClient", "RetryPolicy"]

T = TypeVar("T")

#: MSF runs integrate a tangent flow for every σ on the grid: give them longer than plain requests.
MSF_TIMEOUT = 600.0
THRESHOLDS_TIMEOUT = 600.0  # integrations of the quotient and its blocks: minutes on a big network


class BaseClient:
    """What :class:`Client` and :class:`AsyncClient` share: the constructor and the call builders.

    ``base_url`` defaults to ``$SYNCPIN_URL`` or ``http://127.0.0.1:8000``. ``timeout`` (seconds) bounds
    each request (connect: at most 10 s); ``retry`` sets the backoff of 429/503 and connection failures
    (a 504, a computation that ran out of the service's time limit, is never retried). ``api_key``
    defaults to ``$SYNCPIN_API_KEY`` and is sent as ``Authorization: Bearer <key>`` (not when you pass
    your own ``http_client``, an ``httpx.Client`` for :class:`Client` and an ``httpx.AsyncClient`` for
    :class:`AsyncClient`: set the header there).
    """

    _transport_type: type  # each client's transport (_transport.py) and job handle (jobs.py)
    _job_type: type

    def __init__(self, base_url: str | None = None, *, timeout: float | httpx.Timeout | None = 60.0,
                 retry: RetryPolicy | None = None, headers: dict[str, str] | None = None,
                 http_client: httpx.Client | httpx.AsyncClient | None = None, api_key: str | None = None) -> None:
        self._transport = self._transport_type(base_url, timeout, retry or RetryPolicy(), headers, http_client,
                                               api_key)
        self._catalogue: dict[str, list[str]] | None = None  # model name -> state names, from GET /v1/models

    #: the public methods, the same on both clients: ``name`` is made of the call builder ``_name``
    CALLS = ("health", "ready", "models", "analyze", "patterns", "msf", "thresholds", "simulate", "simulations")

    def __init_subclass__(cls, *, carry: Callable[..., Callable[..., Any]], **kwargs: Any) -> None:
        """Give the client class ``cls`` every method of :data:`CALLS`, carried out by ``carry``
        (:func:`_blocking` or :func:`_awaitable`); a call that answers with a job answers with ``cls``'s."""
        super().__init_subclass__(**kwargs)
        for name in BaseClient.CALLS:
            build = getattr(BaseClient, "_" + name)
            answer = typing.get_args(typing.get_type_hints(build)["return"])[0]
            setattr(cls, name, carry(build, cls._job_type if answer is Job else answer))

    @property
    def base_url(self) -> str:
        return self._transport.base_url

    def job(self, id: str) -> Any:
        """A handle on an existing simulation (no request is made)."""
        return self._job_type(self._transport, id)

    # -- the call builders: each public method's signature and docstring, no I/O ---------------------

    def _health(self) -> Call[wire.Health]:
        """``GET /healthz``: the process is up."""
        return Call("GET", "/healthz", wire.Health.model_validate)

    def _ready(self) -> Call[wire.Health]:
        """``GET /readyz``: Redis and workers answer (503, retried, then :class:`ServiceUnavailable`)."""
        return Call("GET", "/readyz", wire.Health.model_validate)

    def _models(self) -> Call[list[wire.ModelInfo]]:
        """``GET /v1/models``: the built-in node models with their state, parameters and defaults."""
        return Call("GET", "/v1/models", self._remember_models)

    def _remember_models(self, body: Any) -> list[wire.ModelInfo]:
        models = wire.ModelsResponse.model_validate(body if isinstance(body, dict) else {"models": body}).models
        self._catalogue = {m.name: list(m.state) for m in models}
        return models

    def _analyze(self, network: Any, pattern: Any = None, stability: Any = None, epsilon: float | None = None,
                 *, timeout: float | None = None) -> Call[wire.Analysis]:
        """``POST /v1/analyses``: symmetry, clusters, control network and thresholds (paper Secs. II-III).

        Returns clusters, ``control_matrix`` C (eq. 2), ``transverse_blocks`` (the actual block structure
        of B, erratum 8 of docs/paper-notes.md),
        the spectra of D and C, λ_min, |λ^s_2|, structural stability, the uncontrolled
        ε window, ``eta_induce`` (eq. 12), ``eta_control`` (eq. 13) and per-block η (eq. 29). Thresholds
        need ``stability`` and ``epsilon``.
        """
        return Call("POST", "/v1/analyses", wire.Analysis.model_validate, idempotent=True, timeout=timeout,
                    build=lambda state: analysis_request(network, pattern, stability, epsilon))

    def _patterns(self, network: Any, stability: Any = None, epsilon: float | None = None, *, limit: int = 10,
                  cursor: str | None = None, factors: Sequence[int] | None = None,
                  exclude: Sequence[str] | None = None, min_cluster_size: int | None = None,
                  timeout: float | None = None) -> Call[wire.PatternsResponse]:
        """``POST /v1/patterns``: each factor of Aut with its symmetry-induced patterns, ranked by
        ``eta_induce`` (eq. 12) then the number of controllers; ``limit`` per factor. Pass the response's
        ``next_cursor`` as ``cursor`` for the next page (None: nothing more). ``exclude`` (kinds among
        ``"twins"``, ``"leaves"``, ``"other"``) and ``min_cluster_size`` leave factors out (see
        ``Analysis.symmetry.summary`` for how many of each kind there are)."""
        return Call("POST", "/v1/patterns", wire.PatternsResponse.model_validate, idempotent=True, timeout=timeout,
                    build=lambda state: patterns_request(network, stability, epsilon, limit, cursor, factors,
                                                         exclude, min_cluster_size))

    def _msf(self, model: Any, coupling: Any, sigma_range: Sequence[float] | None = None,
             num_points: int | None = None, t_transient: float | None = None, t_measure: float | None = None,
             seed: int | None = None, *, timeout: float | None = MSF_TIMEOUT) -> Call[wire.MSFResult]:
        """``POST /v1/msf``: the master stability function Λ(σ) of eq. (10), its stable intervals and σ_c."""
        return Call("POST", "/v1/msf", wire.MSFResult.model_validate, idempotent=True, timeout=timeout,
                    model=model, coupling=coupling,
                    build=lambda state: msf_request(model, coupling, state, sigma_range=sigma_range,
                                                    num_points=num_points, t_transient=t_transient,
                                                    t_measure=t_measure, seed=seed))

    def _thresholds(self, network: Any, model: Any, coupling: Any, epsilon: float, pattern: Any = None,
                    stability: Any = None, *, eta_max: float | None = None, t_transient: float | None = None,
                    t_measure: float | None = None, seed: int | None = None, decay_rate: float | None = None,
                    clusters: Sequence[int] | None = None, seeds: Sequence[int] | None = None,
                    tolerance: float | None = None, run_transient: float | None = None,
                    run_measure: float | None = None, lock_transient: float | None = None,
                    timeout: float | None = THRESHOLDS_TIMEOUT) -> Call[wire.ThresholdsResult]:
        """``POST /v1/thresholds``: η_induce, η_control and per-cluster η where the largest Lyapunov exponents
        along the pinned quotient trajectory cross 0 (with error bars; η_control also needs the pinned quotient
        to reach its controllers, η_induce the bursts to die out, both read after ``lock_transient``),
        ``finite_time`` (what a run with transient ``run_transient``, measuring window ``run_measure`` and lock
        ``tolerance`` measures) and ``paper`` (eqs. 12, 13, 29). ``seeds``: the random starts averaged over
        (default eight); ``clusters``: partial control, only those clusters pinned."""
        return Call("POST", "/v1/thresholds", wire.ThresholdsResult.model_validate, idempotent=True,
                    timeout=timeout, model=model, coupling=coupling,
                    build=lambda state: thresholds_request(
                        network, model, coupling, epsilon, pattern=pattern, stability=stability, state=state,
                        eta_max=eta_max, t_transient=t_transient, t_measure=t_measure, seed=seed,
                        decay_rate=decay_rate, clusters=clusters, seeds=seeds, tolerance=tolerance,
                        run_transient=run_transient, run_measure=run_measure, lock_transient=lock_transient))

    def _simulate(self, network: Any, model: Any, coupling: Any, epsilon: float, pattern: Any = None,
                  control: Any = None, sweep: Any = None, stability: Any = None, *,
                  t_transient: float | None = None, t_measure: float | None = None, dt: float | None = None,
                  sample_every: float | None = None, seed: int | None = None, noise: float | None = None,
                  mismatch: float | None = None, seeds: Sequence[int] | None = None,
                  tolerance: float | None = None) -> Call[Job]:
        """``POST /v1/simulations``: queue a verification run of the enlarged network (eqs. 3-4).

        ``control={"eta": η}`` (or a number) pins each cluster to its controller; ``sweep={"parameter":
        "eta"|"epsilon", "values": [...]}`` repeats the run per value, each giving one ``point`` event, and
        the ``result`` event carries the measured thresholds (and, with ``stability``, the predicted ones,
        eqs. 12-13). ``seeds=[...]`` runs the sweep once per seed (points carry ``seed``; the thresholds are
        the median with ``spread``); ``tolerance`` replaces the relative lock tolerance. Returns a job
        handle (:class:`Job`, :class:`AsyncJob`) at once.
        """
        return Call("POST", "/v1/simulations", self._created_job, idempotent=False, model=model, coupling=coupling,
                    build=lambda state: simulation_request(
                        network, model, coupling, epsilon, pattern=pattern, control=control, sweep=sweep,
                        stability=stability, state=state, t_transient=t_transient, t_measure=t_measure, dt=dt,
                        sample_every=sample_every, seed=seed, noise=noise, mismatch=mismatch,
                        seeds=None if seeds is None else list(seeds), tolerance=tolerance))

    def _created_job(self, body: Any) -> Any:
        created = wire.SimulationCreated.model_validate(body)
        return self._job_type(self._transport, created.id, created.links)

    def _simulations(self, status: str | None = None, limit: int = 20,
                     cursor: str | None = None) -> Call[wire.SimulationList]:
        """``GET /v1/simulations``: one page of jobs, newest first (with API keys: yours only). Pass the
        page's ``next_cursor`` as ``cursor`` for the next one."""
        query = {"limit": limit, **({"status": status} if status else {}), **({"cursor": cursor} if cursor else {})}
        return Call("GET", "/v1/simulations?" + urlencode(query), wire.SimulationList.model_validate)


def _public(method: Callable[..., Any], build: Callable[..., Call[Any]], returns: Any) -> Callable[..., Any]:
    """``method`` dressed as the public method of the builder ``build``: its name (without the
    underscore), docstring and signature, returning ``returns``."""
    functools.update_wrapper(method, build)
    method.__name__ = method.__qualname__ = build.__name__.lstrip("_")
    method.__signature__ = inspect.signature(build).replace(return_annotation=returns)  # type: ignore[attr-defined]
    return method


def _blocking(build: Callable[..., Call[T]], returns: Any) -> Callable[..., T]:
    """The :class:`Client` method of the builder ``build``: build the call, carry it out, return its reading."""
    def method(self: Client, *args: Any, **kwargs: Any) -> T:
        return self._call(build(self, *args, **kwargs))
    return _public(method, build, returns)


def _awaitable(build: Callable[..., Call[T]], returns: Any) -> Callable[..., Any]:
    """The :class:`AsyncClient` method of the builder ``build``: the same, awaited."""
    async def method(self: AsyncClient, *args: Any, **kwargs: Any) -> T:
        return await self._call(build(self, *args, **kwargs))
    return _public(method, build, returns)


class Client(BaseClient, carry=_blocking):
    """Synchronous client of the syncpin service (arguments: :class:`BaseClient`).
    Use as a context manager, or call :meth:`close`.
    """

    _transport_type, _job_type = SyncTransport, Job

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def close(self) -> None:
        self._transport.close()

    def _call(self, call: Call[T]) -> T:
        if call.needs_catalogue(self._catalogue):
            self._catalogue = {}  # if the catalogue does not come, the default x, y, z read most couplings
            with contextlib.suppress(Exception):
                self.models()
        return call.read(self._transport.request(**call.request(self._catalogue)))


class AsyncClient(BaseClient, carry=_awaitable):
    """Asynchronous client of the syncpin service; the methods of :class:`Client`, awaitable.
    Use as an async context manager, or await :meth:`aclose`.
    """

    _transport_type, _job_type = AsyncTransport, AsyncJob

    async def __aenter__(self) -> "AsyncClient":
        return self

    async def __aexit__(self, *exc: Any) -> None:
        await self.aclose()

    async def aclose(self) -> None:
        await self._transport.aclose()

    async def _call(self, call: Call[T]) -> T:
        if call.needs_catalogue(self._catalogue):
            self._catalogue = {}
            with contextlib.suppress(Exception):
                await self.models()
        return call.read(await self._transport.request(**call.request(self._catalogue)))

