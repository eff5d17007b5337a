# Scale-out on one Docker host: Redis (with a password), one API replica, two workers:
#   echo "REDIS_PASSWORD=$(openssl rand -hex 32)" > .env    # once; letters and digits keep the URLs simple
#   docker compose up --build --scale worker=4              # any number of workers
# The API is stateless: put several replicas behind a load balancer; any of them serves any job and stream.
# Workers on other machines join with REDIS_URL=redis://:<password>@<this host>:6379/0 once the redis
# service publishes its port (add `ports: ["6379:6379"]` below; README, "Scaling out").
x-redis-url: &redis-url "redis://:${REDIS_PASSWORD:?set REDIS_PASSWORD, e.g. in .env: openssl rand -hex 32}@redis:6379/0"

services:
  redis:
    image: redis:7-alpine
    # redis-server first, so that the image's entrypoint runs it as the redis user, not root
    command: ["redis-server", "--appendonly", "yes", "--save", "60", "1", "--requirepass", "${REDIS_PASSWORD:?set REDIS_PASSWORD}"]
    environment:
      REDISCLI_AUTH: ${REDIS_PASSWORD:?set REDIS_PASSWORD}   # redis-cli (the health check) reads it too
    volumes: ["redis-data:/data"]
    healthcheck:
      test: ["CMD", "redis-cli", "ping"]
      interval: 5s
      timeout: 3s
      retries: 10

  api:
    build: .
    image: syncpin:latest
    environment:
      REDIS_URL: *redis-url
      WORKERS: "0"            # workers run in their own containers
      POOL_WORKERS: "2"       # engine processes for /v1/analyses and /v1/msf
    ports: ["8000:8000"]
    depends_on:
      redis: {condition: service_healthy}

  worker:
    image: syncpin:latest
    command: ["python", "-m", "service.worker"]
    environment:
      REDIS_URL: *redis-url
      SYNCPIN_ROLE: worker    # the HEALTHCHECK then watches the heartbeat file
    volumes: ["kernels:/data"]  # numba's compiled kernels survive restarts (shared by the replicas)
    depends_on:
      redis: {condition: service_healthy}
      api: {condition: service_started}
    deploy:
      replicas: 2             # the default; `--scale worker=N` sets another number
    stop_grace_period: 15s    # SIGTERM: the running task is handed back to the queue

volumes:
  redis-data:
  kernels:
