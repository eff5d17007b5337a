"""The web app at ``/`` and the API docs at ``/docs`` (Swagger UI) and ``/redoc`` (ReDoc), all from files in
the installed packages: no CDN, no build step.

The app is hand-written HTML, CSS and JavaScript with SVG drawing (``service/web/``), served as static files;
it calls the public ``/v1`` API like any client. The Swagger UI and ReDoc bundles come from the pinned
``fastapi-offline`` package (its ``static/`` folder), so the docs render on a machine with no network (ReDoc's
with the address of its footer logo made local).
``/app/examples/{name}`` gives the page the paper's example networks (engine.examples) with the inputs of
their worked examples (service.inputs.example_network), for ``/?example=nepal`` and ``/?example=six-node``."""
from __future__ import annotations

import functools
from pathlib import Path

from fastapi import APIRouter, FastAPI
from fastapi.openapi.docs import get_redoc_html, get_swagger_ui_html
from fastapi.responses import FileResponse, JSONResponse, Response
from fastapi.staticfiles import StaticFiles

WEB_DIR = Path(__file__).resolve().parent.parent / "web"

router = APIRouter(include_in_schema=False)

#: Lorenz, x drives y (Gamma with the single entry (2, 1)), as in the paper's Sec. IV.
X_TO_Y = [[0, 0, 0], [1, 0, 0], [0, 0, 0]]

#: The worked examples: the network's builder and the inputs of the paper's figure. sigma_c = 8.3 is the
#: paper's MSF threshold for Lorenz x->y (Sec. IV).
EXAMPLES = {
    "six-node": {"builder": "six_node_network", "title": "6-node network of Fig. 3(a)",
                 "pattern": {"kind": "clusters", "clusters": [[0], [1, 5], [2, 4], [3]]},
                 "sigma_c": 8.3, "epsilon": 1.0, "sweep": {"parameter": "eta", "from": 0, "to": 12, "num": 13}},
    # the README's S3 experiment (engine.examples.S3_EXPERIMENT; tests/engine/test_readme_numbers.py keeps them
    # equal): its measured thresholds, shown after "Run sweep", are the README's
    "six-node-s3": {"builder": "six_node_network", "title": "6-node network, pattern S3 (Fig. 3(f); the README's sweep)",
                    "pattern": {"kind": "clusters", "clusters": [[0, 3], [1, 4], [2, 5]]},
                    "sigma_c": 8.3, "epsilon": 1.0,
                    "sweep": {"parameter": "eta", "from": 0.0, "to": 14.0, "num": 57, "seeds": [0, 1, 2, 3, 4],
                              "t_transient": 100.0, "t_measure": 500.0}},
    "nepal": {"builder": "nepal_network", "title": "Nepal power grid of Sec. IV.B (Fig. 4)",
              "pattern": {"kind": "orbits"}, "sigma_c": 8.3, "epsilon": 0.3,
              "sweep": {"parameter": "eta", "from": 0, "to": 30, "num": 16}},
}


def example(name: str) -> dict | None:
    """The example's network (``{num_nodes, edges}``) and inputs, or None for an unknown name."""
    spec = EXAMPLES.get(name)
    if spec is None:
        return None
    from service.inputs import example_network

    out = {k: v for k, v in spec.items() if k != "builder"}
    out.update(name=name, network=example_network(spec["builder"]), model={"name": "lorenz"}, coupling=X_TO_Y)
    return out


@router.get("/")
async def index():
    return FileResponse(WEB_DIR / "index.html", media_type="text/html")


@router.get("/app/examples")
async def list_examples():
    return {"examples": [{"name": k, "title": v["title"]} for k, v in EXAMPLES.items()]}


@router.get("/app/examples/{name}")
async def get_example(name: str):
    out = example(name)
    if out is None:
        return JSONResponse({"detail": f"unknown example {name!r}; one of {sorted(EXAMPLES)}"}, status_code=404)
    return out


def _docs_dir() -> Path:
    import fastapi_offline

    return Path(fastapi_offline.__file__).resolve().parent / "static"


@router.get("/docs")
async def swagger_ui():
    return get_swagger_ui_html(openapi_url="/openapi.json", title="syncpin API",
                               swagger_js_url="/static/apidocs/swagger-ui-bundle.js",
                               swagger_css_url="/static/apidocs/swagger-ui.css",
                               swagger_favicon_url="/static/apidocs/favicon.png",
                               swagger_ui_parameters={"validatorUrl": None})


#: The one address ReDoc's bundle loads by itself (its "by Redocly" footer logo), and what it is served as here.
REDOC_LOGO = ("https://cdn.redoc.ly/redoc/logo-mini.svg", "/static/apidocs/favicon.png")


@functools.lru_cache(maxsize=1)
def _redoc_bundle() -> bytes:
    """fastapi-offline's ReDoc bundle with its footer logo pointed at a local file: the page then makes no
    request to another origin (tests/web checks that)."""
    text = (_docs_dir() / "redoc.standalone.js").read_text(encoding="utf-8")
    return text.replace(f'"{REDOC_LOGO[0]}"', f'"{REDOC_LOGO[1]}"').encode()


@router.get("/app/redoc.standalone.js")
async def redoc_bundle():
    return Response(_redoc_bundle(), media_type="text/javascript")


@router.get("/redoc")
async def redoc():
    return get_redoc_html(openapi_url="/openapi.json", title="syncpin API",
                          redoc_js_url="/app/redoc.standalone.js",
                          redoc_favicon_url="/static/apidocs/favicon.png", with_google_fonts=False)


def install(app: FastAPI) -> None:
    """Mount the app's and the docs' static files and add the page routes."""
    app.mount("/static/apidocs", StaticFiles(directory=_docs_dir()), name="apidocs")
    app.mount("/static/app", StaticFiles(directory=WEB_DIR), name="app")
    app.include_router(router)
