"""The syncpin clients: :class:`Client` (sync) and :class:`AsyncClient`, with the same methods.

Keyword arguments are named as the wire fields of :mod:`syncpin.wire`; each also takes a shorter spelling
(a number for ``stability`` means σ_c, ``"orbits"`` for a pattern, a list of clusters, ``"x->y"`` for Γ,
a number for ``control`` means η, numpy arrays and networkx graphs for ``network``).
Responses are the typed wire models of :mod:`syncpin.wire`, the same classes the service validates with.
"""

from __future__ import annotations

from typing import Any, Sequence

import httpx

from . import wire
from ._requests import analysis_request, msf_request, patterns_request, simulation_request, thresholds_request
from ._transport import AsyncTransport, RetryPolicy, SyncTransport
from .jobs import AsyncJob, Job

__all__ = ["Client", "AsyncClient", "RetryPolicy"]

#: MSF runs integrate a tangent flow for every σ on the grid: give them longer than plain requests.
MSF_TIMEOUT = 600.0
THRESHOLDS_TIMEOUT = 600.0  # integrations of the quotient and its blocks: minutes on a big network


def _state_of(model: Any, catalogue: dict[str, list[str]] | None) -> list[str] | None:
    """The model's state names, for reading coupling strings such as "x->y"."""
    if isinstance(model, dict):
        if model.get("state"):
            return list(model["state"])
        name = model.get("name")
    elif isinstance(model, str):
        name = model
    else:
        name = getattr(model, "name", None)
        if getattr(model, "state", None):
            return list(model.state)
    if catalogue and name in catalogue:
        return catalogue[name]
    return None


def _list_path(status: str | None, limit: int, cursor: str | None) -> str:
    from urllib.parse import urlencode

    query = {"limit": limit, **({"status": status} if status else {}), **({"cursor": cursor} if cursor else {})}
    return "/v1/simulations?" + urlencode(query)


