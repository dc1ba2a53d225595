# The reference pages (docs/), built with MkDocs: `.venv/bin/mkdocs build --strict` (CI does, after mypy).
# Every page must be in nav (tests/test_docs.py). Built-in theme only: the build needs no network.
site_name: bt-exec
site_description: Behaviour-tree mission executive for MAVLink autopilots (ArduPilot, PX4)
docs_dir: docs
theme:
  name: readthedocs
markdown_extensions:
  - tables
  - toc:
      permalink: true
validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    anchors: warn
    unrecognized_links: warn
nav:
  - Home: index.md
  - Mission files: mission-files.md
  - Tree files: tree-files.md
  - Your own leaves: plugins.md
  - Autopilot flavours: autopilots.md
  - Leaves and node kinds: reference/leaves.md
  - The onboard API: api.md
  - Missions changed in flight: changes-in-flight.md
  - The live view: live-view.md
  - A fleet: fleet.md
  - Commands: commands.md
  - Restart and stop: restart-and-stop.md
  - Signing: signing.md
  - The simulator: simulator.md
  - Fault campaigns: campaigns.md
  - SITL: sitl.md
  - Robustness: robustness.md
  - Performance: performance.md
  - Development: development.md
