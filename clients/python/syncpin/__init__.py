"""syncpin: Python SDK of the syncpin service.

Analyse the symmetries and cluster patterns of a network, design the control network of Lin et al.,
"Controlling synchronous patterns in complex networks" (eq. 2), get its thresholds (eqs. 12, 13, 29) and
verify them by simulation (eqs. 3-4), all over HTTP.

    >>> import syncpin
    >>> with syncpin.Client("http://127.0.0.1:8000") as api:
    ...     a = api.analyze(network={"num_nodes": 3, "edges": [[0, 1], [1, 2]]}, stability=8.3, epsilon=1.0)
    ...     a.clusters, a.eta_induce

Requires httpx, httpx-sse and pydantic only; numpy arrays, scipy matrices, networkx graphs, pandapower nets
and Matrix Market / GraphML / GML files are accepted when those packages are present.
"""

from __future__ import annotations

from . import wire
from ._version import __version__
from ._network import (
    BUS_CLASSES,
    GridNetwork,
    from_adjacency,
    from_edges,
    from_networkx,
    from_pandapower,
    parse_edge_list,
    read_network,
    to_wire_network,
)
from ._requests import linspace, parse_coupling
from ._transport import DEFAULT_URL, RetryPolicy
from .client import AsyncClient, Client
from .errors import (
    APIError,
    BadRequest,
    ConnectionFailed,
    Conflict,
    FieldError,
    InvalidInput,
    JobCancelled,
    JobError,
    JobFailed,
    NotFound,
    RateLimited,
    Unauthorized,
    ServerError,
    ServiceUnavailable,
    SyncpinError,
    TimeLimitExceeded,
    Timeout,
    TransportError,
    ValidationError,
)
from .jobs import AsyncJob, Event, Job, sorted_points

__all__ = [
    "__version__", "wire", "Client", "AsyncClient", "Job", "AsyncJob", "Event", "RetryPolicy", "DEFAULT_URL",
    "from_edges", "from_adjacency", "from_networkx", "from_pandapower", "GridNetwork", "BUS_CLASSES", "read_network",
    "parse_edge_list", "to_wire_network",
    "parse_coupling", "linspace", "sorted_points",
    "SyncpinError", "FieldError", "APIError", "BadRequest", "NotFound", "Conflict", "ValidationError",
    "RateLimited", "ServerError", "ServiceUnavailable", "TransportError", "ConnectionFailed", "Timeout",
    "InvalidInput", "JobError", "JobFailed", "JobCancelled", "Unauthorized", "TimeLimitExceeded",
]