class Client:
    """Synchronous client of the syncpin service.

    ``base_url`` defaults to ``$SYNCPIN_URL`` or ``http://127.0.0.1:8000``. ``timeout`` (seconds) bounds
    each request (connect: at most 10 s); ``retry`` sets the backoff of 429/503 and connection failures
    (a 504, a computation that ran out of the service's time limit, is never retried). ``api_key``
    defaults to ``$SYNCPIN_API_KEY`` and is sent as ``Authorization: Bearer <key>`` (not when you pass
    your own ``http_client``: set the header there).
    Use as a context manager, or call :meth:`close`.
    """

    def __init__(self, base_url: str | None = None, *, timeout: float | httpx.Timeout | None = 60.0,
                 retry: RetryPolicy | None = None, headers: dict[str, str] | None = None,
                 http_client: httpx.Client | None = None, api_key: str | None = None) -> None:
        self._transport = SyncTransport(base_url, timeout, retry or RetryPolicy(), headers, http_client, api_key)
        self._catalogue: dict[str, list[str]] | None = None

    @property
    def base_url(self) -> str:
        return self._transport.base_url

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def close(self) -> None:
        self._transport.close()

    # -- service -------------------------------------------------------------------------------------

    def health(self) -> wire.Health:
        """``GET /healthz``: the process is up."""
        return wire.Health.model_validate(self._transport.request("GET", "/healthz"))

    def ready(self) -> wire.Health:
        """``GET /readyz``: Redis and workers answer (503, retried, then :class:`ServiceUnavailable`)."""
        return wire.Health.model_validate(self._transport.request("GET", "/readyz"))

    def models(self) -> list[wire.ModelInfo]:
        """``GET /v1/models``: the built-in node models with their state, parameters and defaults."""
        body = self._transport.request("GET", "/v1/models")
        models = wire.ModelsResponse.model_validate(body if isinstance(body, dict) else {"models": body}).models
        self._catalogue = {m.name: list(m.state) for m in models}
        return models

    def _state(self, model: Any, coupling: Any) -> list[str] | None:
        if isinstance(coupling, str) and self._catalogue is None and not (isinstance(model, dict) and model.get("state")):
            try:
                self.models()
            except Exception:  # the default x, y, z still reads most coupling strings
                self._catalogue = {}
        return _state_of(model, self._catalogue)

    # -- analysis ------------------------------------------------------------------------------------

    def analyze(self, network: Any, pattern: Any = None, stability: Any = None, epsilon: float | None = None,
                *, timeout: float | None = None) -> wire.Analysis:
        """``POST /v1/analyses``: symmetry, clusters, control network and thresholds (paper Secs. II-III).

        Returns clusters, ``control_matrix`` C (eq. 2), ``transverse_blocks`` (the actual block structure
        of B, erratum 8 of docs/paper-notes.md),
        the spectra of D and C, λ_min, |λ^s_2|, structural stability, the uncontrolled
        ε window, ``eta_induce`` (eq. 12), ``eta_control`` (eq. 13) and per-block η (eq. 29). Thresholds
        need ``stability`` and ``epsilon``.
        """
        body = analysis_request(network, pattern, stability, epsilon)
        return wire.Analysis.model_validate(
            self._transport.request("POST", "/v1/analyses", json=body, idempotent=True, timeout=timeout))

    def patterns(self, network: Any, stability: Any = None, epsilon: float | None = None, *, limit: int = 10,
                 cursor: str | None = None, factors: Sequence[int] | None = None,
                 timeout: float | None = None) -> wire.PatternsResponse:
        """``POST /v1/patterns``: each factor of Aut with its symmetry-induced patterns, ranked by
        ``eta_induce`` (eq. 12) then the number of controllers; ``limit`` per factor. Pass the response's
        ``next_cursor`` as ``cursor`` for the next page (None: nothing more)."""
        body = patterns_request(network, stability, epsilon, limit, cursor, factors)
        return wire.PatternsResponse.model_validate(
            self._transport.request("POST", "/v1/patterns", json=body, idempotent=True, timeout=timeout))

    def msf(self, model: Any, coupling: Any, sigma_range: Sequence[float] | None = None,
            num_points: int | None = None, t_transient: float | None = None, t_measure: float | None = None,
            seed: int | None = None, *, timeout: float | None = MSF_TIMEOUT) -> wire.MSFResult:
        """``POST /v1/msf``: the master stability function Λ(σ) of eq. (10), its stable intervals and σ_c."""
        body = msf_request(model, coupling, self._state(model, coupling), sigma_range=sigma_range,
                           num_points=num_points, t_transient=t_transient, t_measure=t_measure, seed=seed)
        return wire.MSFResult.model_validate(
            self._transport.request("POST", "/v1/msf", json=body, idempotent=True, timeout=timeout))

    def thresholds(self, network: Any, model: Any, coupling: Any, epsilon: float, pattern: Any = None,
                   stability: Any = None, *, eta_max: float | None = None, t_transient: float | None = None,
                   t_measure: float | None = None, seed: int | None = None, decay_rate: float | None = None,
                   clusters: Sequence[int] | None = None, seeds: Sequence[int] | None = None,
                   tolerance: float | None = None, run_transient: float | None = None,
                   run_measure: float | None = None, lock_transient: float | None = None,
                   timeout: float | None = THRESHOLDS_TIMEOUT) -> wire.ThresholdsResult:
        """``POST /v1/thresholds``: η_induce, η_control and per-cluster η where the largest Lyapunov exponents
        along the pinned quotient trajectory cross 0 (with error bars; η_control also needs the pinned quotient
        to reach its controllers, η_induce the bursts to die out, both read after ``lock_transient``),
        ``finite_time`` (what a run with transient ``run_transient``, measuring window ``run_measure`` and lock
        ``tolerance`` measures) and ``paper`` (eqs. 12, 13, 29). ``seeds``: the random starts averaged over
        (default eight); ``clusters``: partial control, only those clusters pinned."""
        body = thresholds_request(network, model, coupling, epsilon, pattern=pattern, stability=stability,
                                  state=self._state(model, coupling), eta_max=eta_max, t_transient=t_transient,
                                  t_measure=t_measure, seed=seed, decay_rate=decay_rate, clusters=clusters,
                                  seeds=seeds, tolerance=tolerance, run_transient=run_transient,
                                  run_measure=run_measure, lock_transient=lock_transient)
        return wire.ThresholdsResult.model_validate(
            self._transport.request("POST", "/v1/thresholds", json=body, idempotent=True, timeout=timeout))

    # -- simulation ----------------------------------------------------------------------------------

    def simulate(self, network: Any, model: Any, coupling: Any, epsilon: float, pattern: Any = None,
                 control: Any = None, sweep: Any = None, stability: Any = None, *,
                 t_transient: float | None = None, t_measure: float | None = None, dt: float | None = None,
                 sample_every: float | None = None, seed: int | None = None, noise: float | None = None,
                 mismatch: float | None = None, seeds: Sequence[int] | None = None,
                 tolerance: float | None = None) -> Job:
        """``POST /v1/simulations``: queue a verification run of the enlarged network (eqs. 3-4).

        ``control={"eta": η}`` (or a number) pins each cluster to its controller; ``sweep={"parameter":
        "eta"|"epsilon", "values": [...]}`` repeats the run per value, each giving one ``point`` event, and
        the ``result`` event carries the measured thresholds (and, with ``stability``, the predicted ones,
        eqs. 12-13). ``seeds=[...]`` runs the sweep once per seed (points carry ``seed``; the thresholds are
        the median with ``spread``); ``tolerance`` replaces the relative lock tolerance. Returns a
        :class:`Job` at once.
        """
        body = simulation_request(
            network, model, coupling, epsilon, pattern=pattern, control=control, sweep=sweep,
            stability=stability, state=self._state(model, coupling), t_transient=t_transient,
            t_measure=t_measure, dt=dt, sample_every=sample_every, seed=seed, noise=noise, mismatch=mismatch,
            seeds=None if seeds is None else list(seeds), tolerance=tolerance)
        created = wire.SimulationCreated.model_validate(
            self._transport.request("POST", "/v1/simulations", json=body, idempotent=False))
        return Job(self, created.id, created.links)

    def job(self, id: str) -> Job:
        """A handle on an existing simulation (no request is made)."""
        return Job(self, id)

    def simulations(self, status: str | None = None, limit: int = 20,
                    cursor: str | None = None) -> wire.SimulationList:
        """``GET /v1/simulations``: one page of jobs, newest first (with API keys: yours only). Pass the
        page's ``next_cursor`` as ``cursor`` for the next one."""
        return wire.SimulationList.model_validate(self._transport.request("GET", _list_path(status, limit, cursor)))


