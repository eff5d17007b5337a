"""``python -m service.openapi``: print the OpenAPI document of the app as YAML (committed as openapi.yaml;
a test fails when they drift)."""
from __future__ import annotations

import sys

import yaml


def document() -> dict:
    from service.app import create_app
    from service.settings import Settings

    return create_app(Settings(redis_url="redis://unused")).openapi()


def render() -> str:
    return yaml.safe_dump(document(), sort_keys=False, allow_unicode=True, width=100)


def main() -> None:
    sys.stdout.write(render())


if __name__ == "__main__":
    main()
