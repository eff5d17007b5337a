# One image for the API and the workers.
#   API:    docker run -p 8000:8000 syncpin                      (python -m service: embedded Redis + local workers)
#   worker: docker run -e REDIS_URL=redis://... -e SYNCPIN_ROLE=worker syncpin python -m service.worker
FROM python:3.11-slim AS build
# pybliss / pynauty may build from source on some platforms.
RUN apt-get update && apt-get install -y --no-install-recommends build-essential \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY clients/python ./clients/python
COPY pyproject.toml ./
COPY engine ./engine
COPY service ./service
RUN python -m venv /opt/venv \
    && /opt/venv/bin/pip install --no-cache-dir --upgrade pip \
    && /opt/venv/bin/pip install --no-cache-dir ./clients/python .

FROM python:3.11-slim
RUN useradd --create-home --uid 10001 --shell /usr/sbin/nologin syncpin \
    && mkdir -p /data && chown syncpin:syncpin /data
COPY --from=build /opt/venv /opt/venv
ENV PATH=/opt/venv/bin:$PATH \
    PYTHONUNBUFFERED=1 \
    PYTHONDONTWRITEBYTECODE=1 \
    HOST=0.0.0.0 \
    PORT=8000 \
    DATA_DIR=/data \
    SYNCPIN_KERNEL_DIR=/data/kernels \
    NUMBA_CACHE_DIR=/data/numba \
    HEARTBEAT_FILE=/tmp/syncpin-worker.alive
USER syncpin
WORKDIR /home/syncpin
VOLUME ["/data"]
EXPOSE 8000
HEALTHCHECK --interval=15s --timeout=5s --start-period=60s --retries=3 CMD ["python", "-m", "service.healthcheck"]
CMD ["python", "-m", "service"]
