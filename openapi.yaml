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
      summary: Healthz
      description: 'Liveness: the process answers (HEAD too, for load balancers that probe with it).'
      operationId: healthz_healthz_get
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
      summary: Healthz
      description: 'Liveness: the process answers (HEAD too, for load balancers that probe with it).'
      operationId: healthz_head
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
      summary: Readyz
      description: 'Readiness: Redis answers and the engine pool is up.'
      operationId: readyz_readyz_get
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
      summary: Metrics Route
      description: 'Prometheus metrics: request latency, queue depth, jobs by state, worker heartbeats,
        pool load.


        Needs a key when API_KEYS is set, since it names workers and their hosts (a Prometheus scrape
        config

        sends one with ``authorization: {credentials: <key>}``).'
      operationId: metrics_route_metrics_get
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
      operationId: list_models_v1_models_get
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
      operationId: create_analysis_v1_analyses_post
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
  /v1/msf:
    post:
      tags:
      - analysis
      summary: Create Msf
      description: 'The master stability function Λ(σ) of eq. (10), its stable intervals and σ_c. Body:
        ``MSFRequest``.'
      operationId: create_msf_v1_msf_post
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
  /v1/simulations:
    post:
      tags:
      - simulations
      summary: Create Simulation
      description: 'Queue a verification simulation of the enlarged network (eqs. 3-4); a sweep is split
        into tasks

        that several workers share. Follow it at ``links.events``. Body: ``SimulationRequest``.'
      operationId: create_simulation_v1_simulations_post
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
      operationId: list_simulations_v1_simulations_get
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
      operationId: get_simulation_v1_simulations__job_id__get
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
      operationId: cancel_simulation_v1_simulations__job_id__delete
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
  /v1/simulations/{job_id}/events:
    get:
      tags:
      - simulations
      summary: Simulation Events
      description: 'The job''s events as ``text/event-stream``; ids are Redis stream ids. Reconnect with

        ``Last-Event-ID`` to get exactly the events after it. The stream closes after ``end``. A Last-Event-ID

        that is not a Redis stream id ``<ms>-<seq>`` with both parts at most 2**64 - 1 is a 422.'
      operationId: simulation_events_v1_simulations__job_id__events_get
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
          description: 'server-sent events: sample, point, progress, result, error, end'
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
              orbits: '#/components/schemas/OrbitsPattern'
              subgroup: '#/components/schemas/SubgroupPattern'
            propertyName: kind
          oneOf:
          - $ref: '#/components/schemas/OrbitsPattern'
          - $ref: '#/components/schemas/SubgroupPattern'
          - $ref: '#/components/schemas/ClustersPattern'
          - $ref: '#/components/schemas/EquitablePattern'
          title: Pattern
        stability:
          anyOf:
          - $ref: '#/components/schemas/Stability'
          - type: 'null'
          default: null
        epsilon:
          anyOf:
          - exclusiveMinimum: 0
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
      description: 'Pinning control of eqs. (3)-(4): one controller per cluster, gain η.'
      properties:
        eta:
          minimum: 0
          title: Eta
          type: number
      required:
      - eta
      title: Control
      type: object
    EquitablePattern:
      additionalProperties: false
      description: The coarsest admissible (equitable) partition, by colour refinement.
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
            minimum: 0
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
          minimum: 0
          title: T Transient
          type: number
        t_measure:
          default: 1000.0
          exclusiveMinimum: 0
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
      description: One of ``{num_nodes, edges}`` or ``{adjacency}`` (DESIGN.md §2). W is the Laplacian
        (paper, Sec. II).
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
              orbits: '#/components/schemas/OrbitsPattern'
              subgroup: '#/components/schemas/SubgroupPattern'
            propertyName: kind
          oneOf:
          - $ref: '#/components/schemas/OrbitsPattern'
          - $ref: '#/components/schemas/SubgroupPattern'
          - $ref: '#/components/schemas/ClustersPattern'
          - $ref: '#/components/schemas/EquitablePattern'
          title: Pattern
        model:
          $ref: '#/components/schemas/Model'
        coupling:
          items:
            items:
              type: number
            maxItems: 32
            minItems: 1
            type: array
          maxItems: 32
          minItems: 1
          title: Coupling
          type: array
        epsilon:
          minimum: 0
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
          minimum: 0
          title: T Transient
          type: number
        t_measure:
          default: 500.0
          exclusiveMinimum: 0
          title: T Measure
          type: number
        dt:
          anyOf:
          - exclusiveMinimum: 0
            type: number
          - type: 'null'
          default: null
          description: 'RK4 step; default: the engine''s step rule'
          title: Dt
        sample_every:
          anyOf:
          - exclusiveMinimum: 0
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
        noise:
          default: 0.0
          minimum: 0
          title: Noise
          type: number
        mismatch:
          default: 0.0
          minimum: 0
          title: Mismatch
          type: number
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
          - $ref: '#/components/schemas/Thresholds'
          - type: 'null'
        predicted:
          anyOf:
          - $ref: '#/components/schemas/Thresholds'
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
        final_controller_errors:
          anyOf:
          - items:
              anyOf:
              - type: number
              - type: 'null'
            type: array
          - type: 'null'
          title: Final Controller Errors
        final_network_error:
          anyOf:
          - type: number
          - type: 'null'
          title: Final Network Error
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
    Stability:
      additionalProperties: false
      description: 'Stability of the node model, one of: ``{sigma_c}`` (Λ(σ) < 0 for σ > σ_c), ``{intervals}``

        (bounded stable regions of the MSF), or ``{model, coupling}`` (the service computes the MSF, eq.
        10).'
      properties:
        sigma_c:
          anyOf:
          - exclusiveMinimum: 0
            type: number
          - type: 'null'
          default: null
          title: Sigma C
        intervals:
          anyOf:
          - items:
              items:
                anyOf:
                - type: number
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
      description: 'Orbits of the group generated by ``generators`` (image lists: ``g[i]`` is the image
        of node i).'
      properties:
        kind:
          const: subgroup
          title: Kind
          type: string
        generators:
          items:
            items:
              exclusiveMaximum: 1000000
              minimum: 0
              type: integer
            maxItems: 1000000
            minItems: 1
            type: array
          maxItems: 1000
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
            minimum: 0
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
      additionalProperties: false
      type: object
      required:
      - group_order
      - log10_group_order
      - generators
      - orbits
      title: Symmetry
      description: Automorphism group of the weighted network.
    Thresholds:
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
      additionalProperties: false
      type: object
      title: Thresholds
      description: 'Thresholds of a sweep: measured from the simulation or predicted by eqs. (12), (13).


        For an eta sweep: ``eta_induce`` (the lowest η from which every cluster stays synchronized) and

        ``eta_control`` (from which the controllers'' pattern is followed); ``cluster_eta`` per cluster.

        For an epsilon sweep: the window ``epsilon_window`` and ``cluster_epsilon`` per cluster.'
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
      additionalProperties: false
      type: object
      required:
      - clusters
      - eigenvalues
      title: TransverseBlock
      description: 'One block of the actual block structure of B = T''WT (errata 8): the clusters it couples.'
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
