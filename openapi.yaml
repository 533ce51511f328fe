openapi: 3.1.0
info:
  title: Prot2Prot render service
  version: 0.1.0
  summary: Photorealistic images of macromolecules from PDB/mmCIF structures.
  description: |
    Loads a structure (upload, inline text, or PDB/AlphaFold ID fetched from a
    configurable mirror), places the camera from a viewport, draws the
    Prot2Prot sketch, runs the trained generator for the chosen style and
    returns a PNG, WebP or JPEG (`format`, or the Accept header). Every error is `application/problem+json` (RFC 9457).
  license:
    name: Apache-2.0
    identifier: Apache-2.0
servers:
  - url: http://127.0.0.1:8080
# Open unless the service runs with --api-keys-file: then every /v1/* request
# needs `Authorization: Bearer <key>` (401 problem+json without one, 403 for a
# key not on the list); probes, /metrics (unless --protect-metrics), the spec
# and the page stay open.
security:
  - {}
  - bearer: []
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
        - name: colors
          in: query
          description: 'Tints by selection as JSON text (see the Colors schema), e.g. [{"chains":["A"],"color":"#e41a1c"}].'
          schema: {type: string}
        - {name: color_by, in: query, schema: {$ref: '#/components/schemas/ColorBy'}}
        - {name: background, in: query, schema: {$ref: '#/components/schemas/Background'}}
        - {name: format, in: query, schema: {$ref: '#/components/schemas/Format'}}
        - {name: quality, in: query, schema: {$ref: '#/components/schemas/Quality'}}
        - {name: If-None-Match, in: header, schema: {type: string}, description: 'An ETag from an earlier response.'}
      responses:
        '200': {$ref: '#/components/responses/Image'}
        '304': {$ref: '#/components/responses/NotModified'}
        '400': {$ref: '#/components/responses/Problem'}
        '404': {$ref: '#/components/responses/Problem'}
        '406': {$ref: '#/components/responses/Problem'}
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
                  description: PDB, mmCIF or BinaryCIF file, plain or gzip (format detected from content).
                options:
                  allOf:
                    - $ref: '#/components/schemas/RenderOptions'
                    - $ref: '#/components/schemas/ImageOptions'
            encoding:
              options: {contentType: application/json}
          application/json:
            schema:
              allOf:
                - $ref: '#/components/schemas/RenderOptions'
                - $ref: '#/components/schemas/ImageOptions'
                - type: object
                  properties:
                    pdb_id: {$ref: '#/components/schemas/StructureId'}
                    structure: {type: string, description: Inline PDB or mmCIF text.}
              description: Exactly one of pdb_id or structure, plus render options.
      responses:
        '200': {$ref: '#/components/responses/Image'}
        '304': {$ref: '#/components/responses/NotModified'}
        '400': {$ref: '#/components/responses/Problem'}
        '404': {$ref: '#/components/responses/Problem'}
        '406': {$ref: '#/components/responses/Problem'}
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
                  description: PDB, mmCIF or BinaryCIF file, plain or gzip.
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
                      required: [style, display_name, description, sizes, scaled_sizes, ssim_by_size, models]
                      properties:
                        style: {type: string}
                        display_name: {type: string}
                        description: {type: string}
                        sizes: {type: array, items: {type: integer}, description: 'Every size served, up to the service''s --max-size: the models'' own sizes and the scaled ones.'}
                        scaled_sizes: {type: array, items: {type: integer}, description: 'Sizes served by running the largest model above the sizes it lists (e.g. 2048), each admitted because the SSIM measured against teacher renders there (the worse of the measured sizes around it) reaches the model''s scaling.min_ssim. Other sizes answer 422.'}
                        ssim_by_size:
                          type: object
                          additionalProperties: {type: number}
                          description: 'SSIM against the teacher renders on held-out structures, by image size (keys are sizes).'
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
                              sha256: {type: string, description: 'Of the ONNX graph file.'}
                              weights_sha256: {type: string, description: 'Of the file holding its weights, where the graph keeps them outside (one weights file shared by the graphs of a multi-style generator).'}
                              scaling:
                                type: object
                                description: 'Present on the model that serves sizes above its own.'
                                properties:
                                  multiple_of: {type: integer}
                                  min_ssim: {type: number}
                              quality: {}
                  colorize: {type: object, description: 'Ranges and defaults of color_strength and color_blend, the color_by palettes (hex), the most colors entries.'}
  /v1/atoms:
    get:
      operationId: atomsGet
      summary: The atoms of one frame by ID (the web page's drag preview; a view chooser for scripts).
      parameters:
        - {name: pdb_id, in: query, required: true, schema: {$ref: '#/components/schemas/StructureId'}}
        - {name: waters, in: query, schema: {type: boolean, default: false}}
        - {name: hydrogens, in: query, schema: {type: boolean, default: true}}
        - {name: hetero, in: query, schema: {type: boolean, default: true}}
        - {name: chains, in: query, schema: {type: string}, description: 'Comma-separated chain ids to keep.'}
        - {name: frame, in: query, schema: {$ref: '#/components/schemas/Frame'}}
      responses:
        '200': {$ref: '#/components/responses/Atoms'}
        '400': {$ref: '#/components/responses/Problem'}
        '404': {$ref: '#/components/responses/Problem'}
        '413': {$ref: '#/components/responses/Problem'}
        '422': {$ref: '#/components/responses/Problem'}
        '500': {$ref: '#/components/responses/Problem'}
        '502': {$ref: '#/components/responses/Problem'}
        '503': {$ref: '#/components/responses/Unavailable'}
    post:
      operationId: atomsPost
      summary: The atoms of one frame of an upload, inline text or ID (same bodies as POST /v1/render; only the atom filters and frame matter).
      requestBody:
        required: true
        content:
          multipart/form-data:
            schema:
              type: object
              required: [structure]
              properties:
                structure: {type: string, contentMediaType: application/octet-stream}
                options: {$ref: '#/components/schemas/RenderOptions'}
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
      responses:
        '200': {$ref: '#/components/responses/Atoms'}
        '400': {$ref: '#/components/responses/Problem'}
        '404': {$ref: '#/components/responses/Problem'}
        '413': {$ref: '#/components/responses/Problem'}
        '415': {$ref: '#/components/responses/Problem'}
        '422': {$ref: '#/components/responses/Problem'}
        '500': {$ref: '#/components/responses/Problem'}
        '502': {$ref: '#/components/responses/Problem'}
        '503': {$ref: '#/components/responses/Unavailable'}
  /:
    get:
      operationId: page
      summary: The web page (embedded; works offline). It uses only this API.
      responses:
        '200':
          description: HTML.
          content:
            text/html: {schema: {type: string}}
        '304': {description: The ETag in If-None-Match still matches.}
  /web/{name}:
    get:
      operationId: pageAsset
      summary: The page's script and style sheet.
      parameters:
        - {name: name, in: path, required: true, schema: {enum: [app.js, app.css]}}
      responses:
        '200':
          description: The asset.
          content:
            text/javascript: {schema: {type: string}}
            text/css: {schema: {type: string}}
        '304': {description: The ETag in If-None-Match still matches.}
        '404': {$ref: '#/components/responses/Problem'}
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
                  degraded:
                    description: 'Serving, with something to fix: e.g. the fetch cache cannot be written (fetches are served uncached).'
                    type: array
                    items: {type: string}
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
  securitySchemes:
    bearer: {type: http, scheme: bearer, description: 'A key from the service''s --api-keys-file.'}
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
      description: Square image size in pixels; renders need a size the style serves (its models' sizes, and multiples of 256 up to --max-size where the measured quality admits them; see /v1/styles `sizes`). Other sizes are 422 with the reason.
      minimum: 16
      maximum: 2048
      default: 512
    Color:
      type: string
      description: Tint colour, hex with or without '#', 6 or 3 digits; enables colorization.
      pattern: '^#?([0-9a-fA-F]{6}|[0-9a-fA-F]{3})$'
    ColorStrength: {type: number, minimum: 0, maximum: 1, default: 0.5, description: Needs color or color_by (or is a colors entry's own).}
    ColorBlend: {type: number, minimum: 0, maximum: 64, default: 8, description: 'Blur radius of the tint at 1024 px; needs color or color_by (or is a colors entry''s own).'}
    Frame: {type: integer, minimum: 0, default: 0, description: Model (frame) of a multi-model file.}
    Output:
      type: string
      enum: [render, sketch]
      default: render
      description: render = generator output; sketch = the generator's input image.
    Format:
      type: string
      enum: [png, webp, jpeg]
      description: 'Image format (WebP is lossless). Without it the Accept header chooses (image/png, image/webp, image/jpeg; */* and image/* give PNG; none acceptable: 406); the option wins over Accept.'
    Quality: {type: integer, minimum: 1, maximum: 100, default: 90, description: 'JPEG quality; only with format jpeg (or Accept image/jpeg).'}
    Background:
      type: string
      enum: [white, transparent]
      default: white
      description: 'transparent: alpha from the atoms'' anti-aliased coverage in the sketch, colour un-composited from white; chalk_shadow keeps its floor shadow as partial black. PNG or WebP only (JPEG has no alpha); renders only.'
    ColorBy:
      type: string
      enum: [chain]
      description: 'Tint each chain from the Okabe–Ito colour-blind-safe palette (#E69F00, #56B4E9, #009E73, #F0E442, #0072B2, #D55E00, #CC79A7, repeating); strength and blend from color_strength and color_blend. colors entries go over it.'
    SelectionColor:
      type: object
      additionalProperties: false
      description: One selector (chains, residues or elements) and its tint.
      required: [color]
      oneOf:
        - required: [chains]
        - required: [residues]
        - required: [elements]
      properties:
        chains: {type: array, minItems: 1, items: {type: string, minLength: 1}, description: Chain ids (as the file's author chain ids).}
        residues:
          type: string
          description: 'CHAIN:START-END (author numbering, inclusive; CHAIN:N for one), comma-separated for several, e.g. B:10-45,C:1-20.'
          examples: ['B:10-45']
        elements: {type: array, minItems: 1, items: {type: string, pattern: '^[A-Za-z]{1,2}$'}, description: 'Element symbols, e.g. ["C", "FE"].'}
        color: {$ref: '#/components/schemas/Color'}
        strength: {$ref: '#/components/schemas/ColorStrength'}
        blend: {$ref: '#/components/schemas/ColorBlend'}
    Colors:
      type: array
      maxItems: 32
      description: 'Tints by selection, with the colorize formula and a mask per selection (the coverage of its atoms in the simple sketch, in front of the rest). An atom takes the last entry that selects it; entries go over color and color_by. A chain the structure does not have is a 422.'
      items: {$ref: '#/components/schemas/SelectionColor'}
    ImageOptions:
      type: object
      description: Options of single renders (not animations).
      properties:
        format: {$ref: '#/components/schemas/Format'}
        quality: {$ref: '#/components/schemas/Quality'}
        background: {$ref: '#/components/schemas/Background'}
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
        colors:
          oneOf:
            - $ref: '#/components/schemas/Colors'
            - {type: string, description: The same array as JSON text.}
        color_by: {$ref: '#/components/schemas/ColorBy'}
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
    Image:
      description: The rendered image; Vary is Accept.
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
        image/webp: {schema: {type: string, contentMediaType: image/webp}}
        image/jpeg: {schema: {type: string, contentMediaType: image/jpeg}}
    Atoms:
      description: 'Atoms of one frame, centred on its mean (model axes, before the viewport rotation), with the camera constants of the sketch projection: pixel u = x/z·f + S/2 with f = focal_px_at_1024·S/1024, after x'' = R·x + (pan.x, −pan.y, dist) and pushing the nearest atom back to closest_z.'
      content:
        application/json:
          schema:
            type: object
            required: [format, version, source, frames, frame, atoms, elements, radii, element, xyz, chains, centre, camera, report]
            properties:
              format: {const: prot2prot-atoms}
              version: {const: 1}
              source: {type: string}
              frames: {type: integer}
              frame: {type: integer}
              atoms: {type: integer}
              elements: {type: array, items: {type: string}, description: Distinct element symbols.}
              radii: {type: array, items: {type: number}, description: Van der Waals radius (Å) per entry of elements.}
              element: {type: array, items: {type: integer}, description: 'Per atom: index into elements.'}
              xyz: {type: array, items: {type: number}, description: 'x, y, z per atom (Å, 0.01 Å steps).'}
              chains: {type: array, items: {type: string}, description: Chain ids of the frame after the filters, in file order.}
              centre: {type: array, items: {type: number}, minItems: 3, maxItems: 3, description: The frame's mean in file coordinates.}
              camera:
                type: object
                required: [focal_px_at_1024, closest_z, default_dist, dist_range, fit_margin]
                properties:
                  focal_px_at_1024: {type: number}
                  closest_z: {type: number}
                  default_dist: {type: number}
                  dist_range: {type: array, items: {type: number}}
                  fit_margin: {type: number}
              report: {type: object, description: What was read and what the filters dropped (as `prot2prot inspect`).}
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
