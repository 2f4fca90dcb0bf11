# The manual: `make guide` builds it into app/guide/ (served by `ocsbench serve` at
# /guide/, carried by the wheel). Offline: no web fonts, no scripts from elsewhere,
# Material's own search.
site_name: OCS Bench manual
site_description: Prepare, push, verify and fly a rocket's range-correction unit
docs_dir: docs
site_dir: app/guide
use_directory_urls: true
strict: true
theme:
  name: material
  font: false
  palette:
    - media: "(prefers-color-scheme: light)"
      scheme: default
      toggle: {icon: material/weather-night, name: dark}
    - media: "(prefers-color-scheme: dark)"
      scheme: slate
      toggle: {icon: material/weather-sunny, name: light}
  features:
    - navigation.sections
    - navigation.top
    - search.highlight
plugins:
  - search
markdown_extensions:
  - tables
  - admonition
  - attr_list
  - toc:
      permalink: true
validation:
  links:
    absolute_links: relative_to_docs
    anchors: warn
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Tasks:
      - Prepare and verify a launch: tasks/prepare-and-verify.md
      - Your own rocket's curves: tasks/curve-files.md
      - The site's air and wind profiles: tasks/site-air-and-wind.md
      - The loop's parameters: tasks/loop-parameters.md
      - Tuning the loop: tasks/tuning.md
      - Monte Carlo dispersion: tasks/monte-carlo.md
      - Hardware in the loop: tasks/hil.md
      - Flashing and pairing a unit: tasks/pairing-and-flashing.md
      - The live 3-D scene: tasks/live-scene.md
  - Science:
      - The model and its calibration: science/model.md
      - Table 2, reproduced: science/table2.md
      - Wind models: science/wind-models.md
      - Sensor errors: science/sensors.md
  - Reference:
      - Command line: reference/cli.md
      - Commands, generated: reference/commands.md
      - REST API, generated: reference/api.md
      - Protocol and parameters: reference/protocol.md
      - Input bounds: reference/bounds.md
      - The server: reference/server.md
      - The correction unit: reference/unit.md
      - From Python: reference/python.md
  - Development:
      - Tests and folders: development/tests.md
      - Speed: development/speed.md
      - Not done yet: development/not-done.md
