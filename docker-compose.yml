# Scale-out on one host: Redis, one API replica, two workers (add more with --scale worker=N).
# The API is stateless: put several replicas behind a load balancer; any of them serves any job and stream.
services:
  redis:
    image: redis:7-alpine
    command: ["redis-server", "--appendonly", "yes", "--save", "60", "1"]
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
      REDIS_URL: redis://redis:6379/0
      WORKERS: "0"            # workers run in their own containers
      POOL_WORKERS: "2"       # engine processes for /v1/analyses and /v1/msf
    ports: ["8000:8000"]
    depends_on:
      redis: {condition: service_healthy}

  worker:
    image: syncpin:latest
    command: ["python", "-m", "service.worker"]
    environment:
      REDIS_URL: redis://redis:6379/0
      SYNCPIN_ROLE: worker    # the HEALTHCHECK then watches the heartbeat file
    volumes: ["kernels:/data"]  # numba's compiled kernels survive restarts
    depends_on:
      redis: {condition: service_healthy}
      api: {condition: service_started}
    deploy:
      replicas: 2
    stop_grace_period: 15s    # SIGTERM: the running task is handed back to the queue

volumes:
  redis-data:
  kernels:
