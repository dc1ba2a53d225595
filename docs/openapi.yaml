openapi: 3.1.0
# The onboard API of `bt-exec run --api` (executive/api/server.py). tests/test_docs.py holds these paths and
# methods to the server's routes, both ways. The prose is docs/api.md.
info:
  title: bt-exec onboard API
  version: "1"
  description: >-
    HTTP and WebSocket with JSON, for the companion computer's other programs and the live view. It never commands
    the vehicle: a write is a request the tree answers at its next tick (accepted, refused with a reason, or still
    pending after wait_s). Writes need the token; reads need it too when the API listens beyond loopback. A client
    over 20 reads or 2 writes a second (bursts of 40 and 10) gets a 429.
  license:
    name: MIT
servers:
  - url: http://127.0.0.1:8470
security:
  - token: []
  - {}
# Every write answers the same way (a YAML anchor, used by each write's responses).
x-verdicts: &verdicts
  "200": {$ref: "#/components/responses/Verdict"}
  "202": {$ref: "#/components/responses/Verdict"}
  "400": {$ref: "#/components/responses/Error"}
  "401": {$ref: "#/components/responses/Error"}
  "409": {$ref: "#/components/responses/Verdict"}
  "429": {$ref: "#/components/responses/Error"}
paths:
  /:
    get:
      summary: the live view's page (needs no token)
      security: [{}]
      responses:
        "200": {description: the page, content: {text/html: {}}}
  /view/{name}:
    get:
      summary: the page's script and style (view.js, view.css; need no token)
      security: [{}]
      parameters:
        - {name: name, in: path, required: true, schema: {type: string, enum: [view.js, view.css]}}
      responses:
        "200": {description: the file}
        "404": {$ref: "#/components/responses/Error"}
  /api/v1/view:
    get:
      summary: what the page draws that does not change
      description: >-
        The tree's SVG and each node's id in it, the nodes, the fence and rally points, the thresholds; `mode`
        (live or replay), `writes` (a token is set) and `authorised` (this request gave it).
      responses:
        "200": {description: the view, content: {application/json: {schema: {type: object}}}}
        "401": {$ref: "#/components/responses/Error"}
  /api/v1/recording:
    get:
      summary: a finished flight as the page replays it (only under `bt-exec view`)
      responses:
        "200": {description: the recording, content: {application/json: {schema: {type: object}}}}
        "401": {$ref: "#/components/responses/Error"}
  /api/v1/track:
    get:
      summary: the track flown, a point every 2 m, at most 4,000 (then at half the detail)
      parameters:
        - {name: after, in: query, required: false, description: seconds since the first tick, schema: {type: number}}
      responses:
        "200":
          description: "[t, lat, lon] points"
          content:
            application/json:
              schema: {type: array, items: {type: array, items: {type: number}, minItems: 3, maxItems: 3}}
        "400": {$ref: "#/components/responses/Error"}
        "401": {$ref: "#/components/responses/Error"}
  /api/v1/state:
    get:
      summary: everything (telemetry, progress, emergency, tree, inputs, version)
      responses:
        "200": {description: the state, content: {application/json: {schema: {$ref: "#/components/schemas/State"}}}}
        "401": {$ref: "#/components/responses/Error"}
  /api/v1/telemetry:
    get:
      summary: the last tick's telemetry snapshot (state's `telemetry`)
      responses:
        "200": {description: the telemetry, content: {application/json: {schema: {type: object}}}}
        "401": {$ref: "#/components/responses/Error"}
  /api/v1/mission:
    get:
      summary: the mission's progress (state's `progress`)
      responses:
        "200": {description: the progress, content: {application/json: {schema: {$ref: "#/components/schemas/Progress"}}}}
        "401": {$ref: "#/components/responses/Error"}
  /api/v1/tree:
    get:
      summary: every node of the tree with its status and feedback (state's `tree`)
      responses:
        "200": {description: the nodes, content: {application/json: {schema: {type: array, items: {$ref: "#/components/schemas/Node"}}}}}
        "401": {$ref: "#/components/responses/Error"}
  /api/v1/inputs:
    get:
      summary: the inputs the tree declares, each with value, type, expected and doc (state's `inputs`)
      responses:
        "200": {description: the inputs, content: {application/json: {schema: {type: object}}}}
        "401": {$ref: "#/components/responses/Error"}
  /api/v1/requests:
    get:
      summary: the last 100 requests
      responses:
        "200": {description: the requests, content: {application/json: {schema: {type: array, items: {$ref: "#/components/schemas/Request"}}}}}
        "401": {$ref: "#/components/responses/Error"}
  /api/v1/requests/{id}:
    get:
      summary: one request, and its verdict so far
      parameters:
        - {name: id, in: path, required: true, schema: {type: integer, minimum: 1}}
      responses:
        "200": {description: the request, content: {application/json: {schema: {$ref: "#/components/schemas/Request"}}}}
        "401": {$ref: "#/components/responses/Error"}
        "404": {$ref: "#/components/responses/Error"}
  /api/v1/pois:
    post:
      summary: add PoIs (at most 50 at once; the tree's max_added_pois a flight)
      security: [{token: []}]
      requestBody:
        required: true
        content:
          application/json:
            schema:
              oneOf:
                - type: object
                  additionalProperties: false
                  required: [pois]
                  properties:
                    pois: {type: array, minItems: 1, maxItems: 50, items: {$ref: "#/components/schemas/Poi"}}
                    ordered: {type: boolean}
                    wait_s: {$ref: "#/components/schemas/WaitS"}
                - allOf: [{$ref: "#/components/schemas/Poi"}]
                  properties:
                    ordered: {type: boolean}
                    wait_s: {$ref: "#/components/schemas/WaitS"}
      responses: *verdicts
  /api/v1/pois/{n}/skip:
    post:
      summary: leave out PoI n (as the summary numbers them), not yet reached
      security: [{token: []}]
      parameters:
        - {name: n, in: path, required: true, schema: {type: integer, minimum: 1}}
      requestBody: {$ref: "#/components/requestBodies/Wait"}
      responses: *verdicts
  /api/v1/pause:
    post:
      summary: hold where it is (ArduCopter BRAKE, PX4 HOLD)
      security: [{token: []}]
      requestBody:
        required: false
        content:
          application/json:
            schema:
              type: object
              additionalProperties: false
              properties:
                for_s: {type: number, minimum: 1, maximum: 600, description: "a lease: resumes by itself then unless paused again"}
                holder: {$ref: "#/components/schemas/Holder"}
                wait_s: {$ref: "#/components/schemas/WaitS"}
      responses: *verdicts
  /api/v1/resume:
    post:
      summary: end this holder's hold; back to the mission at the item it left once no other hold is left
      security: [{token: []}]
      requestBody:
        required: false
        content:
          application/json:
            schema:
              type: object
              additionalProperties: false
              properties:
                holder: {$ref: "#/components/schemas/Holder"}
                all: {type: boolean, description: "end every holder's hold, not only this one's"}
                wait_s: {$ref: "#/components/schemas/WaitS"}
      responses: *verdicts
  /api/v1/abort:
    post:
      summary: end the mission with RTL (default) or LAND; the run ends aborted
      security: [{token: []}]
      requestBody:
        required: false
        content:
          application/json:
            schema:
              type: object
              properties:
                action: {type: string, enum: [rtl, land], default: rtl}
                wait_s: {$ref: "#/components/schemas/WaitS"}
      responses: *verdicts
  /api/v1/inputs/{name}:
    put:
      summary: set an input the tree declares, checked against its type and range
      security: [{token: []}]
      parameters:
        - {name: name, in: path, required: true, schema: {type: string}}
      requestBody:
        required: true
        content:
          application/json:
            schema:
              type: object
              required: [value]
              properties:
                value: {description: "of the input's type: boolean, number, integer or string"}
                wait_s: {$ref: "#/components/schemas/WaitS"}
      responses: *verdicts
  /api/v1/stream:
    get:
      summary: the WebSocket stream
      description: >-
        Sends the whole state and the events so far, then `changes` (the parts that changed: the tree's by node
        index, the telemetry's by field) at most 5 times a second, and `events` (the flight log's, and each leaf's
        new status as a `stage`) as they come. The token may be given as `?token=`. The client sends nothing.
      parameters:
        - {name: token, in: query, required: false, schema: {type: string}}
      responses:
        "101": {description: switching to the WebSocket protocol}
        "401": {$ref: "#/components/responses/Error"}
components:
  securitySchemes:
    token:
      type: http
      scheme: bearer
      description: one word of 16 or more characters, from the file given to --api-token
  requestBodies:
    Wait:
      required: false
      content:
        application/json:
          schema:
            type: object
            properties:
              wait_s: {$ref: "#/components/schemas/WaitS"}
  responses:
    Error:
      description: an error, saying why (a 400 names the field)
      content:
        application/json:
          schema:
            type: object
            required: [error]
            properties:
              error: {type: string}
              field: {type: string}
    Verdict:
      description: the request and the tree's verdict
      content:
        application/json:
          schema: {$ref: "#/components/schemas/Request"}
  schemas:
    WaitS:
      type: number
      minimum: 0
      maximum: 30
      default: 5
    Holder:
      type: string
      pattern: "^[A-Za-z0-9_.-]{1,32}$"
      description: whose hold (the fleet's coordinator holds as fleet); absent, the operator's
      description: how long to wait for the tree's verdict (202 pending after it)
    Poi:
      type: object
      additionalProperties: false
      required: [lat, lon]
      properties:
        lat: {type: number, minimum: -90, maximum: 90}
        lon: {type: number, minimum: -180, maximum: 180}
        alt: {type: number, minimum: 1, maximum: 10000, description: metres above home}
        hold_s: {type: number, minimum: 0, maximum: 3600}
        photo: {type: boolean}
        name: {type: string, maxLength: 64}
        trigger_m: {type: number, minimum: 0, maximum: 10000}
    Request:
      type: object
      required: [id, kind, verdict, reason, received, answered]
      properties:
        id: {type: integer}
        kind: {type: string, enum: [add_pois, skip, pause, resume, abort, set_input]}
        verdict: {type: string, enum: [accepted, refused, pending]}
        reason: {type: string}
        received: {type: number}
        answered: {type: [number, "null"]}
        pois: {type: array, items: {$ref: "#/components/schemas/Poi"}}
        poi: {type: integer}
        action: {type: string, enum: [rtl, land]}
        name: {type: string}
        value: {}
        for_s: {type: number}
        holder: {$ref: "#/components/schemas/Holder"}
        all: {type: boolean}
    Progress:
      type: object
      properties:
        pois_total: {type: integer}
        pois_reached: {type: integer}
        reached: {type: array}
        next: {}
        order: {type: array}
        added: {type: array}
        skipped: {type: array}
        changes: {}
        current_seq: {}
        items: {}
        transfer: {}
    Node:
      type: object
      properties:
        name: {type: string}
        class: {type: string}
        parent: {}
        leaf: {}
        branch: {}
        status: {type: string}
        feedback: {type: string}
    State:
      type: object
      required: [version, mission, telemetry, progress, emergency, tree, inputs]
      properties:
        version: {type: integer, description: grows with every change of the state}
        mission: {type: string, description: the mission's name}
        telemetry: {type: [object, "null"], description: the last tick's snapshot}
        link: {description: the link's counts and state, or null}
        progress: {$ref: "#/components/schemas/Progress"}
        emergency:
          type: object
          properties:
            fired: {type: array, items: {type: string}}
            in_charge: {type: [string, "null"]}
        tree: {type: array, items: {$ref: "#/components/schemas/Node"}}
        inputs: {type: object}
