"""syncpin service: the stateless HTTP API over the engine, the Redis queue and the workers (docs/architecture.md)."""
