openapi: 3.1.0
info:
  title: syncpin
  summary: Control of synchronous patterns in networks of coupled oscillators (Lin et al.)
  description: Analysis of cluster-synchronization patterns (symmetry, control network, thresholds of
    eqs. 12, 13, 29), master stability functions, and queued verification simulations streamed as server-sent
    events.
  version: 1.0.0
paths:
  /healthz:
    get:
      tags:
      - ops
      summary: Get Health
      description: 'Liveness: the process answers (HEAD too, for load balancers that probe with it). Always
        200: a

        restart of this process would not help while Redis is down (it heals itself when embedded); the
        body says

        ``degraded`` and, in ``checks``, what is.'
      operationId: getHealth
      responses:
        '200':
          description: Successful Response
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Health'
    head:
      tags:
      - ops
      summary: Get Health
      description: 'Liveness: the process answers (HEAD too, for load balancers that probe with it). Always
        200: a

        restart of this process would not help while Redis is down (it heals itself when embedded); the
        body says

        ``degraded`` and, in ``checks``, what is.'
      operationId: headHealth
      responses:
        '200':
          description: Successful Response
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Health'
  /readyz:
    get:
      tags:
      - ops
      summary: Get Readiness
      description: 'Readiness: Redis answers and can write, the embedded redis-server (when this process
        runs one)

        lives, and the engine pool is up; 503 naming what is not.'
      operationId: getReadiness
      responses:
        '200':
          description: Successful Response
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Health'
        '503':
          description: not ready
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Health'
  /metrics:
    get:
      tags:
      - ops
      summary: Get Metrics
      description: 'Prometheus metrics. To the operator (``METRICS_KEY``, else the first key of ``API_KEYS``;
        anyone

        when neither is set): request latency, queue depth, jobs by state, worker heartbeats, pool load.
        To any

        other key: its own jobs by state (``syncpin_key_jobs``), nothing service-wide. Reading them changes

        nothing (stale workers are dropped by a background task of the app).'
      operationId: getMetrics
      responses:
        '200':
          description: Prometheus exposition
          content:
            text/plain:
              schema:
                type: string
        '401':
          description: API keys are set (API_KEYS) and none or an unknown one was sent
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
      security:
      - {}
      - HTTPBearer: []
  /v1/models:
    get:
      tags:
      - models
      summary: List Models
      description: The built-in node models with their state variables, parameters and defaults.
      operationId: listModels
      responses:
        '200':
          description: Successful Response
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ModelsResponse'
        '401':
          description: API keys are set (API_KEYS) and none or an unknown one was sent
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
        '503':
          description: 'saturated: the expected wait is over the admission budget; retry after Retry-After'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
      security:
      - {}
      - HTTPBearer: []
  /v1/analyses:
    post:
      tags:
      - analysis
      summary: Create Analysis
      description: 'Symmetry, clusters, control network (eq. 2), transverse blocks, and the thresholds
        of eqs. (12),

        (13) and (29) for the given pattern. Body: ``AnalysisRequest``.'
      operationId: createAnalysis
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/AnalysisRequest'
        required: true
      responses:
        '200':
          description: Successful Response
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Analysis'
        '401':
          description: API keys are set (API_KEYS) and none or an unknown one was sent
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
        '422':
          description: 'invalid input: each item names the field'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ValidationErrorResponse'
        '413':
          description: body too large
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
        '503':
          description: 'saturated: the expected wait is over the admission budget; retry after Retry-After'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
        '504':
          description: the computation ran out of its time limit; a retry will not help
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
      security:
      - {}
      - HTTPBearer: []
  /v1/patterns:
    post:
      tags:
      - analysis
      summary: List Patterns
      description: 'For each factor of the geometric decomposition of Aut, its distinct symmetry-induced
        patterns (the

        orbit partitions of its subgroups) with eta_induce (eq. 12), eta_control (eq. 13), the epsilon
        window and

        per-cluster eta (eq. 29), ranked by eta_induce then controllers; ``limit`` per factor, ``cursor``
        for

        the next page. Body: ``PatternsRequest``.'
      operationId: listPatterns
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/PatternsRequest'
        required: true
      responses:
        '200':
          description: Successful Response
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/PatternsResponse'
        '401':
          description: API keys are set (API_KEYS) and none or an unknown one was sent
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
        '422':
          description: 'invalid input: each item names the field'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ValidationErrorResponse'
        '413':
          description: body too large
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
        '503':
          description: 'saturated: the expected wait is over the admission budget; retry after Retry-After'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
        '504':
          description: the computation ran out of its time limit; a retry will not help
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
      security:
      - {}
      - HTTPBearer: []
  /v1/msf:
    post:
      tags:
      - analysis
      summary: Create Msf
      description: 'The master stability function Λ(σ) of eq. (10), its stable intervals and σ_c. Body:
        ``MSFRequest``.'
      operationId: createMsf
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/MSFRequest'
        required: true
      responses:
        '200':
          description: Successful Response
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/MSFResult'
        '401':
          description: API keys are set (API_KEYS) and none or an unknown one was sent
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
        '422':
          description: 'invalid input: each item names the field'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ValidationErrorResponse'
        '413':
          description: body too large
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
        '503':
          description: 'saturated: the expected wait is over the admission budget; retry after Retry-After'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
        '504':
          description: the computation ran out of its time limit; a retry will not help
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
      security:
      - {}
      - HTTPBearer: []
  /v1/thresholds:
    post:
      tags:
      - analysis
      summary: Create Thresholds
      description: 'η_induce, η_control and per-cluster η where the largest Lyapunov exponents along the
        controllers'' and

        the clusters'' pinned trajectories cross 0, each with an error bar, and ``paper``: the same from
        eqs. (12),

        (13), (29). Runs in the engine pool under ``settings.thresholds_timeout`` (504 beyond it). Body:

        ``ThresholdsRequest``.'
      operationId: createThresholds
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/ThresholdsRequest'
        required: true
      responses:
        '200':
          description: Successful Response
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ThresholdsResult'
        '401':
          description: API keys are set (API_KEYS) and none or an unknown one was sent
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
        '422':
          description: 'invalid input: each item names the field'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ValidationErrorResponse'
        '413':
          description: body too large
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
        '503':
          description: 'saturated: the expected wait is over the admission budget; retry after Retry-After'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
        '504':
          description: the computation ran out of its time limit; a retry will not help
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
      security:
      - {}
      - HTTPBearer: []
  /v1/simulations:
    post:
      tags:
      - simulations
      summary: Create Simulation
      description: 'Queue a verification simulation of the enlarged network (eqs. 3-4); a sweep is split
        into tasks

        that several workers share. Follow it at ``links.events``. Body: ``SimulationRequest``.'
      operationId: createSimulation
      security:
      - {}
      - HTTPBearer: []
      responses:
        '202':
          description: Successful Response
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SimulationCreated'
        '401':
          description: API keys are set (API_KEYS) and none or an unknown one was sent
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
        '422':
          description: 'invalid input: each item names the field'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ValidationErrorResponse'
        '413':
          description: body too large
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
        '503':
          description: 'saturated: the expected wait is over the admission budget; retry after Retry-After'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
        '504':
          description: the computation ran out of its time limit; a retry will not help
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
        '507':
          description: the job store refuses writes for want of disk space or memory (Redis MISCONF /
            OOM); the message names the cause
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/SimulationRequest'
    get:
      tags:
      - simulations
      summary: List Simulations
      description: 'Jobs newest first, ``limit`` per page, optionally only those in one ``status``; with
        API keys, only

        the caller''s. Jobs are listed until they expire (JOB_TTL).'
      operationId: listSimulations
      security:
      - {}
      - HTTPBearer: []
      parameters:
      - name: status
        in: query
        required: false
        schema:
          anyOf:
          - enum:
            - queued
            - running
            - succeeded
            - failed
            - cancelled
            type: string
          - type: 'null'
          description: only jobs in this state
          title: Status
        description: only jobs in this state
      - name: limit
        in: query
        required: false
        schema:
          type: integer
          maximum: 100
          minimum: 1
          description: jobs per page
          default: 20
          title: Limit
        description: jobs per page
      - name: cursor
        in: query
        required: false
        schema:
          anyOf:
          - type: string
            maxLength: 32
          - type: 'null'
          description: next_cursor of the previous page
          title: Cursor
        description: next_cursor of the previous page
      responses:
        '200':
          description: Successful Response
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SimulationList'
        '401':
          description: API keys are set (API_KEYS) and none or an unknown one was sent
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
        '422':
          description: 'invalid input: each item names the field'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ValidationErrorResponse'
  /v1/simulations/{job_id}:
    get:
      tags:
      - simulations
      summary: Get Simulation
      description: The job's status, progress, and (when done) result or error.
      operationId: getSimulation
      security:
      - {}
      - HTTPBearer: []
      parameters:
      - name: job_id
        in: path
        required: true
        schema:
          type: string
          title: Job Id
      responses:
        '200':
          description: Successful Response
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SimulationStatus'
        '401':
          description: API keys are set (API_KEYS) and none or an unknown one was sent
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
        '404':
          description: unknown simulation id
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
        '422':
          description: Validation Error
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/HTTPValidationError'
    delete:
      tags:
      - simulations
      summary: Cancel Simulation
      description: 'Cancel the job (idempotent). The stream ends with ``end {status: cancelled}`` at once
        and the

        running tasks stop within a second; a job that already ended keeps its status.'
      operationId: cancelSimulation
      security:
      - {}
      - HTTPBearer: []
      parameters:
      - name: job_id
        in: path
        required: true
        schema:
          type: string
          title: Job Id
      responses:
        '200':
          description: Successful Response
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SimulationStatus'
        '401':
          description: API keys are set (API_KEYS) and none or an unknown one was sent
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
        '404':
          description: unknown simulation id
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
        '507':
          description: the job store refuses writes for want of disk space or memory (Redis MISCONF /
            OOM); the message names the cause
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
        '422':
          description: Validation Error
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/HTTPValidationError'
  /v1/simulations/{job_id}/events:
    get:
      tags:
      - simulations
      summary: Stream Simulation Events
      description: 'The job''s events as ``text/event-stream``; ids are Redis stream ids. Reconnect with

        ``Last-Event-ID`` to get exactly the events after it. The stream closes after ``end``. A client
        that

        reads so slowly that it falls more than ``SSE_BUFFER`` events behind the job gets a ``cut`` event

        instead (no id; its data says why and the ``last_event_id`` to resume from) and the stream closes:
        the

        job goes on, and reconnecting with ``Last-Event-ID`` resumes it. A Last-Event-ID that is not a
        Redis

        stream id ``<ms>-<seq>`` with both parts at most 2**64 - 1 is a 422.'
      operationId: streamSimulationEvents
      security:
      - {}
      - HTTPBearer: []
      parameters:
      - name: job_id
        in: path
        required: true
        schema:
          type: string
          title: Job Id
      - name: Last-Event-ID
        in: header
        required: false
        schema:
          anyOf:
          - type: string
          - type: 'null'
          title: Last-Event-Id
      responses:
        '200':
          description: 'server-sent events: sample, point, progress, result, error, end; or, for a client
            too slow to keep up, a last `cut`'
          content:
            application/json:
              schema: {}
            text/event-stream: {}
        '401':
          description: API keys are set (API_KEYS) and none or an unknown one was sent
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
        '404':
          description: unknown simulation id
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
        '422':
          description: Last-Event-ID is not a stream id (two parts, each at most 2**64 - 1)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ValidationErrorResponse'
  /v1/simulations/{job_id}/points.csv:
    get:
      tags:
      - simulations
      summary: Get Simulation Points Csv
      description: 'The sweep''s points as CSV: ``value, seed, cluster_error_<k>.., controller_error_<k>..,
        network_error,

        diverged``, sorted by seed then value (the points streamed so far, while the job runs). The errors
        are

        time averages over the measuring window, as in the ``point`` events. Columns for the non-trivial
        clusters

        ``k`` (their first nodes and labels beside, when the network has labels), unless ``all=true``.'
      operationId: getSimulationPointsCsv
      security:
      - {}
      - HTTPBearer: []
      parameters:
      - name: job_id
        in: path
        required: true
        schema:
          type: string
          title: Job Id
      - name: all
        in: query
        required: false
        schema:
          type: boolean
          description: 'every cluster, single-node ones included (default: the non-trivial clusters; X-Syncpin-Left-Out
            counts the rest)'
          default: false
          title: All
        description: 'every cluster, single-node ones included (default: the non-trivial clusters; X-Syncpin-Left-Out
          counts the rest)'
      responses:
        '200':
          description: one row per sweep point
          content:
            text/csv: {}
        '401':
          description: API keys are set (API_KEYS) and none or an unknown one was sent
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
        '404':
          description: unknown simulation id
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
        '409':
          description: the job has no data of that kind (a sweep has points, a single run samples)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
        '422':
          description: Validation Error
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/HTTPValidationError'
  /v1/simulations/{job_id}/samples.csv:
    get:
      tags:
      - simulations
      summary: Get Simulation Samples Csv
      description: 'A single run''s error time series as CSV: ``t, cluster_error_<k>.., controller_error_<k>..,

        network_error`` (the samples streamed so far, while the job runs); the non-trivial clusters unless

        ``all=true``.'
      operationId: getSimulationSamplesCsv
      security:
      - {}
      - HTTPBearer: []
      parameters:
      - name: job_id
        in: path
        required: true
        schema:
          type: string
          title: Job Id
      - name: all
        in: query
        required: false
        schema:
          type: boolean
          description: 'every cluster, single-node ones included (default: the non-trivial clusters; X-Syncpin-Left-Out
            counts the rest)'
          default: false
          title: All
        description: 'every cluster, single-node ones included (default: the non-trivial clusters; X-Syncpin-Left-Out
          counts the rest)'
      responses:
        '200':
          description: one row per sample
          content:
            text/csv: {}
        '401':
          description: API keys are set (API_KEYS) and none or an unknown one was sent
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
        '404':
          description: unknown simulation id
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
        '409':
          description: the job has no data of that kind (a sweep has points, a single run samples)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
        '422':
          description: Validation Error
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/HTTPValidationError'
  /v1/simulations/{job_id}/plot.svg:
    get:
      tags:
      - simulations
      summary: Get Simulation Plot Svg
      description: 'The job drawn by ``syncpin.plot``: a sweep''s cluster and controller errors against
        eta or epsilon with the predicted thresholds as vertical lines (Fig. 3(d)/4(d)); a single run''s
        errors against time. While the job runs, what has streamed so far.'
      operationId: getSimulationPlotSvg
      security:
      - {}
      - HTTPBearer: []
      parameters:
      - name: job_id
        in: path
        required: true
        schema:
          type: string
          title: Job Id
      - name: all
        in: query
        required: false
        schema:
          type: boolean
          description: 'every cluster, single-node ones included (default: the non-trivial clusters; X-Syncpin-Left-Out
            counts the rest)'
          default: false
          title: All
        description: 'every cluster, single-node ones included (default: the non-trivial clusters; X-Syncpin-Left-Out
          counts the rest)'
      responses:
        '200':
          description: the figure as SVG
          content:
            image/svg+xml: {}
        '401':
          description: API keys are set (API_KEYS) and none or an unknown one was sent
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
        '404':
          description: unknown simulation id
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
        '422':
          description: Validation Error
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/HTTPValidationError'
  /v1/simulations/{job_id}/plot.png:
    get:
      tags:
      - simulations
      summary: Get Simulation Plot Png
      description: 'The job drawn by ``syncpin.plot``: a sweep''s cluster and controller errors against
        eta or epsilon with the predicted thresholds as vertical lines (Fig. 3(d)/4(d)); a single run''s
        errors against time. While the job runs, what has streamed so far.'
      operationId: getSimulationPlotPng
      security:
      - {}
      - HTTPBearer: []
      parameters:
      - name: job_id
        in: path
        required: true
        schema:
          type: string
          title: Job Id
      - name: all
        in: query
        required: false
        schema:
          type: boolean
          description: 'every cluster, single-node ones included (default: the non-trivial clusters; X-Syncpin-Left-Out
            counts the rest)'
          default: false
          title: All
        description: 'every cluster, single-node ones included (default: the non-trivial clusters; X-Syncpin-Left-Out
          counts the rest)'
      responses:
        '200':
          description: the figure as PNG
          content:
            image/png: {}
        '401':
          description: API keys are set (API_KEYS) and none or an unknown one was sent
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
        '404':
          description: unknown simulation id
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorResponse'
        '422':
          description: Validation Error
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/HTTPValidationError'
components:
  schemas:
    Analysis:
      properties:
        num_nodes:
          type: integer
          title: Num Nodes
        num_edges:
          type: integer
          title: Num Edges
        num_components:
          anyOf:
          - type: integer
          - type: 'null'
          title: Num Components
          description: connected components of the network
        num_weight_classes:
          anyOf:
          - type: integer
          - type: 'null'
          title: Num Weight Classes
          description: weight classes the symmetry search told apart (distinct weights, or classes within
            network.weight_tolerance)
        symmetry:
          $ref: '#/components/schemas/Symmetry'
        pattern_kind:
          anyOf:
          - type: string
          - type: 'null'
          title: Pattern Kind
        clusters:
          items:
            items:
              type: integer
            type: array
          type: array
          title: Clusters
        control_matrix:
          anyOf:
          - items:
              items:
                type: number
              type: array
            type: array
          - type: 'null'
          title: Control Matrix
          description: 'dense C of eq. (2) (Laplacian diagonal) when M <= 1000 clusters; else null (a
            4466-cluster grid would be 20 M numbers): use control_links'
        control_links:
          items:
            prefixItems:
            - type: integer
            - type: integer
            - type: number
            type: array
            maxItems: 3
            minItems: 3
          type: array
          title: Control Links
          description: the directed links of the control network, [l, m, c_lm] for every nonzero c_lm
            with l != m; c_ll = -sum of row l (erratum 5)
        transverse_blocks:
          items:
            $ref: '#/components/schemas/TransverseBlock'
          type: array
          title: Transverse Blocks
        synchronous_eigenvalues:
          items:
            type: number
          type: array
          title: Synchronous Eigenvalues
        synchronous_eigenvalues_complete:
          anyOf:
          - type: boolean
          - type: 'null'
          title: Synchronous Eigenvalues Complete
          description: false when only the part of D's spectrum nearest 0 was computed
        control_eigenvalues:
          items:
            type: number
          type: array
          title: Control Eigenvalues
        lambda_min:
          anyOf:
          - type: number
          - type: 'null'
          title: Lambda Min
        lambda_s2:
          anyOf:
          - type: number
          - type: 'null'
          title: Lambda S2
        structurally_stable:
          anyOf:
          - type: boolean
          - type: 'null'
          title: Structurally Stable
        epsilon_window:
          anyOf:
          - items:
              anyOf:
              - type: number
              - type: 'null'
            type: array
          - type: 'null'
          title: Epsilon Window
          description: '[eps_1, eps_2]; eps_2 null for +inf'
        eta_induce:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta Induce
        eta_control:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta Control
        eta_induce_intervals:
          anyOf:
          - items:
              items:
                anyOf:
                - type: number
                - type: 'null'
              type: array
            type: array
          - type: 'null'
          title: Eta Induce Intervals
        eta_control_intervals:
          anyOf:
          - items:
              items:
                anyOf:
                - type: number
                - type: 'null'
              type: array
            type: array
          - type: 'null'
          title: Eta Control Intervals
        block_thresholds:
          items:
            $ref: '#/components/schemas/BlockThreshold'
          type: array
          title: Block Thresholds
        cluster_thresholds:
          items:
            $ref: '#/components/schemas/ClusterThreshold'
          type: array
          title: Cluster Thresholds
          description: eq. (29) per non-trivial cluster over the finest blocks touching it
        coupling_residual:
          type: number
          title: Coupling Residual
          default: 0.0
        reasons:
          additionalProperties:
            type: string
          type: object
          title: Reasons
      additionalProperties: false
      type: object
      required:
      - num_nodes
      - num_edges
      - symmetry
      - clusters
      - transverse_blocks
      - synchronous_eigenvalues
      - control_eigenvalues
      title: Analysis
      description: Response of ``POST /v1/analyses`` (paper Secs. II-III, eqs. 2, 12, 13, 29).
    AnalysisRequest:
      additionalProperties: false
      description: Body of ``POST /v1/analyses``. Thresholds need ``stability`` and ``epsilon`` (else
        null).
      properties:
        network:
          $ref: '#/components/schemas/Network'
        pattern:
          discriminator:
            mapping:
              clusters: '#/components/schemas/ClustersPattern'
              equitable: '#/components/schemas/EquitablePattern'
              factors: '#/components/schemas/FactorsPattern'
              orbits: '#/components/schemas/OrbitsPattern'
              subgroup: '#/components/schemas/SubgroupPattern'
            propertyName: kind
          oneOf:
          - $ref: '#/components/schemas/OrbitsPattern'
          - $ref: '#/components/schemas/SubgroupPattern'
          - $ref: '#/components/schemas/ClustersPattern'
          - $ref: '#/components/schemas/EquitablePattern'
          - $ref: '#/components/schemas/FactorsPattern'
          title: Pattern
        stability:
          anyOf:
          - $ref: '#/components/schemas/Stability'
          - type: 'null'
          default: null
        epsilon:
          anyOf:
          - exclusiveMinimum: 0.0
            maximum: 1.0e+150
            type: number
          - type: 'null'
          default: null
          title: Epsilon
      required:
      - network
      title: AnalysisRequest
      type: object
    BlockThreshold:
      properties:
        clusters:
          items:
            type: integer
          type: array
          title: Clusters
        eta:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta
      additionalProperties: false
      type: object
      required:
      - clusters
      title: BlockThreshold
      description: Per-block control threshold η of eq. (29); null with a reason when there is no finite
        value.
    ClusterCrossing:
      properties:
        cluster:
          type: integer
          title: Cluster
        eta:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta
        error:
          anyOf:
          - type: number
          - type: 'null'
          title: Error
        synchronized_without_control:
          type: boolean
          title: Synchronized Without Control
          description: 'every block touching it is stable at eta = 0, along the uncontrolled trajectory
            (eta is then 0, as the uncontrolled network shows it: Fig. 4(b))'
          default: false
      additionalProperties: false
      type: object
      required:
      - cluster
      title: ClusterCrossing
      description: Trajectory-aware threshold of one non-trivial cluster, with its error bar.
    ClusterThreshold:
      properties:
        cluster:
          type: integer
          title: Cluster
        eta:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta
      additionalProperties: false
      type: object
      required:
      - cluster
      title: ClusterThreshold
      description: 'Eq. (29) per cluster: the pinning strength η that stabilises every finest transverse
        block touching

        the cluster (for a threshold MSF, the worst of them); null with a reason when there is no finite
        value.'
    ClustersPattern:
      additionalProperties: false
      description: 'A given partition; it must be admissible (eq. 2: equal total input weight from each
        cluster).'
      properties:
        kind:
          const: clusters
          title: Kind
          type: string
        clusters:
          items:
            items:
              exclusiveMaximum: 1000000
              minimum: 0
              type: integer
            maxItems: 1000000
            minItems: 1
            type: array
          maxItems: 1000000
          minItems: 1
          title: Clusters
          type: array
      required:
      - kind
      - clusters
      title: ClustersPattern
      type: object
    Control:
      additionalProperties: false
      description: 'Pinning control of eqs. (3)-(4): one controller per cluster, gain η.


        Partial control: ``clusters`` pins only those clusters (indices into the pattern''s clusters)
        at ``eta``;

        ``eta`` as a list gives each cluster its own gain (0: not pinned). The controllers stay coupled
        through

        C (eq. 3). An eta sweep sweeps the common eta of the listed clusters.'
      properties:
        eta:
          anyOf:
          - maximum: 1000000000000.0
            minimum: 0.0
            type: number
          - items:
              maximum: 1000000000000.0
              minimum: 0.0
              type: number
            maxItems: 1000000
            minItems: 1
            type: array
          title: Eta
        clusters:
          anyOf:
          - items:
              maximum: 999999
              minimum: 0
              type: integer
            maxItems: 1000000
            minItems: 1
            type: array
          - type: 'null'
          default: null
          title: Clusters
      required:
      - eta
      title: Control
      type: object
    EquitablePattern:
      additionalProperties: false
      description: 'The coarsest equitable partition (colour refinement): every node of a cluster receives
        the same weight

        from each cluster, its own included. Not the coarsest admissible partition for Laplacian coupling
        (that

        is the trivial one); external equitable partitions that are not equitable are given as ``clusters``.'
      properties:
        kind:
          const: equitable
          title: Kind
          type: string
      required:
      - kind
      title: EquitablePattern
      type: object
    ErrorResponse:
      properties:
        detail:
          type: string
          title: Detail
      additionalProperties: false
      type: object
      required:
      - detail
      title: ErrorResponse
      description: 4xx/5xx other than 422.
    Factor:
      properties:
        support:
          items:
            type: integer
          type: array
          title: Support
          description: the nodes this factor moves (a union of orbits)
        order:
          type: string
          title: Order
          description: exact order of the factor, as a decimal string
        log10_order:
          type: number
          title: Log10 Order
        generators:
          items:
            items:
              items:
                type: integer
              type: array
            type: array
          type: array
          title: Generators
          description: cycles of moved points, all inside support
        orbits:
          items:
            items:
              type: integer
            type: array
          type: array
          title: Orbits
        symmetric:
          type: boolean
          title: Symmetric
          description: the full symmetric group on its support (a class of twins)
      additionalProperties: false
      type: object
      required:
      - support
      - order
      - log10_order
      - generators
      - orbits
      - symmetric
      title: Factor
      description: 'One factor of the geometric decomposition of Aut (MacArthur, Sánchez-García & Anderson
        2008): the

        finest direct product of subgroups with disjoint supports (engine.factors says why it is the finest).'
    FactorChoice:
      additionalProperties: false
      description: 'One factor''s pattern: ``clusters`` partition the factor''s support (``symmetry.factors[factor]``),
        e.g.

        one of the patterns ``POST /v1/patterns`` lists for it.'
      properties:
        factor:
          maximum: 999999
          minimum: 0
          title: Factor
          type: integer
        clusters:
          items:
            items:
              exclusiveMaximum: 1000000
              minimum: 0
              type: integer
            maxItems: 1000000
            minItems: 1
            type: array
          maxItems: 1000000
          minItems: 1
          title: Clusters
          type: array
      required:
      - factor
      - clusters
      title: FactorChoice
      type: object
    FactorsPattern:
      additionalProperties: false
      description: 'A network pattern composed factor by factor: the chosen factors take the given clusters,
        every other

        factor its orbits (``rest: "orbits"``) or single nodes (``rest: "trivial"``); nodes no symmetry
        moves

        are single nodes. The transverse blocks of different factors decouple, so eta_induce is the largest
        of

        the chosen factors'' (threshold MSF) and of the other factors'' at their orbits.'
      properties:
        kind:
          const: factors
          title: Kind
          type: string
        choice:
          items:
            $ref: '#/components/schemas/FactorChoice'
          maxItems: 1000000
          title: Choice
          type: array
        rest:
          default: orbits
          enum:
          - orbits
          - trivial
          title: Rest
          type: string
        exclude:
          anyOf:
          - items:
              enum:
              - twins
              - leaves
              - other
              type: string
            maxItems: 3
            type: array
          - type: 'null'
          default: null
          description: 'factors of these kinds (symmetry.summary) that are not chosen are single nodes:
            with choice [] the orbits without, e.g., the twins and the leaves'
          title: Exclude
        min_cluster_size:
          anyOf:
          - maximum: 1000000
            minimum: 1
            type: integer
          - type: 'null'
          default: null
          description: factors not chosen whose orbits are all smaller are single nodes
          title: Min Cluster Size
      required:
      - kind
      - choice
      title: FactorsPattern
      type: object
    FiniteTimeThresholds:
      properties:
        decay_rate:
          type: number
          title: Decay Rate
          description: r with e^{-r run_transient} (1 - e^{-r run_measure}) / (r run_measure) = tolerance
        run_transient:
          type: number
          title: Run Transient
        run_measure:
          type: number
          title: Run Measure
        eta_quotient_lock:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta Quotient Lock
          description: the quotient's lock after t_transient
        eta_burst_lock:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta Burst Lock
          description: the bursts' lock after t_transient
        eta_induce:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta Induce
        eta_induce_error:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta Induce Error
        eta_control:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta Control
        eta_control_error:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta Control Error
        cluster_thresholds:
          items:
            $ref: '#/components/schemas/ClusterCrossing'
          type: array
          title: Cluster Thresholds
      additionalProperties: false
      type: object
      required:
      - decay_rate
      - run_transient
      - run_measure
      title: FiniteTimeThresholds
      description: 'What a simulation measures that reads ''locked'' where its errors, averaged over run_measure
        after

        run_transient, are below tolerance x the attractor''s scale: the same exponents read at the decay
        rate

        that leaves an error of the attractor''s size at tolerance, averaged over that window, guarded
        by the

        locks read after the integration''s own t_transient.'
    HTTPValidationError:
      properties:
        detail:
          items:
            $ref: '#/components/schemas/ValidationError'
          type: array
          title: Detail
      type: object
      title: HTTPValidationError
    Health:
      properties:
        status:
          type: string
          title: Status
        checks:
          additionalProperties:
            type: string
          type: object
          title: Checks
      additionalProperties: false
      type: object
      required:
      - status
      title: Health
    JobError:
      properties:
        message:
          type: string
          title: Message
        attempts:
          type: integer
          title: Attempts
          default: 0
        dead_letter:
          type: boolean
          title: Dead Letter
          default: false
      additionalProperties: false
      type: object
      required:
      - message
      title: JobError
      description: Why a job failed. ``dead_letter`` is true when it was given up after ``attempts`` tries.
    KindCounts:
      properties:
        twins:
          type: integer
          title: Twins
          description: 'twins: members with identical weighted neighbour sets (a factor: the full symmetric
            group on its support)'
        leaves:
          type: integer
          title: Leaves
          description: not twins, every node in a tree hanging from the 2-core (leaves included) or in
            a tree component
        other:
          type: integer
          title: Other
          description: 'the rest: the symmetry a user is usually looking for'
        hanging_twins:
          type: integer
          title: Hanging Twins
          description: of the twins, those whose nodes also all hang in trees (the leaves of one hub)
      additionalProperties: false
      type: object
      required:
      - twins
      - leaves
      - other
      - hanging_twins
      title: KindCounts
      description: 'Clusters or factors by kind, each counted once under its first kind in the order twins,
        leaves, other

        (engine.kinds): ``twins + leaves + other`` is the total.'
    Links:
      properties:
        self:
          type: string
          title: Self
        events:
          type: string
          title: Events
      additionalProperties: false
      type: object
      required:
      - self
      - events
      title: Links
    MSFRequest:
      additionalProperties: false
      description: 'Body of ``POST /v1/msf``: the master stability function Λ(σ) of eq. (10) on a grid.'
      properties:
        model:
          $ref: '#/components/schemas/Model'
        coupling:
          items:
            items:
              maximum: 1000000000000.0
              minimum: -1000000000000.0
              type: number
            maxItems: 32
            minItems: 1
            type: array
          maxItems: 32
          minItems: 1
          title: Coupling
          type: array
        sigma_range:
          items:
            maximum: 1000000000000.0
            minimum: 0.0
            type: number
          maxItems: 2
          minItems: 2
          title: Sigma Range
          type: array
        num_points:
          default: 81
          maximum: 100000
          minimum: 2
          title: Num Points
          type: integer
        t_transient:
          default: 100.0
          maximum: 1000000000.0
          minimum: 0.0
          title: T Transient
          type: number
        t_measure:
          default: 1000.0
          exclusiveMinimum: 0.0
          maximum: 1000000000.0
          title: T Measure
          type: number
        seed:
          default: 0
          maximum: 4294967295
          minimum: 0
          title: Seed
          type: integer
      required:
      - model
      - coupling
      title: MSFRequest
      type: object
    MSFResult:
      properties:
        sigma:
          items:
            type: number
          type: array
          title: Sigma
        exponent:
          items:
            type: number
          type: array
          title: Exponent
        stderr:
          items:
            type: number
          type: array
          title: Stderr
        stable_intervals:
          items:
            items:
              anyOf:
              - type: number
              - type: 'null'
            type: array
          type: array
          title: Stable Intervals
        sigma_c:
          anyOf:
          - type: number
          - type: 'null'
          title: Sigma C
        sigma_c_uncertainty:
          anyOf:
          - type: number
          - type: 'null'
          title: Sigma C Uncertainty
        interval_uncertainties:
          anyOf:
          - items:
              items:
                anyOf:
                - type: number
                - type: 'null'
              type: array
            type: array
          - type: 'null'
          title: Interval Uncertainties
        dt:
          anyOf:
          - type: number
          - type: 'null'
          title: Dt
        reasons:
          additionalProperties:
            type: string
          type: object
          title: Reasons
      additionalProperties: false
      type: object
      required:
      - sigma
      - exponent
      - stderr
      - stable_intervals
      title: MSFResult
      description: 'Response of ``POST /v1/msf``: Λ(σ) (eq. 10) with its standard error, stable intervals,
        σ_c.'
    Measured:
      properties:
        eta_induce:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta Induce
        eta_control:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta Control
        epsilon_window:
          anyOf:
          - items:
              anyOf:
              - type: number
              - type: 'null'
            type: array
          - type: 'null'
          title: Epsilon Window
        cluster_eta:
          anyOf:
          - items:
              anyOf:
              - type: number
              - type: 'null'
            type: array
          - type: 'null'
          title: Cluster Eta
        cluster_epsilon:
          anyOf:
          - items:
              anyOf:
              - type: number
              - type: 'null'
            type: array
          - type: 'null'
          title: Cluster Epsilon
        reasons:
          additionalProperties:
            type: string
          type: object
          title: Reasons
        tolerance:
          anyOf:
          - type: number
          - type: 'null'
          title: Tolerance
          description: lock tolerance (median over the seeds; units of the observed component)
        relative_tolerance:
          anyOf:
          - type: number
          - type: 'null'
          title: Relative Tolerance
          description: the fraction of the attractor's scale used, or null when the request gave an absolute
            `tolerance`
        seeds:
          items:
            type: integer
          type: array
          title: Seeds
        spread:
          anyOf:
          - $ref: '#/components/schemas/Spread'
          - type: 'null'
        by_seed:
          items:
            $ref: '#/components/schemas/SeedThresholds'
          type: array
          title: By Seed
        diverged:
          items:
            type: number
          type: array
          title: Diverged
          description: swept values that diverged in some seed
      additionalProperties: false
      type: object
      title: Measured
      description: 'Measured thresholds of a sweep: the median over the seeds (a threshold not reached
        in a seed counts

        as beyond the sweep), ``spread`` their [min, max], ``by_seed`` each seed''s own.'
    Model:
      additionalProperties: false
      description: 'A node model: a built-in ``{name, params}`` or a user model ``{name: "custom", state,
        params, rhs}``.


        User right-hand sides are parsed by the engine''s whitelisted grammar (never ``eval``). ``discrete``

        marks a map x_{k+1} = f(x_k) instead of a flow dx/dt = f(x).'
      properties:
        name:
          maxLength: 64
          minLength: 1
          pattern: ^[A-Za-z_][A-Za-z0-9_]*$
          title: Name
          type: string
        params:
          maxProperties: 64
          patternProperties:
            ^[A-Za-z_][A-Za-z0-9_]*$:
              maximum: 1000000000000.0
              minimum: -1000000000000.0
              type: number
          propertyNames:
            maxLength: 64
            minLength: 1
          title: Params
          type: object
        state:
          anyOf:
          - items:
              maxLength: 64
              minLength: 1
              pattern: ^[A-Za-z_][A-Za-z0-9_]*$
              type: string
            maxItems: 32
            minItems: 1
            type: array
          - type: 'null'
          default: null
          title: State
        rhs:
          anyOf:
          - maxProperties: 32
            minProperties: 1
            patternProperties:
              ^[A-Za-z_][A-Za-z0-9_]*$:
                maxLength: 4000
                minLength: 1
                type: string
            propertyNames:
              maxLength: 64
              minLength: 1
            type: object
          - type: 'null'
          default: null
          title: Rhs
        discrete:
          default: false
          title: Discrete
          type: boolean
      required:
      - name
      title: Model
      type: object
    ModelInfo:
      properties:
        name:
          type: string
          title: Name
        state:
          items:
            type: string
          type: array
          title: State
        params:
          items:
            $ref: '#/components/schemas/ModelParameter'
          type: array
          title: Params
        rhs:
          additionalProperties:
            type: string
          type: object
          title: Rhs
          description: right-hand sides in the model grammar
        discrete:
          type: boolean
          title: Discrete
          default: false
        description:
          type: string
          title: Description
          default: ''
      additionalProperties: false
      type: object
      required:
      - name
      - state
      - params
      title: ModelInfo
      description: A built-in node model of ``GET /v1/models``.
    ModelParameter:
      properties:
        name:
          type: string
          title: Name
        default:
          type: number
          title: Default
      additionalProperties: false
      type: object
      required:
      - name
      - default
      title: ModelParameter
    ModelsResponse:
      properties:
        models:
          items:
            $ref: '#/components/schemas/ModelInfo'
          type: array
          title: Models
      additionalProperties: false
      type: object
      required:
      - models
      title: ModelsResponse
    Network:
      additionalProperties: false
      description: 'One of ``{num_nodes, edges}`` or ``{adjacency}``. W is the Laplacian (paper, Sec.
        II).


        Options for real data (all off by default): ``require_connected`` refuses a disconnected network

        (accepted by default: the analysis covers every component); ``parallel_edges`` says what several
        rows

        for one pair mean; ``self_loops: "drop"`` leaves self-loops out (they do not change a Laplacian);

        ``weight_tolerance`` makes weights within a relative tolerance one weight class for the symmetry
        search

        and the admissibility checks (sorted weights are split where the relative gap exceeds it, so chains

        of close weights join one class).'
      properties:
        num_nodes:
          anyOf:
          - maximum: 1000000
            minimum: 1
            type: integer
          - type: 'null'
          default: null
          title: Num Nodes
        edges:
          anyOf:
          - items:
              items:
                type: number
              maxItems: 3
              minItems: 2
              type: array
            maxItems: 5000000
            type: array
          - type: 'null'
          default: null
          title: Edges
        adjacency:
          anyOf:
          - items:
              items:
                type: number
              maxItems: 1000000
              type: array
            maxItems: 1000000
            minItems: 1
            type: array
          - type: 'null'
          default: null
          title: Adjacency
        require_connected:
          default: false
          description: refuse a disconnected network (the 422 names its components)
          title: Require Connected
          type: boolean
        parallel_edges:
          default: refuse
          description: 'several edges for one pair: refuse (naming both), add their weights (parallel
            lines under Laplacian coupling), or keep the largest'
          enum:
          - refuse
          - sum
          - max
          title: Parallel Edges
          type: string
        self_loops:
          default: refuse
          description: 'self-loops (an [i, i, w] edge or a nonzero adjacency diagonal): refuse, or drop
            them (a self-loop has no effect on a Laplacian)'
          enum:
          - refuse
          - drop
          title: Self Loops
          type: string
        weight_tolerance:
          default: 0.0
          description: 'relative tolerance under which weights count as equal in the symmetry search and
            the admissibility checks (0: exact); spectra use the weights as given'
          exclusiveMaximum: 1.0
          minimum: 0.0
          title: Weight Tolerance
          type: number
        labels:
          anyOf:
          - items:
              maxLength: 200
              type: string
            maxItems: 1000000
            type: array
          - type: 'null'
          default: null
          description: one name per node (a bus name, a GraphML id), shown beside the node ids in tables,
            CSV headers and plots; ids stay the 0-based integers
          title: Labels
      title: Network
      type: object
    OrbitsPattern:
      additionalProperties: false
      description: Orbits of the full automorphism group of the weighted network.
      properties:
        kind:
          const: orbits
          title: Kind
          type: string
      required:
      - kind
      title: OrbitsPattern
      type: object
    PaperThresholds:
      properties:
        eta_induce:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta Induce
        eta_control:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta Control
        cluster_thresholds:
          items:
            $ref: '#/components/schemas/ClusterThreshold'
          type: array
          title: Cluster Thresholds
        sigma_c:
          anyOf:
          - type: number
          - type: 'null'
          title: Sigma C
          description: the MSF threshold used (null for a bounded MSF)
        reasons:
          additionalProperties:
            type: string
          type: object
          title: Reasons
      additionalProperties: false
      type: object
      title: PaperThresholds
      description: 'The same thresholds from eqs. (12), (13) and (29) (the MSF of an isolated node). With
        ``clusters``

        (partial control) their analogues for the same pins (engine.verification.linear_prediction): the

        common eta on the pinned clusters that stabilises every finest block (per cluster: the blocks
        touching

        it), and for eta_control also D - eta P; a threshold MSF only.'
    PartialPrediction:
      properties:
        blocks:
          items:
            $ref: '#/components/schemas/PinnedBlock'
          type: array
          title: Blocks
        clusters_synchronized:
          items:
            anyOf:
            - type: boolean
            - type: 'null'
          type: array
          title: Clusters Synchronized
        controller_eigenvalues:
          anyOf:
          - items:
              type: number
            type: array
          - type: 'null'
          title: Controller Eigenvalues
        controlled:
          anyOf:
          - type: boolean
          - type: 'null'
          title: Controlled
        controller_eta:
          anyOf:
          - type: number
          - type: 'null'
          title: Controller Eta
          description: the smallest common eta on the pinned clusters from which D - eta P is stable (the
            synchronous half of eq. 13 under these pins)
        reasons:
          additionalProperties:
            type: string
          type: object
          title: Reasons
      additionalProperties: false
      type: object
      required:
      - blocks
      - clusters_synchronized
      title: PartialPrediction
      description: 'What partial control (``control.clusters`` or one eta per cluster) does, at the request''s
        gains (an eta

        sweep: at its largest value): per finest block, per cluster (synchronises or not), and whether
        the errors

        to the controllers (D - diag(eta)) decay too (``controlled``).'
    PatternsEntry:
      properties:
        clusters:
          items:
            items:
              type: integer
            type: array
          type: array
          title: Clusters
        num_controllers:
          type: integer
          title: Num Controllers
          description: clusters on the factor's support (one controller each)
        eta_induce:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta Induce
        eta_control:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta Control
        epsilon_window:
          anyOf:
          - items:
              anyOf:
              - type: number
              - type: 'null'
            type: array
          - type: 'null'
          title: Epsilon Window
        structurally_stable:
          anyOf:
          - type: boolean
          - type: 'null'
          title: Structurally Stable
        lambda_min:
          anyOf:
          - type: number
          - type: 'null'
          title: Lambda Min
        lambda_s2:
          anyOf:
          - type: number
          - type: 'null'
          title: Lambda S2
        cluster_thresholds:
          items:
            $ref: '#/components/schemas/ClusterThreshold'
          type: array
          title: Cluster Thresholds
          description: eq. (29) per non-trivial cluster (index into clusters), every finest block touching
            it
        reasons:
          additionalProperties:
            type: string
          type: object
          title: Reasons
      additionalProperties: false
      type: object
      required:
      - clusters
      - num_controllers
      title: PatternsEntry
      description: 'One pattern of a factor. ``clusters`` partition the factor''s support; the numbers
        are those of the

        network pattern in which every node outside the support is a cluster of its own (what

        ``POST /v1/analyses`` gives for it). The composed pattern''s ``eta_induce`` is the largest of
        its factors''

        (threshold MSF): the transverse blocks of different factors decouple.'
    PatternsFactor:
      properties:
        index:
          type: integer
          title: Index
        support:
          items:
            type: integer
          type: array
          title: Support
        order:
          type: string
          title: Order
        enumeration:
          type: string
          enum:
          - set_partitions
          - subgroup_lattice
          - cyclic_joins
          title: Enumeration
          description: 'set_partitions: the factor is Sym(support), every set partition (Bell(k)); subgroup_lattice:
            every subgroup''s orbit partition; cyclic_joins: cyclic subgroups of the generators and their
            pairwise products, and joins, up to a budget (complete false)'
        num_patterns:
          anyOf:
          - type: string
          - type: 'null'
          title: Num Patterns
          description: exact count (decimal string); null if unknown
        complete:
          type: boolean
          title: Complete
        has_more:
          type: boolean
          title: Has More
        patterns:
          items:
            $ref: '#/components/schemas/PatternsEntry'
          type: array
          title: Patterns
      additionalProperties: false
      type: object
      required:
      - index
      - support
      - order
      - enumeration
      - complete
      - has_more
      - patterns
      title: PatternsFactor
      description: The page of one factor's ranked patterns (eta_induce, then controllers; null eta_induce
        last).
    PatternsRequest:
      additionalProperties: false
      description: 'Body of ``POST /v1/patterns``: the symmetry-induced patterns of every factor of Aut,
        ranked by cost.


        Each page holds patterns ``offset .. offset + limit - 1`` of every listed factor; pass ``next_cursor``

        back as ``cursor`` for the next page. ``stability`` and ``epsilon`` price the patterns (else null).'
      properties:
        network:
          $ref: '#/components/schemas/Network'
        stability:
          anyOf:
          - $ref: '#/components/schemas/Stability'
          - type: 'null'
          default: null
        epsilon:
          anyOf:
          - exclusiveMinimum: 0.0
            maximum: 1.0e+150
            type: number
          - type: 'null'
          default: null
          title: Epsilon
        limit:
          default: 10
          maximum: 1000
          minimum: 1
          title: Limit
          type: integer
        cursor:
          anyOf:
          - maxLength: 64
            minLength: 1
            type: string
          - type: 'null'
          default: null
          title: Cursor
        factors:
          anyOf:
          - items:
              maximum: 999999
              minimum: 0
              type: integer
            maxItems: 1000000
            minItems: 1
            type: array
          - type: 'null'
          default: null
          description: only these factors (indices into symmetry.factors)
          title: Factors
        exclude:
          anyOf:
          - items:
              enum:
              - twins
              - leaves
              - other
              type: string
            maxItems: 3
            type: array
          - type: 'null'
          default: null
          description: 'leave out the factors of these kinds (symmetry.summary): twins (the full symmetric
            group on its support), leaves (support in hanging trees), other'
          title: Exclude
        min_cluster_size:
          anyOf:
          - maximum: 1000000
            minimum: 1
            type: integer
          - type: 'null'
          default: null
          description: leave out the factors whose orbits all have fewer nodes (no pattern of theirs has
            a cluster this large)
          title: Min Cluster Size
      required:
      - network
      title: PatternsRequest
      type: object
    PatternsResponse:
      properties:
        num_nodes:
          type: integer
          title: Num Nodes
        group_order:
          type: string
          title: Group Order
        num_factors:
          type: integer
          title: Num Factors
        factors:
          items:
            $ref: '#/components/schemas/PatternsFactor'
          type: array
          title: Factors
        num_filtered:
          type: integer
          title: Num Filtered
          description: factors left out by exclude / min_cluster_size
          default: 0
        limit:
          type: integer
          title: Limit
        next_cursor:
          anyOf:
          - type: string
          - type: 'null'
          title: Next Cursor
      additionalProperties: false
      type: object
      required:
      - num_nodes
      - group_order
      - num_factors
      - factors
      - limit
      title: PatternsResponse
      description: Response of ``POST /v1/patterns``.
    PinnedBlock:
      properties:
        clusters:
          items:
            type: integer
          type: array
          title: Clusters
        pinned:
          items:
            type: boolean
          type: array
          title: Pinned
        eigenvalues:
          items:
            type: number
          type: array
          title: Eigenvalues
        stable:
          anyOf:
          - type: boolean
          - type: 'null'
          title: Stable
        eta:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta
      additionalProperties: false
      type: object
      required:
      - clusters
      - pinned
      - eigenvalues
      title: PinnedBlock
      description: 'One finest transverse block under partial control: eigenvalues of B - G on it (G:
        the gains of the

        clusters its modes live on), whether eps*|mu| is stable for all, and the smallest common eta on
        its

        pinned clusters that makes it so (null with a reason: none pinned, or its unpinned modes stay
        unstable).'
    Predicted:
      properties:
        eta_induce:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta Induce
        eta_control:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta Control
        epsilon_window:
          anyOf:
          - items:
              anyOf:
              - type: number
              - type: 'null'
            type: array
          - type: 'null'
          title: Epsilon Window
        cluster_eta:
          anyOf:
          - items:
              anyOf:
              - type: number
              - type: 'null'
            type: array
          - type: 'null'
          title: Cluster Eta
        cluster_epsilon:
          anyOf:
          - items:
              anyOf:
              - type: number
              - type: 'null'
            type: array
          - type: 'null'
          title: Cluster Epsilon
        reasons:
          additionalProperties:
            type: string
          type: object
          title: Reasons
        trajectory:
          anyOf:
          - $ref: '#/components/schemas/TrajectoryPrediction'
          - type: 'null'
        partial:
          anyOf:
          - $ref: '#/components/schemas/PartialPrediction'
          - type: 'null'
      additionalProperties: false
      type: object
      title: Predicted
      description: 'Predicted thresholds: eqs. (12), (13) and (29) per cluster (``cluster_eta``) when
        the request gives a

        stability, and for an eta sweep ``trajectory`` (engine.trajectory); ``partial`` under partial
        control,

        where eta_induce, eta_control and cluster_eta are those of the same pins (as ``PaperThresholds``).'
    SeedThresholds:
      properties:
        eta_induce:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta Induce
        eta_control:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta Control
        epsilon_window:
          anyOf:
          - items:
              anyOf:
              - type: number
              - type: 'null'
            type: array
          - type: 'null'
          title: Epsilon Window
        cluster_eta:
          anyOf:
          - items:
              anyOf:
              - type: number
              - type: 'null'
            type: array
          - type: 'null'
          title: Cluster Eta
        cluster_epsilon:
          anyOf:
          - items:
              anyOf:
              - type: number
              - type: 'null'
            type: array
          - type: 'null'
          title: Cluster Epsilon
        reasons:
          additionalProperties:
            type: string
          type: object
          title: Reasons
        seed:
          type: integer
          title: Seed
        tolerance:
          anyOf:
          - type: number
          - type: 'null'
          title: Tolerance
          description: absolute lock tolerance used (units of the observed component); null when every
            value diverged
        induce_intervals:
          items:
            items:
              type: number
            type: array
          type: array
          title: Induce Intervals
          description: maximal runs [first, last] of swept values where every cluster is locked (a bounded
            MSF, eq. 10, gives bounded runs)
        control_intervals:
          items:
            items:
              type: number
            type: array
          type: array
          title: Control Intervals
          description: the same for the controllers (eta sweeps)
        diverged:
          items:
            type: number
          type: array
          title: Diverged
          description: swept values whose run diverged
      additionalProperties: false
      type: object
      required:
      - seed
      title: SeedThresholds
      description: The thresholds one seed's sweep measured, with the tolerance it used (``Measured.by_seed``).
    SimulationCreated:
      properties:
        id:
          type: string
          title: Id
        status:
          type: string
          enum:
          - queued
          - running
          - succeeded
          - failed
          - cancelled
          title: Status
        links:
          $ref: '#/components/schemas/Links'
      additionalProperties: false
      type: object
      required:
      - id
      - status
      - links
      title: SimulationCreated
      description: '``202`` answer of ``POST /v1/simulations``.'
    SimulationList:
      properties:
        items:
          items:
            $ref: '#/components/schemas/SimulationStatus'
          type: array
          title: Items
        next_cursor:
          anyOf:
          - type: string
          - type: 'null'
          title: Next Cursor
      additionalProperties: false
      type: object
      required:
      - items
      title: SimulationList
      description: '``GET /v1/simulations``: jobs newest first (with API keys: the caller''s only). ``result``
        is left out

        (null) of the items; ``next_cursor``, when not null, fetches the next page (``?cursor=``).'
    SimulationRequest:
      additionalProperties: false
      description: 'Body of ``POST /v1/simulations``: a verification run of the enlarged network (eqs.
        3-4).


        ``control: null`` runs the network uncontrolled. With ``sweep`` the run is repeated for each value
        of

        ``eta`` or ``epsilon`` (the swept value overrides the one given). ``stability`` is optional and
        only

        feeds ``predicted`` thresholds in the ``result`` event (eqs. 12, 13). Defaults of the times are
        those

        of ``engine.simulate``.'
      properties:
        network:
          $ref: '#/components/schemas/Network'
        pattern:
          discriminator:
            mapping:
              clusters: '#/components/schemas/ClustersPattern'
              equitable: '#/components/schemas/EquitablePattern'
              factors: '#/components/schemas/FactorsPattern'
              orbits: '#/components/schemas/OrbitsPattern'
              subgroup: '#/components/schemas/SubgroupPattern'
            propertyName: kind
          oneOf:
          - $ref: '#/components/schemas/OrbitsPattern'
          - $ref: '#/components/schemas/SubgroupPattern'
          - $ref: '#/components/schemas/ClustersPattern'
          - $ref: '#/components/schemas/EquitablePattern'
          - $ref: '#/components/schemas/FactorsPattern'
          title: Pattern
        model:
          $ref: '#/components/schemas/Model'
        coupling:
          items:
            items:
              maximum: 1000000000000.0
              minimum: -1000000000000.0
              type: number
            maxItems: 32
            minItems: 1
            type: array
          maxItems: 32
          minItems: 1
          title: Coupling
          type: array
        epsilon:
          maximum: 1.0e+150
          minimum: 0.0
          title: Epsilon
          type: number
        control:
          anyOf:
          - $ref: '#/components/schemas/Control'
          - type: 'null'
          default: null
        sweep:
          anyOf:
          - $ref: '#/components/schemas/Sweep'
          - type: 'null'
          default: null
        stability:
          anyOf:
          - $ref: '#/components/schemas/Stability'
          - type: 'null'
          default: null
        t_transient:
          default: 100.0
          maximum: 1000000000.0
          minimum: 0.0
          title: T Transient
          type: number
        t_measure:
          default: 500.0
          exclusiveMinimum: 0.0
          maximum: 1000000000.0
          title: T Measure
          type: number
        dt:
          anyOf:
          - exclusiveMinimum: 0.0
            maximum: 1000000000.0
            type: number
          - type: 'null'
          default: null
          description: 'RK4 step; default: the engine''s step rule'
          title: Dt
        sample_every:
          anyOf:
          - exclusiveMinimum: 0.0
            maximum: 1000000000.0
            type: number
          - type: 'null'
          default: null
          description: time between sample events of a single run; default (t_transient + t_measure)/500
          title: Sample Every
        seed:
          default: 0
          maximum: 4294967295
          minimum: 0
          title: Seed
          type: integer
        seeds:
          anyOf:
          - items:
              maximum: 4294967295
              minimum: 0
              type: integer
            maxItems: 64
            minItems: 1
            type: array
          - type: 'null'
          default: null
          description: 'run the sweep once per seed (initial conditions, noise, mismatch): points stream
            per seed (their `seed` field) and the measured thresholds are the median over the seeds, with
            `spread` [min, max]; instead of `seed`'
          title: Seeds
        noise:
          default: 0.0
          maximum: 1000000000000.0
          minimum: 0.0
          title: Noise
          type: number
        mismatch:
          default: 0.0
          exclusiveMaximum: 1.0
          minimum: 0.0
          title: Mismatch
          type: number
        tolerance:
          anyOf:
          - exclusiveMinimum: 0.0
            maximum: 1000000000000.0
            type: number
          - type: 'null'
          default: null
          description: 'errors below this (units of the observed state component) count as locked; default:
            0.005 x the attractor''s scale measured in the same run (its mean absolute difference)'
          title: Tolerance
        predict_trajectory:
          default: true
          description: 'an eta sweep''s result carries engine.trajectory''s thresholds on the swept range
            (predicted.trajectory), computed after the points: about as much work as the sweep itself
            (docs/benchmarks-service.md); false skips it'
          title: Predict Trajectory
          type: boolean
      required:
      - network
      - model
      - coupling
      - epsilon
      title: SimulationRequest
      type: object
    SimulationResult:
      properties:
        kind:
          type: string
          enum:
          - simulation
          - sweep
          title: Kind
        parameter:
          anyOf:
          - type: string
            enum:
            - eta
            - epsilon
          - type: 'null'
          title: Parameter
        measured:
          anyOf:
          - $ref: '#/components/schemas/Measured'
          - type: 'null'
        predicted:
          anyOf:
          - $ref: '#/components/schemas/Predicted'
          - type: 'null'
        final_cluster_errors:
          anyOf:
          - items:
              anyOf:
              - type: number
              - type: 'null'
            type: array
          - type: 'null'
          title: Final Cluster Errors
          description: 'single run: each cluster''s error (the mean |x_i - xbar_l| over its nodes, on
            the observed component) time-averaged over the t_measure window after t_transient, not its
            value at the last instant; 0 for a single-node cluster'
        final_controller_errors:
          anyOf:
          - items:
              anyOf:
              - type: number
              - type: 'null'
            type: array
          - type: 'null'
          title: Final Controller Errors
          description: 'single run: each cluster''s mean |x_i - x_l''| to its controller, time-averaged
            over the t_measure window like final_cluster_errors'
        final_network_error:
          anyOf:
          - type: number
          - type: 'null'
          title: Final Network Error
          description: 'single run: the mean |x_i - xbar| over all nodes, time-averaged over the t_measure
            window'
        num_samples:
          anyOf:
          - type: integer
          - type: 'null'
          title: Num Samples
        num_points:
          anyOf:
          - type: integer
          - type: 'null'
          title: Num Points
        diverged:
          type: boolean
          title: Diverged
          description: 'a single run whose state diverged: its final errors are null and `reason` says
            where'
          default: false
        reason:
          anyOf:
          - type: string
          - type: 'null'
          title: Reason
      additionalProperties: false
      type: object
      required:
      - kind
      title: SimulationResult
      description: Payload of the ``result`` event and of ``result`` in the job status.
    SimulationStatus:
      properties:
        id:
          type: string
          title: Id
        status:
          type: string
          enum:
          - queued
          - running
          - succeeded
          - failed
          - cancelled
          title: Status
        progress:
          type: number
          maximum: 1.0
          minimum: 0.0
          title: Progress
        result:
          anyOf:
          - $ref: '#/components/schemas/SimulationResult'
          - type: 'null'
        error:
          anyOf:
          - $ref: '#/components/schemas/JobError'
          - type: 'null'
        created_at:
          anyOf:
          - type: number
          - type: 'null'
          title: Created At
        updated_at:
          anyOf:
          - type: number
          - type: 'null'
          title: Updated At
        links:
          anyOf:
          - $ref: '#/components/schemas/Links'
          - type: 'null'
      additionalProperties: false
      type: object
      required:
      - id
      - status
      - progress
      title: SimulationStatus
      description: '``GET /v1/simulations/{id}``.'
    Spread:
      properties:
        eta_induce:
          anyOf:
          - items:
              anyOf:
              - type: number
              - type: 'null'
            type: array
          - type: 'null'
          title: Eta Induce
        eta_control:
          anyOf:
          - items:
              anyOf:
              - type: number
              - type: 'null'
            type: array
          - type: 'null'
          title: Eta Control
        epsilon_window:
          anyOf:
          - items:
              items:
                anyOf:
                - type: number
                - type: 'null'
              type: array
            type: array
          - type: 'null'
          title: Epsilon Window
        cluster_eta:
          anyOf:
          - items:
              items:
                anyOf:
                - type: number
                - type: 'null'
              type: array
            type: array
          - type: 'null'
          title: Cluster Eta
        cluster_epsilon:
          anyOf:
          - items:
              items:
                anyOf:
                - type: number
                - type: 'null'
              type: array
            type: array
          - type: 'null'
          title: Cluster Epsilon
      additionalProperties: false
      type: object
      title: Spread
      description: '[min, max] over the seeds of each measured threshold (null: not reached within the
        sweep).'
    Stability:
      additionalProperties: false
      description: 'Stability of the node model, one of: ``{sigma_c}`` (Λ(σ) < 0 for σ > σ_c), ``{intervals}``

        (bounded stable regions of the MSF), or ``{model, coupling}`` (the service computes the MSF, eq.
        10).'
      properties:
        sigma_c:
          anyOf:
          - exclusiveMinimum: 0.0
            maximum: 1000000000000.0
            type: number
          - type: 'null'
          default: null
          title: Sigma C
        intervals:
          anyOf:
          - items:
              items:
                anyOf:
                - maximum: 1000000000000.0
                  minimum: 0.0
                  type: number
                - type: 'null'
              maxItems: 2
              minItems: 2
              type: array
            maxItems: 1000
            minItems: 1
            type: array
          - type: 'null'
          default: null
          title: Intervals
        model:
          anyOf:
          - $ref: '#/components/schemas/Model'
          - type: 'null'
          default: null
        coupling:
          anyOf:
          - items:
              items:
                maximum: 1000000000000.0
                minimum: -1000000000000.0
                type: number
              maxItems: 32
              minItems: 1
              type: array
            maxItems: 32
            minItems: 1
            type: array
          - type: 'null'
          default: null
          title: Coupling
      title: Stability
      type: object
    SubgroupPattern:
      additionalProperties: false
      description: 'Orbits of the group generated by ``generators``. Each generator is an image list (``g[i]``
        is the

        image of node i) or a list of disjoint cycles (``[[0, 5], [1, 4]]``), the form of

        ``Analysis.symmetry.generators``: an analysis''s generators can be sent back as they are.'
      properties:
        kind:
          const: subgroup
          title: Kind
          type: string
        generators:
          items:
            anyOf:
            - items:
                exclusiveMaximum: 1000000
                minimum: 0
                type: integer
              maxItems: 1000000
              minItems: 1
              type: array
            - items:
                items:
                  exclusiveMaximum: 1000000
                  minimum: 0
                  type: integer
                maxItems: 1000000
                minItems: 1
                type: array
              maxItems: 1000000
              minItems: 1
              type: array
          maxItems: 5000000
          minItems: 1
          title: Generators
          type: array
      required:
      - kind
      - generators
      title: SubgroupPattern
      type: object
    Sweep:
      additionalProperties: false
      description: Sweep one parameter; each value is one time-averaged ``point`` event.
      properties:
        parameter:
          enum:
          - eta
          - epsilon
          title: Parameter
          type: string
        values:
          items:
            maximum: 1000000000000.0
            minimum: 0.0
            type: number
          maxItems: 5000000
          minItems: 1
          title: Values
          type: array
      required:
      - parameter
      - values
      title: Sweep
      type: object
    Symmetry:
      properties:
        group_order:
          type: string
          title: Group Order
          description: exact |Aut|, as a decimal string
        log10_group_order:
          type: number
          title: Log10 Group Order
        generators:
          items:
            items:
              items:
                type: integer
              type: array
            type: array
          type: array
          title: Generators
          description: each generator as a list of cycles (moved points only)
        orbits:
          items:
            items:
              type: integer
            type: array
          type: array
          title: Orbits
        factors:
          items:
            $ref: '#/components/schemas/Factor'
          type: array
          title: Factors
          description: 'the geometric decomposition: Aut is the direct product of these factors; the product
            of their orders is group_order exactly'
        summary:
          anyOf:
          - $ref: '#/components/schemas/SymmetrySummary'
          - type: 'null'
          description: 'the pattern''s clusters and the factors by kind: twins, leaves (hanging trees),
            other'
      additionalProperties: false
      type: object
      required:
      - group_order
      - log10_group_order
      - generators
      - orbits
      title: Symmetry
      description: Automorphism group of the weighted network.
    SymmetrySummary:
      properties:
        num_clusters:
          type: integer
          title: Num Clusters
        num_single_node_clusters:
          type: integer
          title: Num Single Node Clusters
          description: 'clusters of one node: no transverse block, nothing to control'
        num_nontrivial_clusters:
          type: integer
          title: Num Nontrivial Clusters
        clusters:
          $ref: '#/components/schemas/KindCounts'
          description: the non-trivial clusters by kind
        num_factors:
          anyOf:
          - type: integer
          - type: 'null'
          title: Num Factors
        factors:
          anyOf:
          - $ref: '#/components/schemas/KindCounts'
          - type: 'null'
          description: the factors of symmetry.factors by kind
        num_hanging_nodes:
          type: integer
          title: Num Hanging Nodes
          description: nodes outside the 2-core (in hanging trees or tree components)
      additionalProperties: false
      type: object
      required:
      - num_clusters
      - num_single_node_clusters
      - num_nontrivial_clusters
      - clusters
      - num_hanging_nodes
      title: SymmetrySummary
      description: 'The analysed pattern''s clusters and Aut''s factors by kind (engine.kinds): real grids
        are mostly twins

        and leaves. Filters on ``POST /v1/patterns`` (``exclude``, ``min_cluster_size``) leave them out.'
    ThresholdsRequest:
      additionalProperties: false
      description: 'Body of ``POST /v1/thresholds``: trajectory-aware thresholds (Lyapunov exponents along
        the pinned

        quotient trajectory, beyond the paper) beside eqs. (12), (13), (29).'
      properties:
        network:
          $ref: '#/components/schemas/Network'
        pattern:
          discriminator:
            mapping:
              clusters: '#/components/schemas/ClustersPattern'
              equitable: '#/components/schemas/EquitablePattern'
              factors: '#/components/schemas/FactorsPattern'
              orbits: '#/components/schemas/OrbitsPattern'
              subgroup: '#/components/schemas/SubgroupPattern'
            propertyName: kind
          oneOf:
          - $ref: '#/components/schemas/OrbitsPattern'
          - $ref: '#/components/schemas/SubgroupPattern'
          - $ref: '#/components/schemas/ClustersPattern'
          - $ref: '#/components/schemas/EquitablePattern'
          - $ref: '#/components/schemas/FactorsPattern'
          title: Pattern
        model:
          $ref: '#/components/schemas/Model'
        coupling:
          items:
            items:
              maximum: 1000000000000.0
              minimum: -1000000000000.0
              type: number
            maxItems: 32
            minItems: 1
            type: array
          maxItems: 32
          minItems: 1
          title: Coupling
          type: array
        epsilon:
          exclusiveMinimum: 0.0
          maximum: 1.0e+150
          title: Epsilon
          type: number
        stability:
          anyOf:
          - $ref: '#/components/schemas/Stability'
          - type: 'null'
          default: null
          description: 'for the paper''s thresholds and the default eta_max; default: the MSF of model
            and coupling (eq. 10)'
        eta_max:
          anyOf:
          - exclusiveMinimum: 0.0
            maximum: 1000000000000.0
            type: number
          - type: 'null'
          default: null
          description: top of the eta grid; default 1.5 x eq. (13)'s eta_control (every cluster pinned)
            + 1
          title: Eta Max
        t_transient:
          default: 100.0
          maximum: 1000000000.0
          minimum: 0.0
          title: T Transient
          type: number
        t_measure:
          default: 400.0
          exclusiveMinimum: 0.0
          maximum: 1000000000.0
          title: T Measure
          type: number
        seed:
          anyOf:
          - maximum: 4294967295
            minimum: 0
            type: integer
          - type: 'null'
          default: null
          description: one random start; instead of `seeds`
          title: Seed
        seeds:
          anyOf:
          - items:
              maximum: 4294967295
              minimum: 0
              type: integer
            maxItems: 64
            minItems: 1
            type: array
          - type: 'null'
          default: null
          description: 'random starts (initial conditions, perturbation directions): the exponents are
            averaged over them and the quotient''s lock is their median; default 0..7 (eight), as many
            seeds as a sweep''s measured median needs'
          title: Seeds
        decay_rate:
          default: 0.0
          description: thresholds where the largest exponent falls below -decay_rate; 0 is the stability
            boundary (`finite_time` reads the rate of a simulation run)
          maximum: 1000000000000.0
          minimum: 0.0
          title: Decay Rate
          type: number
        tolerance:
          default: 0.005
          description: 'relative lock tolerance: the quotient counts as locked to its controllers below
            tolerance x their attractor''s scale (engine.simulate''s default, 0.005)'
          exclusiveMaximum: 1.0
          exclusiveMinimum: 0.0
          title: Tolerance
          type: number
        run_transient:
          anyOf:
          - exclusiveMinimum: 0.0
            maximum: 1000000000.0
            type: number
          - type: 'null'
          default: 100.0
          description: '`finite_time` predicts a simulation with this transient, measuring window `run_measure`
            and `tolerance`: the thresholds where an error decaying at the exponent, averaged over the
            window, falls below tolerance; null: not read'
          title: Run Transient
        run_measure:
          default: 500.0
          description: 'the measuring window of the simulation `finite_time` predicts (a sweep''s t_measure;
            0: its error read at the end of the transient)'
          maximum: 1000000000.0
          minimum: 0.0
          title: Run Measure
          type: number
        lock_transient:
          anyOf:
          - maximum: 1000000000.0
            minimum: 0.0
            type: number
          - type: 'null'
          default: null
          description: 'the locks of the stability boundary are read after this transient, in a second
            run of the controllers, the quotient and the bursts; default 10 x t_transient; at most t_transient:
            no second run'
          title: Lock Transient
        clusters:
          anyOf:
          - items:
              maximum: 999999
              minimum: 0
              type: integer
            maxItems: 1000000
            minItems: 1
            type: array
          - type: 'null'
          default: null
          description: 'partial control: pin only these clusters (at the eta of the grid); default every
            cluster'
          title: Clusters
      required:
      - network
      - model
      - coupling
      - epsilon
      title: ThresholdsRequest
      type: object
    ThresholdsResult:
      properties:
        eta_induce:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta Induce
          description: the larger of eta_induce_exponents and eta_burst_lock
        eta_induce_error:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta Induce Error
        eta_induce_exponents:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta Induce Exponents
          description: where every transverse exponent along the pinned quotient falls below -decay_rate
        eta_control:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta Control
          description: the larger of eta_control_exponents and eta_quotient_lock
        eta_control_error:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta Control Error
        eta_control_exponents:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta Control Exponents
          description: where every exponent along the controllers' trajectory falls below -decay_rate
        eta_quotient_lock:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta Quotient Lock
          description: from which the pinned quotient, integrated from random starts, stays within tolerance
            of its controllers after t_transient or after lock_transient (median over the seeds)
        eta_quotient_lock_error:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta Quotient Lock Error
        quotient_lock_by_seed:
          items:
            anyOf:
            - type: number
            - type: 'null'
          type: array
          title: Quotient Lock By Seed
          description: 'each seed''s quotient lock (null: never locked on the grid)'
        eta_burst_lock:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta Burst Lock
          description: from which the blocks' finite copies along the pinned quotient (the bursts), from
            random starts, stay within tolerance of the quotient, read as eta_quotient_lock
        eta_burst_lock_error:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta Burst Lock Error
        burst_lock_by_seed:
          items:
            anyOf:
            - type: number
            - type: 'null'
          type: array
          title: Burst Lock By Seed
        cluster_thresholds:
          items:
            $ref: '#/components/schemas/ClusterCrossing'
          type: array
          title: Cluster Thresholds
        finite_time:
          anyOf:
          - $ref: '#/components/schemas/FiniteTimeThresholds'
          - type: 'null'
        eta_induce_upper:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta Induce Upper
          description: 'end of a bounded stable region (exponents positive again or divergence above it);
            null: stable up to eta_max'
        eta_control_upper:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta Control Upper
        paper:
          $ref: '#/components/schemas/PaperThresholds'
        eta_grid:
          items:
            type: number
          type: array
          title: Eta Grid
          description: every eta integrated, ascending
        induce_exponent:
          items:
            anyOf:
            - type: number
            - type: 'null'
          type: array
          title: Induce Exponent
          description: largest transverse exponent along the quotient trajectory, per eta
        control_exponent:
          items:
            anyOf:
            - type: number
            - type: 'null'
          type: array
          title: Control Exponent
          description: largest exponent of all modes along the controllers, per eta
        quotient_error:
          items:
            anyOf:
            - type: number
            - type: 'null'
          type: array
          title: Quotient Error
          description: 'the quotient''s time-averaged distance to its controllers over their attractor''s
            scale, per eta (median over the seeds; null: diverged)'
        burst_error:
          items:
            anyOf:
            - type: number
            - type: 'null'
          type: array
          title: Burst Error
          description: 'the bursts'' time-averaged distance to the quotient over its attractor''s scale,
            per eta (median over the seeds; null: diverged)'
        epsilon:
          type: number
          title: Epsilon
        t_transient:
          type: number
          title: T Transient
        t_measure:
          type: number
          title: T Measure
        dt:
          type: number
          title: Dt
        seed:
          type: integer
          title: Seed
          description: the first of `seeds`
        seeds:
          items:
            type: integer
          type: array
          title: Seeds
        decay_rate:
          type: number
          title: Decay Rate
          default: 0.0
        tolerance:
          type: number
          title: Tolerance
          default: 0.005
        reasons:
          additionalProperties:
            type: string
          type: object
          title: Reasons
      additionalProperties: false
      type: object
      required:
      - paper
      - epsilon
      - t_transient
      - t_measure
      - dt
      - seed
      title: ThresholdsResult
      description: 'Response of ``POST /v1/thresholds``: where the largest Lyapunov exponents along the
        controllers'' and

        the clusters'' pinned trajectories cross 0 (each with an error bar), and ``paper`` (eqs. 12, 13,
        29).'
    TrajectoryPrediction:
      properties:
        eta_induce:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta Induce
        eta_induce_error:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta Induce Error
        eta_control:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta Control
        eta_control_error:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta Control Error
        eta_quotient_lock:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta Quotient Lock
          description: from which the pinned quotient stays within the sweep's tolerance of its controllers
            (median over the seeds); eta_control is at least this
        eta_burst_lock:
          anyOf:
          - type: number
          - type: 'null'
          title: Eta Burst Lock
          description: from which the blocks' finite copies along the pinned quotient stay within the
            sweep's tolerance of it (median over the seeds); eta_induce is at least this
        cluster_thresholds:
          items:
            $ref: '#/components/schemas/ClusterCrossing'
          type: array
          title: Cluster Thresholds
        seeds:
          items:
            type: integer
          type: array
          title: Seeds
          description: the sweep's seeds, over which the exponents are averaged
        decay_rate:
          anyOf:
          - type: number
          - type: 'null'
          title: Decay Rate
          description: 'the exponents asked for are below -decay_rate: the rate that leaves an error of
            the attractor''s size at the relative tolerance, averaged over this sweep''s measuring window
            after its transient; 0 (the stability boundary) with an absolute tolerance'
        reasons:
          additionalProperties:
            type: string
          type: object
          title: Reasons
      additionalProperties: false
      type: object
      title: TrajectoryPrediction
      description: 'engine.trajectory''s thresholds on a sweep''s range (Lyapunov exponents along the
        pinned quotient

        trajectory, beyond the paper), each with its error bar.'
    TransverseBlock:
      properties:
        clusters:
          items:
            type: integer
          type: array
          title: Clusters
        eigenvalues:
          items:
            type: number
          type: array
          title: Eigenvalues
        complete:
          type: boolean
          title: Complete
          description: 'false for a block too large to diagonalise: then `eigenvalues` are the few nearest
            0 and the most negative one, all that the thresholds use'
          default: true
      additionalProperties: false
      type: object
      required:
      - clusters
      - eigenvalues
      title: TransverseBlock
      description: 'One block of the finest orthogonal simultaneous block decomposition of B = T''WT and
        the cluster

        projectors (Zhang & Motter 2020; erratum 8 of docs/paper-notes.md):

        the clusters it touches and its eigenvalues (descending).'
    ValidationError:
      properties:
        loc:
          items:
            anyOf:
            - type: string
            - type: integer
          type: array
          title: Location
        msg:
          type: string
          title: Message
        type:
          type: string
          title: Error Type
        input:
          title: Input
        ctx:
          type: object
          title: Context
      type: object
      required:
      - loc
      - msg
      - type
      title: ValidationError
    ValidationErrorItem:
      properties:
        loc:
          items:
            anyOf:
            - type: string
            - type: integer
          type: array
          title: Loc
        msg:
          type: string
          title: Msg
        type:
          type: string
          title: Type
          default: value_error
      additionalProperties: false
      type: object
      required:
      - loc
      - msg
      title: ValidationErrorItem
      description: One reason a request was rejected; ``loc`` is the path of the offending field.
    ValidationErrorResponse:
      properties:
        detail:
          items:
            $ref: '#/components/schemas/ValidationErrorItem'
          type: array
          title: Detail
      additionalProperties: false
      type: object
      required:
      - detail
      title: ValidationErrorResponse
      description: '422: every item names the field (``loc``) and the reason (``msg``); large inputs are
        not echoed.'
  securitySchemes:
    HTTPBearer:
      type: http
      description: an API key of API_KEYS, when the service sets them
      scheme: bearer
