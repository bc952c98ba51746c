openapi: 3.0.3
info:
  title: sabat serve
  version: "1"
  description: |
    The HTTP API of `sabat serve` (docs/serve.md): sabat's own JSON API
    (runs, progress, results, the data folder's result files, coastlines)
    and the Tawhiri API version 1 compatible prediction endpoint
    (cuspaceflight/tawhiri docs/api.rst).
servers:
  - url: http://127.0.0.1:8080
components:
  schemas:
    Error:
      type: object
      required: [error]
      properties:
        error:
          type: object
          required: [status, type, message]
          properties:
            status: {type: integer, example: 400}
            type: {type: string, example: InputError}
            message: {type: string, example: "ensembles/gfs-2011-01-15-ensemble.toml with the request's config:3: members = \"many\": expected an integer, got a string"}
    RunRequest:
      type: object
      required: [kind]
      additionalProperties: false
      properties:
        kind: {type: string, enum: [ensemble, window]}
        example: {type: string, description: "a .toml file in the data folder", example: ensembles/gfs-2011-01-15-ensemble.toml}
        config:
          type: object
          description: keys of the ensemble / window / flight files (docs/ensemble-file.md, docs/window-file.md), merged into the example
          example: {members: 50, seed: 3}
    RunStatus:
      type: object
      required: [id, kind, state, done, total, fraction]
      properties:
        id: {type: string, example: 20261220T153719-1}
        kind: {type: string, enum: [ensemble, window]}
        source: {type: string}
        state: {type: string, enum: [queued, running, done, failed, cancelled]}
        done: {type: integer, description: members (ensemble) or candidates (window) done}
        total: {type: integer}
        members: {type: integer}
        fraction: {type: number}
        submitted: {type: string, format: date-time}
        elapsed_s: {type: number}
        rate_per_s: {type: number}
        rate_unit: {type: string, enum: [members/s, candidates/s]}
        eta_s: {type: number, nullable: true}
        message: {type: string}
        result:
          type: object
          properties:
            file: {type: string, example: results/20261220T153719-1.h5}
            summary: {type: string}
            geojson: {type: string}
            bands: {type: string}
            members: {type: string}
            hdf5: {type: string}
    FeatureCollection:
      type: object
      description: GeoJSON (RFC 7946); properties name, kind (track, launch, landing, mean_landing, ellipse, probability_cell, recovery_area, forbidden_zone), description, and member, sigma, probability where they apply
      properties:
        type: {type: string, enum: [FeatureCollection]}
        features: {type: array, items: {type: object}}
    TawhiriPoint:
      type: object
      required: [altitude, datetime, latitude, longitude]
      properties:
        altitude: {type: number, description: "m above sea level"}
        datetime: {type: string, format: date-time}
        latitude: {type: number}
        longitude: {type: number, description: "0..360"}
    TawhiriMetadata:
      type: object
      required: [start_datetime, complete_datetime]
      properties:
        start_datetime: {type: string, format: date-time}
        complete_datetime: {type: string, format: date-time}
    TawhiriResponse:
      type: object
      required: [request, prediction, metadata]
      properties:
        request:
          type: object
          description: the parameters with defaults filled in, dataset and version 1
        prediction:
          type: array
          items:
            type: object
            required: [stage, trajectory]
            properties:
              stage: {type: string, enum: [ascent, descent, float]}
              trajectory: {type: array, items: {$ref: "#/components/schemas/TawhiriPoint"}}
        metadata: {$ref: "#/components/schemas/TawhiriMetadata"}
        landing_spread:
          type: object
          description: sabat_zero_pressure only; n, members, kept, mean_latitude, mean_longitude, cep50_km, cep90_km, ellipses (probability, semi_major_km, semi_minor_km, azimuth_deg)
    TawhiriError:
      type: object
      required: [error, metadata]
      properties:
        error:
          type: object
          required: [type, description]
          properties:
            type: {type: string, enum: [RequestException, InvalidDatasetException, PredictionException, InternalException, NotYetImplementedException]}
            description: {type: string, example: "Parameter 'launch_datetime' not provided in request."}
        metadata: {$ref: "#/components/schemas/TawhiriMetadata"}
  parameters:
    RunId: {name: id, in: path, required: true, schema: {type: string}}
    View: {name: view, in: path, required: true, schema: {type: string, enum: [summary, bands, members, geojson, download]}}
    Candidate: {name: candidate, in: query, required: false, schema: {type: integer, minimum: 0}, description: "window: the candidate shown (default: the best ranked)"}
  responses:
    Error:
      description: an error
      content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
paths:
  /api/health:
    get:
      summary: server status and version
      responses:
        "200": {description: ok, content: {application/json: {schema: {type: object, properties: {status: {type: string}, version: {type: string}, data: {type: string}}}}}}
  /api/examples:
    get:
      summary: the ensemble and window files of DATA/ensembles
      responses:
        "200": {description: ok, content: {application/json: {schema: {type: object, properties: {examples: {type: array, items: {type: object, properties: {example: {type: string}, kind: {type: string}, name: {type: string}, members: {type: integer}}}}}}}}}
  /api/files:
    get:
      summary: the result files (.h5) of DATA and DATA/results
      responses:
        "200": {description: ok, content: {application/json: {schema: {type: object, properties: {files: {type: array, items: {type: object, properties: {path: {type: string}, bytes: {type: integer}, file_type: {type: string, nullable: true}, name: {type: string, nullable: true}}}}}}}}}
  /api/files/{view}:
    get:
      summary: a view of a result file
      parameters:
        - $ref: "#/components/parameters/View"
        - {name: path, in: query, required: true, schema: {type: string}, description: relative to the data folder}
        - $ref: "#/components/parameters/Candidate"
      responses:
        "200": {description: "summary, bands, members (JSON), geojson (application/geo+json) or the HDF5 file (application/x-hdf5)"}
        "400": {$ref: "#/components/responses/Error"}
        "403": {$ref: "#/components/responses/Error"}
        "404": {$ref: "#/components/responses/Error"}
        "422": {$ref: "#/components/responses/Error"}
  /api/runs:
    get:
      summary: every run of this server
      responses:
        "200": {description: ok, content: {application/json: {schema: {type: object, properties: {runs: {type: array, items: {$ref: "#/components/schemas/RunStatus"}}}}}}}
    post:
      summary: submit an ensemble or window run
      requestBody:
        required: true
        content: {application/json: {schema: {$ref: "#/components/schemas/RunRequest"}}}
      responses:
        "202": {description: accepted (Location header), content: {application/json: {schema: {$ref: "#/components/schemas/RunStatus"}}}}
        "400": {$ref: "#/components/responses/Error"}
        "413": {$ref: "#/components/responses/Error"}
        "429": {$ref: "#/components/responses/Error"}
  /api/runs/{id}:
    parameters: [{$ref: "#/components/parameters/RunId"}]
    get:
      summary: status of a run (long polling with wait)
      parameters:
        - {name: wait, in: query, required: false, schema: {type: number, minimum: 0, maximum: 10}}
      responses:
        "200": {description: ok, content: {application/json: {schema: {$ref: "#/components/schemas/RunStatus"}}}}
        "404": {$ref: "#/components/responses/Error"}
    delete:
      summary: cancel a run
      responses:
        "202": {description: cancelling, content: {application/json: {schema: {$ref: "#/components/schemas/RunStatus"}}}}
        "404": {$ref: "#/components/responses/Error"}
  /api/runs/{id}/cancel:
    parameters: [{$ref: "#/components/parameters/RunId"}]
    post:
      summary: cancel a run (as DELETE)
      responses:
        "202": {description: cancelling}
  /api/runs/{id}/events:
    parameters: [{$ref: "#/components/parameters/RunId"}]
    get:
      summary: "Server-Sent Events: event progress (data: RunStatus) at each change, event end with the final status"
      responses:
        "200": {description: the stream, content: {text/event-stream: {schema: {type: string}}}}
        "404": {$ref: "#/components/responses/Error"}
  /api/runs/{id}/{view}:
    parameters:
      - $ref: "#/components/parameters/RunId"
      - $ref: "#/components/parameters/View"
      - $ref: "#/components/parameters/Candidate"
    get:
      summary: a view of the run's result file
      responses:
        "200": {description: "as /api/files/{view}"}
        "404": {$ref: "#/components/responses/Error"}
        "409": {$ref: "#/components/responses/Error"}
  /api/coastlines:
    get:
      summary: GSHHG shorelines as GeoJSON
      parameters:
        - {name: bbox, in: query, required: false, schema: {type: string, example: "76,81,10,30"}, description: "south,north,west,east [deg]"}
        - {name: resolution, in: query, required: false, schema: {type: string, enum: [c, l, i], default: l}}
      responses:
        "200": {description: ok, content: {application/json: {schema: {$ref: "#/components/schemas/FeatureCollection"}}}}
        "400": {$ref: "#/components/responses/Error"}
  /api/v1/:
    get:
      summary: Tawhiri API v1 compatible prediction
      parameters:
        - {name: profile, in: query, schema: {type: string, enum: [standard_profile, float_profile, sabat_zero_pressure], default: standard_profile}}
        - {name: dataset, in: query, schema: {type: string, format: date-time}}
        - {name: launch_latitude, in: query, required: true, schema: {type: number, minimum: -90, maximum: 90}}
        - {name: launch_longitude, in: query, required: true, schema: {type: number, minimum: -180, maximum: 360}}
        - {name: launch_datetime, in: query, required: true, schema: {type: string, format: date-time}}
        - {name: launch_altitude, in: query, schema: {type: number}}
        - {name: ascent_rate, in: query, schema: {type: number, exclusiveMinimum: true, minimum: 0}}
        - {name: burst_altitude, in: query, schema: {type: number}}
        - {name: descent_rate, in: query, schema: {type: number, exclusiveMinimum: true, minimum: 0}}
        - {name: float_altitude, in: query, schema: {type: number}}
        - {name: stop_datetime, in: query, schema: {type: string, format: date-time}}
        - {name: ensemble, in: query, schema: {type: string}, description: sabat_zero_pressure}
        - {name: members, in: query, schema: {type: integer, minimum: 1, maximum: 200}, description: sabat_zero_pressure}
      responses:
        "200": {description: the prediction, content: {application/json: {schema: {$ref: "#/components/schemas/TawhiriResponse"}}}}
        "400": {description: RequestException, content: {application/json: {schema: {$ref: "#/components/schemas/TawhiriError"}}}}
        "404": {description: InvalidDatasetException, content: {application/json: {schema: {$ref: "#/components/schemas/TawhiriError"}}}}
        "429": {description: "InternalException: the zero-pressure ensembles are busy", content: {application/json: {schema: {$ref: "#/components/schemas/TawhiriError"}}}}
        "500": {description: PredictionException or InternalException, content: {application/json: {schema: {$ref: "#/components/schemas/TawhiriError"}}}}
