openapi: 3.1.0
info:
  title: Prot2Prot render service
  version: 0.1.0
  summary: Photorealistic images of macromolecules from PDB/mmCIF structures.
  description: |
    Loads a structure (upload, inline text, or PDB/AlphaFold ID fetched from a
    configurable mirror), places the camera from a viewport, draws the
    Prot2Prot sketch, runs the trained generator for the chosen style and
    returns a PNG. Every error is `application/problem+json` (RFC 9457).
  license:
    name: Apache-2.0
    identifier: Apache-2.0
servers:
  - url: http://127.0.0.1:8080
paths:
  /v1/render:
    get:
      operationId: renderGet
      summary: Render a structure by ID (cacheable; for curl and browsers).
      parameters:
        - {name: pdb_id, in: query, required: true, schema: {$ref: '#/components/schemas/StructureId'}}
        - name: viewport
          in: query
          description: The viewport as JSON text (see the Viewport schema), e.g. {"fit":true}.
          schema: {type: string}
        - {name: style, in: query, schema: {$ref: '#/components/schemas/Style'}}
        - {name: size, in: query, schema: {$ref: '#/components/schemas/Size'}}
        - {name: color, in: query, schema: {$ref: '#/components/schemas/Color'}}
        - {name: color_strength, in: query, schema: {$ref: '#/components/schemas/ColorStrength'}}
        - {name: color_blend, in: query, schema: {$ref: '#/components/schemas/ColorBlend'}}
        - {name: waters, in: query, schema: {type: boolean, default: false}, description: 'Keep water molecules.'}
        - {name: hydrogens, in: query, schema: {type: boolean, default: true}, description: 'Keep hydrogens.'}
        - {name: hetero, in: query, schema: {type: boolean, default: true}, description: 'Keep hetero groups (ligands, ions).'}
        - {name: chains, in: query, schema: {type: string}, description: 'Comma-separated chain ids to keep, e.g. A,B.'}
        - {name: frame, in: query, schema: {$ref: '#/components/schemas/Frame'}}
        - {name: output, in: query, schema: {$ref: '#/components/schemas/Output'}}
        - {name: If-None-Match, in: header, schema: {type: string}, description: 'An ETag from an earlier response.'}
      responses:
        '200': {$ref: '#/components/responses/Png'}
        '304': {$ref: '#/components/responses/NotModified'}
        '400': {$ref: '#/components/responses/Problem'}
        '404': {$ref: '#/components/responses/Problem'}
        '413': {$ref: '#/components/responses/Problem'}
        '422': {$ref: '#/components/responses/Problem'}
        '500': {$ref: '#/components/responses/Problem'}
        '502': {$ref: '#/components/responses/Problem'}
        '503': {$ref: '#/components/responses/Unavailable'}
    post:
      operationId: renderPost
      summary: Render an uploaded structure, inline text, or an ID.
      parameters:
        - {name: If-None-Match, in: header, schema: {type: string}}
      requestBody:
        required: true
        content:
          multipart/form-data:
            schema:
              type: object
              required: [structure]
              properties:
                structure:
                  type: string
                  contentMediaType: application/octet-stream
                  description: PDB or mmCIF file, plain or gzip (format detected from content).
                options:
                  $ref: '#/components/schemas/RenderOptions'
            encoding:
              options: {contentType: application/json}
          application/json:
            schema:
              allOf:
                - $ref: '#/components/schemas/RenderOptions'
                - type: object
                  properties:
                    pdb_id: {$ref: '#/components/schemas/StructureId'}
                    structure: {type: string, description: Inline PDB or mmCIF text.}
              description: Exactly one of pdb_id or structure, plus render options.
      responses:
        '200': {$ref: '#/components/responses/Png'}
        '304': {$ref: '#/components/responses/NotModified'}
        '400': {$ref: '#/components/responses/Problem'}
        '404': {$ref: '#/components/responses/Problem'}
        '413': {$ref: '#/components/responses/Problem'}
        '415': {$ref: '#/components/responses/Problem'}
        '422': {$ref: '#/components/responses/Problem'}
        '500': {$ref: '#/components/responses/Problem'}
        '502': {$ref: '#/components/responses/Problem'}
        '503': {$ref: '#/components/responses/Unavailable'}
  /v1/animations:
    post:
      operationId: animationCreate
      summary: Start an animation job (still, rock, turntable or zoom) — each frame one render.
      description: >-
        The same structure and options as POST /v1/render (JSON), plus `animation`, `format` and `fps`.
        Frames share the render queue with single renders, one frame per turn. Limits: frames,
        size × size × frames, unfinished jobs per client, retained result bytes and time (service flags).
      requestBody:
        required: true
        content:
          multipart/form-data:
            schema:
              type: object
              required: [structure]
              properties:
                structure:
                  type: string
                  contentMediaType: application/octet-stream
                  description: PDB or mmCIF file, plain or gzip.
                options:
                  description: The JSON body's fields except pdb_id and structure.
                  type: object
            encoding:
              options: {contentType: application/json}
          application/json:
            schema:
              allOf:
                - $ref: '#/components/schemas/RenderOptions'
                - type: object
                  properties:
                    pdb_id: {$ref: '#/components/schemas/StructureId'}
                    structure: {type: string, description: Inline PDB or mmCIF text.}
                    animation: {$ref: '#/components/schemas/AnimationSpec'}
                    format: {enum: [apng, gif, mp4, zip], default: apng}
                    fps: {type: integer, minimum: 1, maximum: 100, default: 12}
      responses:
        '202':
          description: Accepted; poll the Location.
          headers:
            Location: {schema: {type: string}, description: '/v1/animations/{id}'}
          content:
            application/json: {schema: {$ref: '#/components/schemas/AnimationStatus'}}
        '400': {$ref: '#/components/responses/Problem'}
        '404': {$ref: '#/components/responses/Problem'}
        '413': {$ref: '#/components/responses/Problem'}
        '415': {$ref: '#/components/responses/Problem'}
        '422': {$ref: '#/components/responses/Problem'}
        '429': {$ref: '#/components/responses/Unavailable'}
        '503': {$ref: '#/components/responses/Unavailable'}
  /v1/animations/{id}:
    parameters:
      - {name: id, in: path, required: true, schema: {type: string}}
    get:
      operationId: animationStatus
      summary: State and progress of an animation job.
      responses:
        '200':
          description: The job.
          content:
            application/json: {schema: {$ref: '#/components/schemas/AnimationStatus'}}
        '404': {$ref: '#/components/responses/Problem'}
    delete:
      operationId: animationDelete
      summary: Cancel a job and drop its result.
      responses:
        '204': {description: Cancelled and forgotten.}
        '404': {$ref: '#/components/responses/Problem'}
  /v1/animations/{id}/result:
    parameters:
      - {name: id, in: path, required: true, schema: {type: string}}
    get:
      operationId: animationResult
      summary: The finished animation file.
      responses:
        '200':
          description: The file (APNG, GIF, MP4 or zip of PNG frames).
          content:
            image/apng: {schema: {type: string}}
            image/gif: {schema: {type: string}}
            video/mp4: {schema: {type: string}}
            application/zip: {schema: {type: string}}
        '400': {description: 'The job failed on its input: the problem it failed with.', $ref: '#/components/responses/Problem'}
        '404': {$ref: '#/components/responses/Problem'}
        '409': {$ref: '#/components/responses/Problem'}
        '422': {$ref: '#/components/responses/Problem'}
        '500': {$ref: '#/components/responses/Problem'}
  /v1/styles:
    get:
      operationId: styles
      summary: Styles, sizes, descriptions of each look, colorization ranges.
      responses:
        '200':
          description: From the model manifest.
          content:
            application/json:
              schema:
                type: object
                required: [styles, colorize]
                properties:
                  styles:
                    type: array
                    items:
                      type: object
                      required: [style, display_name, description, sizes, models]
                      properties:
                        style: {type: string}
                        display_name: {type: string}
                        description: {type: string}
                        sizes: {type: array, items: {type: integer}}
                        models:
                          type: array
                          items:
                            type: object
                            required: [id, sizes, backend, sketch_version, sha256]
                            properties:
                              id: {type: string}
                              sizes: {type: array, items: {type: integer}}
                              backend: {$ref: '#/components/schemas/Backend'}
                              sketch_version: {type: string}
                              sha256: {type: string}
                              quality: {}
                  colorize: {type: object}
  /healthz:
    get:
      operationId: healthz
      summary: Liveness.
      responses:
        '200':
          description: The process is up.
          content:
            application/json:
              schema: {type: object, required: [status], properties: {status: {const: ok}}}
  /readyz:
    get:
      operationId: readyz
      summary: Readiness — every model loaded and passed its reference check.
      responses:
        '200':
          description: Ready.
          content:
            application/json:
              schema:
                type: object
                required: [ready, models]
                properties:
                  ready: {const: true}
                  openvino_unavailable:
                    description: Why the OpenVINO plugin is not in use (null when it is, or when --ep cpu).
                    type: [string, 'null']
                  models:
                    type: array
                    items:
                      type: object
                      required: [id, ep, precision, reference, fallbacks]
                      properties:
                        id: {type: string}
                        ep: {enum: [openvino, cpu]}
                        precision: {enum: [f32, bf16]}
                        reference:
                          description: The golden-output check on the backend that serves the model.
                          type: object
                          properties:
                            backend: {$ref: '#/components/schemas/Backend'}
                            max_abs_diff: {type: number}
                            mean_abs_diff: {type: number}
                            tolerance:
                              type: object
                              properties: {max_abs: {type: number}, mean_abs: {type: number}}
                            passed: {type: boolean}
                        fallbacks:
                          description: Backends passed over for this model, and why.
                          type: array
                          items: {type: string}
        '503': {$ref: '#/components/responses/Unavailable'}
  /metrics:
    get:
      operationId: metrics
      summary: Prometheus metrics (text exposition format).
      responses:
        '200':
          description: Requests by route and status, latency histograms per route and render stage, queue depth, cache hits, fetches.
          content:
            text/plain: {schema: {type: string}}
  /openapi.yaml:
    get:
      operationId: openapi
      summary: This document.
      responses:
        '200':
          description: OpenAPI 3.1.
          content:
            application/yaml: {schema: {}}