class AsyncClient:
    """Asynchronous client of the syncpin service; same methods as :class:`Client`, awaitable."""

    def __init__(self, base_url: str | None = None, *, timeout: float | httpx.Timeout | None = 60.0,
                 retry: RetryPolicy | None = None, headers: dict[str, str] | None = None,
                 http_client: httpx.AsyncClient | None = None, api_key: str | None = None) -> None:
        self._transport = AsyncTransport(base_url, timeout, retry or RetryPolicy(), headers, http_client, api_key)
        self._catalogue: dict[str, list[str]] | None = None

    @property
    def base_url(self) -> str:
        return self._transport.base_url

    async def __aenter__(self) -> "AsyncClient":
        return self

    async def __aexit__(self, *exc: Any) -> None:
        await self.aclose()

    async def aclose(self) -> None:
        await self._transport.aclose()

    async def health(self) -> wire.Health:
        return wire.Health.model_validate(await self._transport.request("GET", "/healthz"))

    async def ready(self) -> wire.Health:
        return wire.Health.model_validate(await self._transport.request("GET", "/readyz"))

    async def models(self) -> list[wire.ModelInfo]:
        body = await self._transport.request("GET", "/v1/models")
        models = wire.ModelsResponse.model_validate(body if isinstance(body, dict) else {"models": body}).models
        self._catalogue = {m.name: list(m.state) for m in models}
        return models

    async def _state(self, model: Any, coupling: Any) -> list[str] | None:
        if isinstance(coupling, str) and self._catalogue is None and not (isinstance(model, dict) and model.get("state")):
            try:
                await self.models()
            except Exception:
                self._catalogue = {}
        return _state_of(model, self._catalogue)

    async def analyze(self, network: Any, pattern: Any = None, stability: Any = None,
                      epsilon: float | None = None, *, timeout: float | None = None) -> wire.Analysis:
        body = analysis_request(network, pattern, stability, epsilon)
        return wire.Analysis.model_validate(
            await self._transport.request("POST", "/v1/analyses", json=body, idempotent=True, timeout=timeout))

    async def patterns(self, network: Any, stability: Any = None, epsilon: float | None = None, *,
                       limit: int = 10, cursor: str | None = None, factors: Sequence[int] | None = None,
                       timeout: float | None = None) -> wire.PatternsResponse:
        body = patterns_request(network, stability, epsilon, limit, cursor, factors)
        return wire.PatternsResponse.model_validate(
            await self._transport.request("POST", "/v1/patterns", json=body, idempotent=True, timeout=timeout))

    async def msf(self, model: Any, coupling: Any, sigma_range: Sequence[float] | None = None,
                  num_points: int | None = None, t_transient: float | None = None,
                  t_measure: float | None = None, seed: int | None = None, *,
                  timeout: float | None = MSF_TIMEOUT) -> wire.MSFResult:
        body = msf_request(model, coupling, await self._state(model, coupling), sigma_range=sigma_range,
                           num_points=num_points, t_transient=t_transient, t_measure=t_measure, seed=seed)
        return wire.MSFResult.model_validate(
            await self._transport.request("POST", "/v1/msf", json=body, idempotent=True, timeout=timeout))

    async def thresholds(self, network: Any, model: Any, coupling: Any, epsilon: float, pattern: Any = None,
                         stability: Any = None, *, eta_max: float | None = None, t_transient: float | None = None,
                         t_measure: float | None = None, seed: int | None = None,
                         decay_rate: float | None = None, clusters: Sequence[int] | None = None,
                         seeds: Sequence[int] | None = None, tolerance: float | None = None,
                         run_transient: float | None = None, run_measure: float | None = None,
                         lock_transient: float | None = None,
                         timeout: float | None = THRESHOLDS_TIMEOUT) -> wire.ThresholdsResult:
        body = thresholds_request(network, model, coupling, epsilon, pattern=pattern, stability=stability,
                                  state=await self._state(model, coupling), eta_max=eta_max, seeds=seeds,
                                  tolerance=tolerance, run_transient=run_transient, run_measure=run_measure,
                                  lock_transient=lock_transient, t_transient=t_transient, t_measure=t_measure, seed=seed, decay_rate=decay_rate,
                                  clusters=clusters)
        return wire.ThresholdsResult.model_validate(
            await self._transport.request("POST", "/v1/thresholds", json=body, idempotent=True, timeout=timeout))

    async def simulate(self, network: Any, model: Any, coupling: Any, epsilon: float, pattern: Any = None,
                       control: Any = None, sweep: Any = None, stability: Any = None, *,
                       t_transient: float | None = None, t_measure: float | None = None,
                       dt: float | None = None, sample_every: float | None = None, seed: int | None = None,
                       noise: float | None = None, mismatch: float | None = None,
                       seeds: Sequence[int] | None = None, tolerance: float | None = None) -> AsyncJob:
        body = simulation_request(
            network, model, coupling, epsilon, pattern=pattern, control=control, sweep=sweep,
            stability=stability, state=await self._state(model, coupling), t_transient=t_transient,
            t_measure=t_measure, dt=dt, sample_every=sample_every, seed=seed, noise=noise, mismatch=mismatch,
            seeds=None if seeds is None else list(seeds), tolerance=tolerance)
        created = wire.SimulationCreated.model_validate(
            await self._transport.request("POST", "/v1/simulations", json=body, idempotent=False))
        return AsyncJob(self, created.id, created.links)

    def job(self, id: str) -> AsyncJob:
        return AsyncJob(self, id)

    async def simulations(self, status: str | None = None, limit: int = 20,
                          cursor: str | None = None) -> wire.SimulationList:
        return wire.SimulationList.model_validate(
            await self._transport.request("GET", _list_path(status, limit, cursor)))