components:
  schemas:
    AnimationSpec:
      type: object
      additionalProperties: false
      properties:
        kind: {enum: [still, rock, turntable, zoom], default: still}
        frames: {type: integer, minimum: 1, default: 24}
        magnitude: {type: number, minimum: 0, maximum: 180, default: 20, description: 'rock: degrees either side'}
        axis: {enum: [x, y, z], default: y, description: 'turntable: the view axis'}
        from: {type: number, default: 300, description: 'zoom: start distance (Å)'}
        to: {type: number, default: 50, description: 'zoom: end distance (Å)'}
    AnimationStatus:
      type: object
      required: [id, state, frames_done, frames_total, elapsed_s, media_type]
      properties:
        id: {type: string}
        state: {enum: [queued, running, done, failed, cancelled]}
        frames_done: {type: integer}
        frames_total: {type: integer}
        elapsed_s: {type: number}
        eta_s: {type: [number, 'null']}
        media_type: {type: string}
        result: {type: [string, 'null'], description: URL of the finished file.}
        result_bytes: {type: [integer, 'null']}
        error: {type: [string, 'null']}
    Backend:
      description: The execution provider and precision that run a model.
      type: object
      required: [ep, precision]
      properties:
        ep: {enum: [openvino, cpu]}
        precision: {enum: [f32, bf16]}
    StructureId:
      type: string
      description: A 4-character PDB ID (5IY4), an extended PDB ID (pdb_00005iy4) or an AlphaFold DB ID (AF-P69905-F1). Nothing else reaches the network.
      examples: [5IY4]
    Style:
      type: string
      description: Style id from /v1/styles (simple_surf, chalk, chalk_shadow).
      default: simple_surf
    Size:
      type: integer
      description: Square image size in pixels; renders need a size the style's model serves (see /v1/styles).
      minimum: 16
      maximum: 2048
      default: 512
    Color:
      type: string
      description: Tint colour, hex with or without '#', 6 or 3 digits; enables colorization.
      pattern: '^#?([0-9a-fA-F]{6}|[0-9a-fA-F]{3})$'
    ColorStrength: {type: number, minimum: 0, maximum: 1, default: 0.5, description: Needs color.}
    ColorBlend: {type: number, minimum: 0, maximum: 64, default: 8, description: 'Blur radius of the tint at 1024 px; needs color.'}
    Frame: {type: integer, minimum: 0, default: 0, description: Model (frame) of a multi-model file.}
    Output:
      type: string
      enum: [render, sketch]
      default: render
      description: render = generator output; sketch = the generator's input image.
    Viewport:
      type: object
      additionalProperties: false
      description: The original web app's viewport string plus optional extensions.
      properties:
        dist: {type: number, minimum: 1, maximum: 5000, default: 150, description: 'Camera distance to the centre of geometry, Å.'}
        rotation:
          type: array
          description: Rotation matrix R (rows), x' = R·x; must be orthonormal with det +1 (tolerance 1e-3).
          minItems: 3
          maxItems: 3
          items: {type: array, minItems: 3, maxItems: 3, items: {type: number}}
        euler:
          type: object
          additionalProperties: false
          description: Degrees, R = Rz·Ry·Rx; not together with rotation.
          properties: {x: {type: number}, y: {type: number}, z: {type: number}}
        pan:
          type: object
          additionalProperties: false
          description: Å; +x right, +y up.
          properties: {x: {type: number}, y: {type: number}}
        fit: {type: boolean, default: false, description: Choose the distance so the whole molecule is in view; the chosen viewport is returned in X-Viewport.}
    RenderOptions:
      type: object
      properties:
        viewport:
          oneOf:
            - $ref: '#/components/schemas/Viewport'
            - {type: string, description: The viewport as JSON text.}
        style: {$ref: '#/components/schemas/Style'}
        size: {$ref: '#/components/schemas/Size'}
        color: {$ref: '#/components/schemas/Color'}
        color_strength: {$ref: '#/components/schemas/ColorStrength'}
        color_blend: {$ref: '#/components/schemas/ColorBlend'}
        waters: {type: boolean, default: false, description: Keep water molecules.}
        hydrogens: {type: boolean, default: true, description: Keep hydrogens.}
        hetero: {type: boolean, default: true, description: 'Keep hetero groups (ligands, ions); modified polymer residues always stay.'}
        chains: {type: array, items: {type: string}, description: Chain ids to keep (all when absent).}
        frame: {$ref: '#/components/schemas/Frame'}
        output: {$ref: '#/components/schemas/Output'}
    Problem:
      type: object
      required: [type, title, status, detail]
      properties:
        type: {type: string, description: 'Problem kind, e.g. /problems/invalid-options.'}
        title: {type: string}
        status: {type: integer}
        detail: {type: string, description: What was wrong and what to do.}
  headers:
    ETag: {schema: {type: string}, description: 'Strong ETag of (structure bytes, canonical options, model sha256).'}
    RetryAfter: {schema: {type: integer}, description: 'Seconds to wait before retrying.'}
  responses:
    Png:
      description: The rendered PNG.
      headers:
        ETag: {$ref: '#/components/headers/ETag'}
        X-Render-Time-Ms: {schema: {type: string}, description: Wall time of this render (ms).}
        X-Atom-Count: {schema: {type: string}, description: Atoms drawn.}
        X-Atoms-Off-Canvas: {schema: {type: string}, description: Atoms outside the image (skipped).}
        X-Model-Id: {schema: {type: string}, description: Model used ("sketch" for output=sketch).}
        X-Viewport: {schema: {type: string}, description: 'The effective viewport as JSON (fit resolved), reusable as `viewport`.'}
        X-Cache: {schema: {type: string, enum: [hit, miss]}}
      content:
        image/png: {schema: {type: string, contentMediaType: image/png}}
    NotModified:
      description: The ETag in If-None-Match still matches.
      headers:
        ETag: {$ref: '#/components/headers/ETag'}
    Problem:
      description: A problem with the request (or, for 5xx, the service).
      content:
        application/problem+json: {schema: {$ref: '#/components/schemas/Problem'}}
    Unavailable:
      description: Not ready, queue full, deadline passed, or no usable model; retry later.
      headers:
        Retry-After: {$ref: '#/components/headers/RetryAfter'}
      content:
        application/problem+json: {schema: {$ref: '#/components/schemas/Problem'}}
